# A generated board (cableroute-scenes/1): scene 5 of seed 18 (attempt 2),
# with the PA12 hose (E = 1e9 Pa). Drawn in the board's frame (clip 1 at the origin);
# `board` places it in the cell. SI units.
name: gen-18-005-pa12
cable:
  length_m: 0.8282
  mass_kg: 0.020421
  outer_diameter_m: 0.008
  inner_diameter_m: 0.006
  youngs_modulus_pa: 1000000000.0
  poisson_ratio: 0.4
  first_clip_arc_m: 0.15
clips:
- position_m: [0.0, 0.0, 0.1253]
  heading_rad: 0.0
  arc_to_next_m: 0.1323
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.1294, -0.0155, 0.1094]
  heading_rad: -0.1918
  arc_to_next_m: 0.2266
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.3244, -0.0008, 0.1332]
  heading_rad: 0.2078
  arc_to_next_m: 0.1693
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.4828, 0.0249, 0.1339]
  heading_rad: -0.2765
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
obstacles:
- top_m: [0.4603, -0.0242, 0.2135]
  radius_m: 0.0122
board:
  position_m:
  - 0.4886
  - -0.2417
  - 0.0
  yaw_rad: 1.5137
generated:
  generator: cableroute-scenes/1
  seed: 18
  scene: 5
  attempt: 2
  hose: pa12
