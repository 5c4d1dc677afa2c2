# Issue 17's demo: design PFOID-SMC-BS gains for the seed's vehicle that are
# certified over mass ±20 %, the external-disturbance scale s_en ∈ [0, 0.05]
# and the sensor-noise amplitude A_sn ∈ [0, 1], and that trajectory 1 does
# not falsify (settle x, y, z to 2 % by 8 s, tilt ≤ 35°, the envelope X).
# Starts from the seed's Table 2 gains; k and λ of every channel are free.
#   qcd design cases/design/paper_robust.yaml --out out/design
# Measured (2026-12-17): not achieved in round 1, 2 s — d⁺_x = 5.71 > a_max =
# 3.36 m/s² even at s_en = 0: with u_z ≥ 8 N and tilts up to 35° the attitude
# loop can deliver at most a_max, while A_ae + A_sn = 2 and the thrust
# mismatch of ±20 % mass (≈ 2.6 m/s² on x) already exceed it. No gains can
# hold on this box; paper_robust_short.yaml is a box where they can (achieved
# in round 1, about 1 min).
name: paper_robust
description: PFOID-SMC-BS designed over mass ±20 %, s_en in [0, 0.05], A_sn in [0, 1]
vehicle: paper
duration: 15.0
dt_ctrl: 0.001
substeps: 1
controller:
  type: pfoid_smc_bs
  nominal_vehicle: paper
  switching: sign
  gains: seed
trajectory: {type: step, from: [0, 0, 0], to: [1, 1, 1], smoothing_time: 0, psi: 0}
disturbances:
  aero_amplitude: 1.0
  sensor_amplitude: 1.0
  external_scale: 0.05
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
    s_en: 0.05
    A_ae: 1.0
    A_sn: 1.0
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
    u_z: [8.0, 16.5]          # 0.73 to 1.5 m̂g: what the tilt limit's a_max assumes
    u_phi: [-2.0, 2.0]
    u_theta: [-2.0, 2.0]
    u_psi: [-0.2, 0.2]
  omega_bar: [-200.0, 200.0]
  options:
    relative_gap: 1.0e-3
    max_boxes: 20000
certify:
  channels: [phi, theta, psi, z, x, y]
  parameters:
    m: {relative: 0.2}
    s_en: [0.0, 0.05]
    A_sn: [0.0, 1.0]
  inequalities: [energy]
  width_limit: 0.125
  max_boxes: 2000
  time_limit: 600
  falsification: {points: 8, seed: 1, simulations: 60}
scenarios:
  - name: t1_nominal
synthesis:
  free: [k, lambda]
  max_iterations: 5
  gradient_check: false
  threads: 2
  dt_ctrl: 0.002
  samples: 300
  fractional_tolerance: 1.0e-4
  boundary_layer: 0.1
  weights:
    normalise_tracking: true
    chattering: 1.0e-6
design:
  form: energy
  margin: 0.05
  max_rounds: 3
