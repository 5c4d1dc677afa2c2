# The gains `qcd design cases/design/paper_robust_short.yaml` certified,
# flown over the design's own box (mass ±10 %, s_en ∈ [0, 0.02],
# A_sn ∈ [0, 0.25]) and motor lags up to 20 ms — the Monte Carlo campaign of
# scripts/demo, beside the one of the seed's gains (paper_pfoid.yaml).
# The controller is the design's output, flown whole (`controller:` a
# controller file, SPEC §14, relative to this file), so run the design first:
#   qcd design cases/design/paper_robust_short.yaml --out reports/out/design_short
#   qcd montecarlo cases/falsify/paper_robust_short_designed.yaml --runs 200 --out DIR
name: paper_robust_short_designed
description: Designed gains of paper_robust_short, mass ±10 %, s_en 0-0.02, A_sn 0-0.25, T_m 0-20 ms
vehicle: paper
duration: 15.0
dt_ctrl: 0.001
substeps: 1
controller: ../../reports/out/design_short/gains.yaml
trajectory: {type: step, from: [0, 0, 0], to: [1, 1, 1], smoothing_time: 2, psi: 0}
disturbances:
  aero_amplitude: 1.0
  sensor_amplitude: 0.25
  external_scale: 0.02
  seed: 1
requirements:
  - {name: settle_x, formula: "settle(x, 2 %, 8 s)"}
  - {name: settle_y, formula: "settle(y, 2 %, 8 s)"}
  - {name: settle_z, formula: "settle(z, 2 %, 8 s)"}
  - {name: tilt, formula: "always (tilt <= 35 deg)"}
falsification:
  space:
    m: {relative: 0.1}
    s_en: [0, 0.02]
    A_sn: [0, 0.25]
    T_m: [0, 0.02]
  envelope: false
  screen: 32
  starts: 1
  iterations: 10
  budget: {simulations: 200, seconds: 300}
  seed: 1
  threads: 2
