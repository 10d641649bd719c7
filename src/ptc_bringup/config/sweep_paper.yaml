# ptc sweep src/ptc_bringup/config/sweep_paper.yaml
# Does the prescribed time hold across initial offsets, disturbances and model error?
# The paper's law (T = 6, k+theta = 5, eta = 0.005, alpha = 2, zeta = 0.4) beside the
# fixed-gain baseline on the same runs; 2 x 3 x 20 = 120 runs of the first 8 s of the
# pick-and-place (past T).  Field reference: ptc_bringup/sweep/spec.py.
seed: 2026
samples: 20
duration_s: 8
grid:
  gain_schedule: [clipped, fixed]
  mass_scale: [0.8, 1.0, 1.2]
random:
  offset_deg: {uniform: [5, 40]}
  offset_direction: random
  disturbance_amplitude_nm: {uniform: [0.0, 0.1]}
  disturbance_bias_nm: {choice: [0.0, 0.05]}
