# A generated board (cableroute-scenes/1): scene 22 of seed 18 (attempt 22),
# with the PA12 hose (E = 1e9 Pa). Drawn in the board's frame (clip 1 at the origin);
# `board` places it in the cell. SI units.
name: gen-18-022-pa12
cable:
  length_m: 1.0321
  mass_kg: 0.025449
  outer_diameter_m: 0.008
  inner_diameter_m: 0.006
  youngs_modulus_pa: 1000000000.0
  poisson_ratio: 0.4
  first_clip_arc_m: 0.15
clips:
- position_m: [0.0, 0.0, 0.0924]
  heading_rad: 0.0
  arc_to_next_m: 0.2023
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.1636, 0.062, 0.1328]
  heading_rad: 0.4678
  arc_to_next_m: 0.1759
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.2739, 0.1724, 0.0952]
  heading_rad: 1.2465
  arc_to_next_m: 0.1791
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.295, 0.3478, 0.1015]
  heading_rad: 1.3129
  arc_to_next_m: 0.1748
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.2796, 0.5051, 0.1339]
  heading_rad: 2.0572
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
obstacles:
- top_m: [0.2531, 0.4665, 0.1714]
  radius_m: 0.0193
board:
  position_m:
  - 0.419
  - -0.2886
  - 0.0
  yaw_rad: 0.4851
generated:
  generator: cableroute-scenes/1
  seed: 18
  scene: 22
  attempt: 22
  hose: pa12
