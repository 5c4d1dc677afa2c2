# Seed trajectory 1 (step to (1,1,1) m), PFOIDSMCBS, 3 m/s gust from 8 s, plant mass +20 % (controller keeps the nominal 1.12 kg), external disturbance scale s_en = 0.1.
# Gains: seed Table 2 (table2_gains.csv); eta = gamma = 1, a = 0.8, b = 0.65, kf = kd (SPEC section 5).
name: t1_pfoid_smc_bs_wind_mass_plus20_sen0p1
description: "Seed trajectory 1 (step to (1,1,1) m), PFOIDSMCBS, 3 m/s gust from 8 s, plant mass +20 % (controller keeps the nominal 1.12 kg), external disturbance scale s_en = 0.1"
vehicle: {preset: paper, m: 1.344, actuator: {kind: ideal, speed_lag: 0.02}}   # the plant (the seed's: thrust as commanded, speed lag 20 ms); the controller's model stays 'paper'
duration: 15.0
dt_ctrl: 0.001
substeps: 1
controller:
  type: pfoid_smc_bs
  nominal_vehicle: {preset: paper, actuator: {kind: ideal, speed_lag: 0.02}}   # the seed's plant (SPEC section 2): thrust as commanded, only the rotor speeds in Omega-bar lag 20 ms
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
  # 1-cos gust of SPEC section 3; the seed gives no moment coefficient: drag only.
  gust: {enabled: true, peak: 3.0, start: 8.0, ramp: 1.0, direction: [1, 1, 0], drag: 0.3, moment: 0.0}
reproduction: {table: 3, scenario: trajectory1, condition: wind, uncertainty: 20}
