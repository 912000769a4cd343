# A generated board (cableroute-scenes/1): scene 12 of seed 18 (attempt 6),
# with the PA12 hose (E = 1e9 Pa). Drawn in the board's frame (clip 1 at the origin);
# `board` places it in the cell. SI units.
name: gen-18-012-pa12
cable:
  length_m: 0.6552
  mass_kg: 0.016156
  outer_diameter_m: 0.008
  inner_diameter_m: 0.006
  youngs_modulus_pa: 1000000000.0
  poisson_ratio: 0.4
  first_clip_arc_m: 0.15
clips:
- position_m: [0.0, 0.0, 0.1225]
  heading_rad: 0.0
  arc_to_next_m: 0.157
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.1423, -0.0413, 0.0935]
  heading_rad: -0.2141
  arc_to_next_m: 0.1982
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.3042, 0.0241, 0.1053]
  heading_rad: 1.2259
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
obstacles:
- top_m: [0.3688, -0.0013, 0.1784]
  radius_m: 0.0118
- top_m: [0.3206, -0.0576, 0.1502]
  radius_m: 0.0141
- top_m: [0.0083, -0.0618, 0.1371]
  radius_m: 0.0178
board:
  position_m:
  - 0.473
  - -0.1526
  - 0.0
  yaw_rad: 1.4808
generated:
  generator: cableroute-scenes/1
  seed: 18
  scene: 12
  attempt: 6
  hose: pa12
