# Gain synthesis of PFOID-SMC-BS (issue 5) on four scenarios of the seed's
# tests: trajectory 1 nominal, trajectory 1 with the 8 s gust, trajectory 1
# with the gust and +20 % mass, and the helix (trajectory 2) with the 25 s
# gust; all with the seed's aerodynamic and sensor terms and s_en = 0.1.
# Starts from the seed's Table 2 gains; every gain of every channel and the
# orders a, b are free (50 parameters).
#   qcd synthesize cases/synthesis/pfoid_default.yaml --out out/synth
# DIR/gains.yaml is the whole controller (SPEC §14): fly it in any of these
# cases with `controller: DIR/gains.yaml` (the file keeps their settings).
name: pfoid_default
description: "PFOID-SMC-BS synthesis on T1 nominal, T1 wind, T1 wind +20 % mass, helix wind (s_en = 0.1)"
vehicle: paper
duration: 15.0
dt_ctrl: 0.001
substeps: 1
controller:
  type: pfoid_smc_bs
  nominal_vehicle: paper
  # The design runs and the before/after evaluation both use this boundary layer.
  switching: tanh
  boundary_layer: 1.0
  gains: seed
trajectory: {type: step, from: [0, 0, 0], to: [1, 1, 1], smoothing_time: 0, psi: 0}
disturbances:
  aero_amplitude: 1.0
  sensor_amplitude: 1.0
  external_scale: 0.1
  seed: 1
scenarios:
  - name: t1_nominal
  - name: t1_wind
    disturbances:
      aero_amplitude: 1.0
      sensor_amplitude: 1.0
      external_scale: 0.1
      seed: 2
      gust: {enabled: true, peak: 3.0, start: 8.0, ramp: 1.0, direction: [1, 1, 0], drag: 0.3, moment: 0.0}
  - name: t1_wind_mass_plus20
    mass_scale: 1.2
    disturbances:
      aero_amplitude: 1.0
      sensor_amplitude: 1.0
      external_scale: 0.1
      seed: 3
      gust: {enabled: true, peak: 3.0, start: 8.0, ramp: 1.0, direction: [1, 1, 0], drag: 0.3, moment: 0.0}
  - name: helix_wind
    duration: 50.0
    trajectory: {type: helix, radius: 1.0, omega: 0.5, climb_rate: 0.1, psi: 0}
    disturbances:
      aero_amplitude: 1.0
      sensor_amplitude: 1.0
      external_scale: 0.1
      seed: 4
      gust: {enabled: true, peak: 3.0, start: 25.0, ramp: 1.0, direction: [1, 1, 0], drag: 0.3, moment: 0.0}
synthesis:
  dt_ctrl: 0.002          # design runs: 2 ms (at 4 ms the seed attitude loop with Phi = 1 sits at the discrete boundary-layer limit and its sensitivities explode); evaluation at 1 ms
  samples: 300            # residual samples per scenario and channel
  fractional_tolerance: 1.0e-4
  max_iterations: 14      # 38-39 s on 2 cores with the quadratic line search, see bench/RESULTS.md
  threads: 2
  gradient_check: true
  # Ceres' projected line search: quadratic interpolation costs a double run per
  # trial step, cubic (the default) a whole Jet run. Measured on this case:
  # 11 Jacobians instead of 41 line-search gradients, cost 2.741 -> 1.302 (cubic 1.385).
  line_search: quadratic
  margin: 0.05
  # d+ per channel: the seed's |A_ae| + A_sn + s_en·max|d_ext| (1 + 1 + 0.1·9 rotational,
  # 1 + 1 + 0.1·7 yaw, 1 + 1 + 0.1·22 translational) plus the gust drag 0.3·3/m;
  # replace by `qcd bound` results when available.
  d_plus: {phi: 2.9, theta: 2.9, psi: 2.7, z: 4.2, x: 5.0, y: 5.0}
  weights:
    tracking: {phi: 1.0, theta: 1.0, psi: 1.0, z: 1.0, x: 1.0, y: 1.0}
    # each scenario's squared error per channel divided by its RMSE at the start:
    # the cost's gradient there is that of the summed RMSE the report compares
    normalise_tracking: true
    effort: 0.0
    chattering: 1.0e-6
