# Seed trajectory 2 (helix, 0-50 s), PIDSMC, 3 m/s gust from 25 s, external disturbance scale s_en = 1.
# Gains: seed Table 2 (table2_gains.csv); eta = gamma = 1, a = 0.8, b = 0.65, kf = kd (SPEC section 5).
name: t2_pid_smc_wind_sen1
description: "Seed trajectory 2 (helix, 0-50 s), PIDSMC, 3 m/s gust from 25 s, external disturbance scale s_en = 1"
vehicle: {preset: paper, actuator: {kind: ideal, speed_lag: 0.02}}   # the seed's plant (SPEC section 2): thrust as commanded, only the rotor speeds in Omega-bar lag 20 ms
duration: 50.0
dt_ctrl: 0.001
substeps: 1
controller:
  type: pid_smc
  nominal_vehicle: {preset: paper, actuator: {kind: ideal, speed_lag: 0.02}}   # the seed's plant (SPEC section 2): thrust as commanded, only the rotor speeds in Omega-bar lag 20 ms
  switching: sign
  gains:
    x: {kp: 5.5, ki: 0.86, kd: 0.66, lambda: 2, k: 20}
    y: {kp: 6, ki: 0.86, kd: 0.66, lambda: 2, k: 20}
    z: {kp: 10, ki: 1.05, kd: 0.11, lambda: 2, k: 20}
    phi: {kp: 9, ki: 1.24, kd: 0.33, lambda: 1, k: 19}
    theta: {kp: 9, ki: 1.36, kd: 0.33, lambda: 1, k: 19}
    psi: {kp: 8, ki: 0.88, kd: 0.13, lambda: 3, k: 20}
trajectory: {type: helix, radius: 1.0, omega: 0.5, climb_rate: 0.1, psi: 0}
disturbances:
  aero_amplitude: 1.0
  sensor_amplitude: 1.0
  external_scale: 1
  seed: 1
  # 1-cos gust of SPEC section 3; the seed gives no moment coefficient: drag only.
  gust: {enabled: true, peak: 3.0, start: 25.0, ramp: 1.0, direction: [1, 1, 0], drag: 0.3, moment: 0.0}
reproduction: {table: 4, scenario: trajectory2, condition: wind, uncertainty: 0}
