# SMC-BS on the seed plant, trajectory 1 with every disturbance off, and four SPEC §11 requirements.
name: req_demo
vehicle: {preset: paper, actuator: {kind: ideal, speed_lag: 0.02}}
duration: 15.0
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
  - {name: tilt, formula: "always (tilt <= 35 deg)"}
  - {name: near, formula: "always[10, 15] pos_err <= 0.05"}
