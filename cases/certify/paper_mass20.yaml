# Issue 8 demo: the seed's Table 2 gains (PFOID-SMC-BS) certified over the
# seed's mass uncertainty (±20 %, its Tables 3-4), the external-disturbance
# scale s_en between the two scales the reproduction runs (0.1 and 1) and
# the sensor-noise amplitude A_sn in [0, 1] (SPEC §3). The (t, x, u) envelope
# of d+ is the issue-7 benchmark box (cases/bound/paper_box.yaml) with the
# inertias and arm at nominal. Falsification runs trajectory 1 (step to
# (1, 1, 1) m) with the seed's disturbances at each simulated point.
name: paper_mass20
description: Seed Table 2 gains over mass ±20 %, s_en in [0.1, 1], A_sn in [0, 1]
vehicle: paper
duration: 15.0
dt_ctrl: 0.001
substeps: 1
controller:
  type: pfoid_smc_bs
  nominal_vehicle: paper
  switching: sign
  gains:
    x: {kp: 5.5, ki: 0.86, kd: 0.66, kf: 0.66, lambda: 2, k: 20, gamma: 1, eta: 1, a: 0.8, b: 0.65}
    y: {kp: 6, ki: 0.86, kd: 0.66, kf: 0.66, lambda: 2, k: 20, gamma: 1, eta: 1, a: 0.8, b: 0.65}
    z: {kp: 10, ki: 1.05, kd: 0.11, kf: 0.11, lambda: 2, k: 20, gamma: 1, eta: 1, a: 0.8, b: 0.65}
    phi: {kp: 9, ki: 1.24, kd: 0.33, kf: 0.33, lambda: 1, k: 19, gamma: 1, eta: 1, a: 0.8, b: 0.65}
    theta: {kp: 9, ki: 1.36, kd: 0.33, kf: 0.33, lambda: 1, k: 19, gamma: 1, eta: 1, a: 0.8, b: 0.65}
    psi: {kp: 8, ki: 0.88, kd: 0.13, kf: 0.13, lambda: 3, k: 20, gamma: 1, eta: 1, a: 0.8, b: 0.65}
trajectory: {type: step, from: [0, 0, 0], to: [1, 1, 1], smoothing_time: 0, psi: 0}
disturbances:
  aero_amplitude: 1.0
  sensor_amplitude: 1.0
  external_scale: 1
  seed: 1
# Falsified over P with the envelope X below (SPEC §11; verify/certification.hpp).
requirements:
  - {name: settle_x, formula: "settle(x, 2 %, 8 s)"}
  - {name: settle_z, formula: "settle(z, 2 %, 8 s)"}
  - {name: tilt, formula: "always (tilt <= 35 deg)"}
bound:
  horizon: 15.0
  channels: [phi, theta, psi, z, x, y]
  disturbances:
    s_en: 1.0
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
    u_z: [0.0, 21.952]
    u_phi: [-2.0, 2.0]
    u_theta: [-2.0, 2.0]
    u_psi: [-0.2, 0.2]
  omega_bar: [-200.0, 200.0]
  # qcd certify uses relative_gap (a d+ bracket this tight is final) and
  # max_boxes (branch-and-bound boxes per sub-search, a deterministic budget);
  # it runs no Ipopt and ignores the bound's time_limit.
  options:
    relative_gap: 1.0e-3
    max_boxes: 20000
certify:
  channels: [phi, theta, psi, z, x, y]
  parameters:
    m: {relative: 0.2}
    s_en: [0.1, 1.0]
    A_sn: [0.0, 1.0]
  inequalities: [seed, energy]
  # The paving stops at the width limit (1/32 of P per dimension: 5135 boxes
  # examined) long before the box budget; time_limit is only a safety net
  # that would mark the certificate partial.
  width_limit: 0.03125
  max_boxes: 20000
  time_limit: 600
  threads: 2   # the paving's (the certificate is the same for any count)
  margin: {tolerance: 0.05, max: 0.5, parameters: [m]}
  falsification: {points: 4, seed: 1}
