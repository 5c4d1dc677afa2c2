# Issue 16 demo: the seed's Table 2 gains (PFOID-SMC-BS) on trajectory 1
# (step to (1, 1, 1) m), searched over mass ±20 %, a motor lag of 0–30 ms
# (the seed's plant has none: SPEC §2) and the external-disturbance scale
# s_en in [0, 0.3], with the aerodynamic and sensor terms of SPEC §3 on.
# Requirements: settle to 2 % by 8 s on x, y, z, tilt never above 35°, and
# the state envelope X of the certificate (bound.states, added by qcd
# falsify as the requirement 'envelope').
name: falsify_paper_pfoid
description: Seed Table 2 gains, mass ±20 %, T_m 0-30 ms, s_en 0-0.3
vehicle: paper
duration: 15.0
dt_ctrl: 0.001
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
  external_scale: 0.1
  seed: 1
requirements:
  - {name: settle_x, formula: "settle(x, 2 %, 8 s)"}
  - {name: settle_y, formula: "settle(y, 2 %, 8 s)"}
  - {name: settle_z, formula: "settle(z, 2 %, 8 s)"}
  - {name: tilt, formula: "always (tilt <= 35 deg)"}
bound:
  horizon: 15.0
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
falsification:
  space:
    m: {relative: 0.2}
    T_m: [0, 0.03]
    s_en: [0, 0.3]
  screen: 32
  starts: 1
  iterations: 10
  budget: {simulations: 200, seconds: 300}
  temperature: 1.0e-3
  seed: 1
  threads: 2
