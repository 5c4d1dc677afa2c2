name: crazyflie_log10
description: >
  Thrust curve, motor lag, roll/pitch inertias and yaw-torque constant of a
  Crazyflie 2.x from the real 1 kHz log log10 (data/crazyflie/README.md), over
  the window the source notebook fits (35-65 s on the boot clock). Izz is held
  at Foerster's value: the yaw data determine mainly K_tau/Izz.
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
  windows: [[35.0, 65.0]]
  segment_length: 0.2
  gap_factor: 3
  loss: {kind: huber, scale: 3.0}
  # The sensor noise of the (firmware-filtered) gyro is far below the model
  # error: whiten by the spread of a first fit's residuals instead.
  noise: {method: residuals, first_stage_iterations: 10}
  linear_solver: sparse_schur
  max_iterations: 60
  # Ceres' default convergence test (relative cost change below 1e-6): on the
  # real log the cost then changes in the 7th digit per step along flat
  # directions whose parameter change is far below the standard errors.
  function_tolerance: 1.0e-6
  threads: 2
  free:
    T_m: {initial: 0.03, lower: 0.002, upper: 0.5}
    c0: {initial: 0.0, lower: -0.05, upper: 0.05}
    c1: {lower: -0.5, upper: 0.5}
    c2: {lower: 0.0, upper: 0.5}
    Jxx: {lower: 1.0e-6, upper: 1.0e-4}
    Jyy: {lower: 1.0e-6, upper: 1.0e-4}
    K_tau: {lower: 1.0e-4, upper: 0.05}
    # Constant body torque (centre of mass off the rotor centre, mismatched
    # motors): the log hovers with a steady pitch and yaw command difference.
    tau_bx: {initial: 0.0, lower: -1.0e-3, upper: 1.0e-3}
    tau_by: {initial: 0.0, lower: -1.0e-3, upper: 1.0e-3}
    tau_bz: {initial: 0.0, lower: -1.0e-3, upper: 1.0e-3}
    # Transport delay of the logged commands before the motor lag.
    delay: {initial: 0.0, lower: 0.0, upper: 0.08}
  # Thrust curves quoted by the source notebook (N per rotor against the
  # normalised command; data/crazyflie/README.md).
  reference_curves:
    Foerster 2015: [5.48e-04, 6.77e-02, 9.15e-02]
    Luis et al. 2016: [0.0, 0.0, 1.48e-1]
    Greiff 2017: [3.75e-04, -1.23e-04, 1.53e-01]
    Nguyen et al. 2023: [-1.30e-03, 1.75e-03, 1.25e-01]
