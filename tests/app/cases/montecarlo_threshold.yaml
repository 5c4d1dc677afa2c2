# A Monte Carlo case whose failure probability is known in closed form
# (tests/app/test_montecarlo.cpp): the initial height offset is uniform on
# [0, 1] m and the requirement asks z <= 0.3 m at t = 0, so it fails exactly
# when the offset exceeds 0.3: P(fail) = 0.7.
name: montecarlo_threshold
vehicle: {preset: paper, actuator: {kind: ideal, speed_lag: 0.02}}
duration: 0.5
controller:
  type: smc_bs
  nominal_vehicle: paper
  switching: tanh
  boundary_layer: 1.0
  gains:
    all: {lambda: 2, k: 5, eta: 1}
trajectory: {type: step, from: [0, 0, 0], to: [0, 0, 0], smoothing_time: 0, psi: 0}
disturbances: {aero_amplitude: 0, sensor_amplitude: 0, external_scale: 0, seed: 1}
requirements:
  - {name: low_start, formula: "always[0, 0.0005] z <= 0.3"}
falsification:
  space:
    initial: {z: [0, 1]}
  envelope: false
  seed: 7
  threads: 2
