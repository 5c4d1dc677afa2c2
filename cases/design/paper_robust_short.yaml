# paper_robust.yaml on a box where gains can hold, and that scripts/demo
# runs to `achieved`: mass ±10 %, s_en ∈ [0, 0.02], A_sn ∈ [0, 0.25]
# (d⁺_x ≤ 2.89 < a_max = 3.36 m/s² with u_z ≥ 8 N), a motor lag T_m ∈
# [0, 20 ms] searched by the falsification (not certified: SPEC §8's
# inequalities do not see it) and flown in synthesis (t1_lag20).
# What differs from the seed's test, and why:
#  - trajectory 1's step is smoothed over 2 s: the raw step asks the seed's
#    gains for u_z ≈ 275 N and u_φ ≈ 79 N·m at t = 0, far outside any U a
#    certificate can be given over (the falsification checks X × U);
#  - PFOID-SMC-BS in SPEC §5's first-order reaching form (the seed's
#    second-order form leaves s stuck in a band and a 5 cm z tail to the
#    integral) with a tanh boundary layer Φ = 1: at Φ = 0.1 the seed's
#    switching gains chatter into a limit cycle under a 20 ms lag whose
#    gradients reach 1e33 (no usable synthesis step);
#  - kp, ki of z, x, y are free besides k, λ of every channel, so the
#    synthesis can remove the integral tail the settle penalties see;
#  - the first 15 s of the helix is a synthesis scenario and the synthesis
#    runs 16 iterations: with trajectory 1 alone (8 or 16 iterations) the
#    designed gains flew the 50 s helix 6.6-8.2 % worse than the seed's (their
#    k_x, k_y are capped at a_max = 3.36 where the seed's are 20, SPEC §8's
#    tilt feasibility); with it, not worse (bench/RESULTS.md, session 13).
#   qcd design cases/design/paper_robust_short.yaml --out out/design_short
name: paper_robust_short
description: PFOID-SMC-BS (first-order reaching, tanh Φ = 1) designed over mass ±10 %, s_en in [0, 0.02], A_sn in [0, 0.25], T_m 0-20 ms falsified
vehicle: paper
duration: 15.0
dt_ctrl: 0.001
substeps: 1
controller:
  type: pfoid_smc_bs
  nominal_vehicle: paper
  switching: tanh
  boundary_layer: 1.0
  reaching: first_order
  gains: seed
trajectory: {type: step, from: [0, 0, 0], to: [1, 1, 1], smoothing_time: 2, psi: 0}
disturbances:
  aero_amplitude: 1.0
  sensor_amplitude: 0.25
  external_scale: 0.02
  seed: 1
requirements:
  - {name: settle_x, formula: "settle(x, 2 %, 8 s)"}
  - {name: settle_y, formula: "settle(y, 2 %, 8 s)"}
  - {name: settle_z, formula: "settle(z, 2 %, 8 s)"}
  - {name: tilt, formula: "always (tilt <= 35 deg)"}
bound:
  horizon: 15.0
  channels: [phi, theta, psi, z, x, y]
  disturbances:
    s_en: 0.02
    A_ae: 1.0
    A_sn: 0.25
  states:
    phi: [-0.6108652381980153, 0.6108652381980153]      # ±35°
    theta: [-0.6108652381980153, 0.6108652381980153]
    psi: [-0.6108652381980153, 0.6108652381980153]
    phi_dot: [-5.0, 5.0]
    theta_dot: [-5.0, 5.0]
    psi_dot: [-5.0, 5.0]
    z_dot: [-3.0, 3.0]
    x_dot: [-3.0, 3.0]
    y_dot: [-3.0, 3.0]
  inputs:
    u_z: [8.0, 17.0]           # 0.73 to 1.55 m̂g: what the tilt limit's a_max assumes (checked by the falsification)
    u_phi: [-5.0, 5.0]         # N·m
    u_theta: [-5.0, 5.0]
    u_psi: [-0.2, 0.2]
  omega_bar: [-200.0, 200.0]
  options:
    relative_gap: 1.0e-3
    max_boxes: 20000
certify:
  channels: [phi, theta, psi, z, x, y]
  parameters:
    m: {relative: 0.1}
    s_en: [0.0, 0.02]
    A_sn: [0.0, 0.25]
  inequalities: [energy]
  width_limit: 0.125
  max_boxes: 2000
  time_limit: 600
  falsification: {points: 8, seed: 1, simulations: 60, space: {T_m: [0, 0.02]}}
scenarios:
  - name: t1_nominal
  - name: t1_lag20
    motor_lag: 0.02
  - name: helix_15s
    duration: 15.0
    trajectory: {type: helix, radius: 1.0, omega: 0.5, climb_rate: 0.1, psi: 0}
synthesis:
  free: {all: [k, lambda], z: [k, lambda, kp, ki], x: [k, lambda, kp, ki], y: [k, lambda, kp, ki]}
  max_iterations: 16
  gradient_check: false
  threads: 2
  dt_ctrl: 0.002
  samples: 300
  fractional_tolerance: 1.0e-4
  weights:
    normalise_tracking: true
    chattering: 1.0e-6
design:
  form: energy
  margin: 0.05
  max_rounds: 6
