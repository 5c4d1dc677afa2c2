# qcd synthesize tests/app/cases/synthesis_small.yaml (pfoid_smc_bs)
# cost 0.0282377 -> 0.0241194; summed RMSE over 1 scenarios 0.285213 -> 0.265543 (6.9 % lower)
# A controller file (SPEC §14): the whole law that flies. Fly it with `controller: <this file>` in a case;
# qcd simulate, falsify, montecarlo, export and the Python module fly it exactly as written.
controller:
  type: pfoid_smc_bs
  reaching: second_order
  switching: tanh
  boundary_layer: 1
  max_tilt: 0.6108652381980153        # rad, the position loop's limit on phi_d and theta_d
  thrust_floor: 0.1      # a_g >= thrust_floor * g
  anti_windup: true
  filter_omega: 50      # rad/s, the attitude command filter (zeta = 1)
  dt_ctrl: 0.002         # s, the control period
  fractional: {method: soe, tolerance: 1e-06, window: 1000, omega_b: 0.001, omega_h: 1000, oustaloup_order: 5, tustin: false, first_order_hold: false}
  nominal_vehicle:   # the vehicle the law cancels with, by value
    name: "paper"
    source: "Seed paper Table 1 (Kumar & Dewan); km = 7.5e-7 N m s^2 reading the printed 7.5e-5 with Bouabdallah's OS4 pair (SPEC section 9 item 4); omega_max is this project's choice"
    m: 1.12
    g: 9.8
    l: 0.23
    Jxx: 0.0119
    Jyy: 0.0119
    Jzz: 0.0223
    Jr: 0.00085
    kf: 7.73213e-06
    km: 7.5e-07
    actuator: {kind: ideal, motor_lag: 0, speed_lag: 0.02, omega_max: 1200, c0: 0, c1: 0, c2: 0}
    rotors:
      - {position: [0.23, 0, 0], spin: 1}
      - {position: [0, 0.23, 0], spin: -1}
      - {position: [-0.23, 0, 0], spin: 1}
      - {position: [0, -0.23, 0], spin: -1}
    yaw_per_thrust: 0.09699785182090834
  gains:
    phi: {kp: 9, ki: 1.24, kd: 0.33, kf: 0.33, lambda: 1, k: 19, gamma: 1, eta: 1, a: 0.05, b: 0.5426851056784879}
    theta: {kp: 9, ki: 1.36, kd: 0.33, kf: 0.33, lambda: 1, k: 19, gamma: 1, eta: 1, a: 0.05, b: 0.5426851056784879}
    psi: {kp: 22.059895043699026, ki: 1, kd: 2.6131867214605298, kf: 0.5, lambda: 3, k: 10, gamma: 1, eta: 1, a: 0.05, b: 0.5426851056784879}
    z: {kp: 0, ki: 1, kd: 0.35000000035000006, kf: 0.5, lambda: 3, k: 10, gamma: 1, eta: 1, a: 0.05, b: 0.5426851056784879}
    x: {kp: 6, ki: 1, kd: 0.5, kf: 0.5, lambda: 3, k: 10, gamma: 1, eta: 1, a: 0.05, b: 0.5426851056784879}
    y: {kp: 6, ki: 1, kd: 0.5, kf: 0.5, lambda: 3, k: 10, gamma: 1, eta: 1, a: 0.05, b: 0.5426851056784879}
