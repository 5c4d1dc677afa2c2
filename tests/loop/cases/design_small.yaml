# A small design case (issue 17's test): SMC-BS on the seed plant, a 1-m
# climb in 4 s, the attitude and z channels certified over mass ±10 % with
# the energy form. The starting k_z = 2 is below (1 + margin)·d⁺_z, so the
# first round's synthesis must raise it; the rest already holds. Only k_z is
# free: with λ_z free too the projected Gauss-Newton step of the synthesis
# stops at the corner (λ at its upper bound, k at its floor) where trajectory
# 1 climbs too slowly for the requirement (see bench/RESULTS.md, design loop).
name: design_small
vehicle: paper
duration: 4.0
dt_ctrl: 0.001
substeps: 1
controller:
  type: smc_bs
  nominal_vehicle: paper
  switching: tanh
  boundary_layer: 0.5
  gains:
    x: {lambda: 2, k: 20, eta: 1}
    y: {lambda: 2, k: 20, eta: 1}
    z: {lambda: 3, k: 2, eta: 1}
    phi: {lambda: 1, k: 19, eta: 1}
    theta: {lambda: 1, k: 19, eta: 1}
    psi: {lambda: 3, k: 20, eta: 1}
trajectory: {type: step, from: [0, 0, 0], to: [0, 0, 1], smoothing_time: 0, psi: 0}
disturbances: {aero_amplitude: 0.5, sensor_amplitude: 0, external_scale: 0.05, seed: 1}
requirements:
  - {name: settle_z, formula: "settle(z, 10 %, 3 s)"}
bound:
  horizon: 4.0
  channels: [phi, theta, psi, z]
  disturbances: {s_en: 0.05, A_ae: 0.5}
  states:
    phi: [-0.3, 0.3]
    theta: [-0.3, 0.3]
    psi: [-0.3, 0.3]
    phi_dot: [-3.0, 3.0]
    theta_dot: [-3.0, 3.0]
    psi_dot: [-3.0, 3.0]
    z_dot: [-3.0, 3.0]
    x_dot: [-1.0, 1.0]
    y_dot: [-1.0, 1.0]
  inputs:
    u_z: [0.0, 20.0]
    u_phi: [-1.0, 1.0]
    u_theta: [-1.0, 1.0]
    u_psi: [-0.2, 0.2]
  omega_bar: [-200.0, 200.0]
  options: {relative_gap: 1.0e-3, max_boxes: 20000}
certify:
  channels: [phi, theta, psi, z]
  parameters: {m: {relative: 0.1}}
  inequalities: [energy]
  width_limit: 0.25
  max_boxes: 200
  falsification: {points: 4, seed: 1, simulations: 16}
scenarios:
  - name: climb
synthesis:
  free: {z: [k]}
  bounds: {z: {k: [0.5, 40]}}
  max_iterations: 5
  gradient_check: false
  threads: 2
  samples: 200
design:
  max_rounds: 3
