name: crazyflie_joint
description: >
  Joint identification of a Crazyflie 2.x from two real flights of the same
  vehicle (data/crazyflie/README.md): log10 (hover and actuator, 35-60 s)
  and log15 (roll/pitch excitation, 55-85 s), the vehicle parameters shared,
  each flight with its own constant body torque and log15 with its own thrust
  scale (battery state). Held-out windows of both flights (log10 60-65.9 s,
  log15 85-91.9 s) are predicted open loop over 50 ms horizons by the fitted
  set, by the crazyflie2 preset and by "hold". Izz is held at Foerster's
  value: the yaw data determine mainly K_tau/Izz.
vehicle:
  preset: crazyflie2
  # Rotor geometry as the source notebook states it (0.028 m per axis, FLU,
  # m1 front-right ... m4 front-left, m1/m3 counter-clockwise).
  rotors:
    - {position: [0.028, -0.028, 0.0], spin: -1}
    - {position: [-0.028, -0.028, 0.0], spin: 1}
    - {position: [-0.028, 0.028, 0.0], spin: -1}
    - {position: [0.028, 0.028, 0.0], spin: 1}
  yaw_per_thrust: 0.005964552
identification:
  data:
    time: time_s
    time_unit: s
    gyro: [gyro_x_radps, gyro_y_radps, gyro_z_radps]
    gyro_unit: rad/s
    accel_z: acc_z_mps2
    accel_unit: m/s^2
    motors: [motor_m1_pwm, motor_m2_pwm, motor_m3_pwm, motor_m4_pwm]
    motor_full_scale: 65536
  logs:
    - name: log10
      file: ../../data/crazyflie/log10_30_66.csv
      windows: [[35.0, 60.0]]
      free:
        tau_bx: {initial: 0.0, lower: -1.0e-3, upper: 1.0e-3}
        tau_by: {initial: 0.0, lower: -1.0e-3, upper: 1.0e-3}
        tau_bz: {initial: 0.0, lower: -1.0e-3, upper: 1.0e-3}
    - name: log15
      file: ../../data/crazyflie/log15_52_92.csv
      windows: [[55.0, 85.0]]
      free:
        tau_bx: {initial: 0.0, lower: -1.0e-3, upper: 1.0e-3}
        tau_by: {initial: 0.0, lower: -1.0e-3, upper: 1.0e-3}
        tau_bz: {initial: 0.0, lower: -1.0e-3, upper: 1.0e-3}
        # The second flight's thrust per command relative to log10's (battery).
        thrust_scale: {initial: 1.0, lower: 0.5, upper: 2.0}
  validation:
    horizon: 0.05
    reference: crazyflie2
    logs:
      - {log: log10, windows: [[60.0, 65.9]]}
      - {log: log15, windows: [[52.5, 55.0], [85.0, 91.9]]}
  segment_length: 0.2
  gap_factor: 3
  loss: {kind: huber, scale: 3.0}
  noise: {method: residuals, first_stage_iterations: 10}
  linear_solver: sparse_schur
  max_iterations: 60
  function_tolerance: 1.0e-6
  threads: 2
  bootstrap: {replicates: 1000, block: 1.0, seed: 1}
  # Shared by both flights: the actuator, the inertias, the yaw constant and
  # the command delay (the same vehicle and firmware).
  free:
    T_m: {initial: 0.03, lower: 0.002, upper: 0.5}
    c0: {initial: 0.0, lower: -0.05, upper: 0.05}
    c1: {lower: -0.5, upper: 0.5}
    c2: {lower: 0.0, upper: 0.5}
    Jxx: {lower: 1.0e-6, upper: 1.0e-4}
    Jyy: {lower: 1.0e-6, upper: 1.0e-4}
    K_tau: {lower: 1.0e-4, upper: 0.05}
    delay: {initial: 0.0, lower: 0.0, upper: 0.08}
  reference_curves:
    Foerster 2015: [5.48e-04, 6.77e-02, 9.15e-02]
    Luis et al. 2016: [0.0, 0.0, 1.48e-1]
    Greiff 2017: [3.75e-04, -1.23e-04, 1.53e-01]
    Nguyen et al. 2023: [-1.30e-03, 1.75e-03, 1.25e-01]
