# paper_robust.yaml on a box where the tilt limit leaves room for switching
# gains: mass ±10 %, A_sn ∈ [0, 0.5], u_z ≥ 10 N (d⁺_x ≤ 3.75 < a_max =
# 4.19 m/s²), the controller with a tanh boundary layer Φ = 0.1.
#   qcd design cases/design/paper_robust_short.yaml --out out/design_short
# Measured (2026-12-17, 2 min on 2 cores): not achieved after 3 rounds — the
# certificate holds on all of P from round 1 (energy form), but trajectory 1
# still falsifies settle x, y, z (worst robustness −0.014, −0.018, −0.035 m:
# they miss the 2 % band by 1.4–3.5 cm) and tilt ≤ 35° (44.3°: the per-axis
# 35° clip allows up to 48° combined on the unsmoothed diagonal step), and
# X's angular rates grew twice (θ̇ to [−14.5, 10.2] rad/s).
name: paper_robust_short
description: PFOID-SMC-BS designed over mass ±10 %, s_en in [0, 0.05], A_sn in [0, 0.5] (tanh, Φ = 0.1)
vehicle: paper
duration: 15.0
dt_ctrl: 0.001
substeps: 1
controller:
  type: pfoid_smc_bs
  nominal_vehicle: paper
  switching: tanh
  boundary_layer: 0.1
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
    A_sn: 0.5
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
    u_z: [10.0, 16.5]          # 0.91 to 1.5 m̂g          # 0.73 to 1.5 m̂g: what the tilt limit's a_max assumes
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
    m: {relative: 0.1}
    s_en: [0.0, 0.05]
    A_sn: [0.0, 0.5]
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
