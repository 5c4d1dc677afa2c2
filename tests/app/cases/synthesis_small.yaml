# A small synthesis for the browser test (tests/app/test_browser.cpp): the
# z and psi gains of PFOID-SMC-BS on a 2-s climb with a yaw turn.
name: synthesis_small
vehicle: paper
duration: 2.0
dt_ctrl: 0.002
controller:
  type: pfoid_smc_bs
  switching: tanh
  boundary_layer: 1.0
  gains:
    all: {kp: 6, ki: 1.0, kd: 0.5, lambda: 3, k: 10, gamma: 1, eta: 1, a: 0.8, b: 0.65}
    phi: {kp: 9, ki: 1.24, kd: 0.33, lambda: 1, k: 19}
    theta: {kp: 9, ki: 1.36, kd: 0.33, lambda: 1, k: 19}
trajectory: {type: step, from: [0, 0, 0], to: [0, 0, 0.5], psi: 0.3}
scenarios:
  - name: climb_and_turn
synthesis:
  free: {z: [kp, kd], psi: [kp, kd]}
  max_iterations: 4
  gradient_check: false
