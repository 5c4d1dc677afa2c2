# SMC-BS on the seed plant, trajectory 1 without disturbances, over a tight
# box (mass ±2 %, a 2-cm initial offset in x): every requirement holds with
# margin (qcd simulate: settle_x 0.017, settle_z 0.014, near 0.043).
name: falsify_gentle
vehicle: {preset: paper, actuator: {kind: ideal, speed_lag: 0.02}}
duration: 12.0
controller:
  type: smc_bs
  nominal_vehicle: paper
  switching: sign
  gains:
    x: {lambda: 2, k: 20, eta: 1}
    y: {lambda: 2, k: 20, eta: 1}
    z: {lambda: 2, k: 20, eta: 1}
    phi: {lambda: 1, k: 19, eta: 1}
    theta: {lambda: 1, k: 19, eta: 1}
    psi: {lambda: 3, k: 20, eta: 1}
trajectory: {type: step, from: [0, 0, 0], to: [1, 1, 1], smoothing_time: 0, psi: 0}
disturbances: {aero_amplitude: 0, sensor_amplitude: 0, external_scale: 0, seed: 1}
requirements:
  - {name: settle_x, formula: "settle(x, 2 %, 8 s)"}
  - {name: settle_z, formula: "settle(z, 2 %, 8 s)"}
  - {name: near, formula: "always[10, 12] pos_err <= 0.05"}
falsification:
  space:
    m: {relative: 0.02}
    initial: {x: [-0.02, 0.02]}
  screen: 6
  starts: 1
  iterations: 2
  budget: {simulations: 20, seconds: 120}
  seed: 3
  threads: 2
