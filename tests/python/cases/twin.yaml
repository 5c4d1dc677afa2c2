# The YAML twin of test_qcd.py's TWIN dictionary: a short PFOID-SMC-BS climb.
name: twin
description: "a short PFOID-SMC-BS climb, the dictionary twin of tests/python/cases/twin.yaml"
vehicle: paper
duration: 2.0
dt_ctrl: 0.001
substeps: 1
controller:
  type: pfoid_smc_bs
  nominal_vehicle: paper
  switching: tanh
  boundary_layer: 1.0
  gains: seed
trajectory: {type: step, from: [0, 0, 0], to: [0.5, 0.5, 1.0], smoothing_time: 0, psi: 0}
disturbances: {aero_amplitude: 1.0, sensor_amplitude: 1.0, external_scale: 0.1, seed: 7}
