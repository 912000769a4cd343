# A generated board (cableroute-scenes/1): scene 3 of seed 18 (attempt 22),
# with the PA12 hose (E = 1e9 Pa). Drawn in the board's frame (clip 1 at the origin);
# `board` places it in the cell. SI units.
name: gen-18-003-pa12
cable:
  length_m: 1.3526
  mass_kg: 0.033352
  outer_diameter_m: 0.008
  inner_diameter_m: 0.006
  youngs_modulus_pa: 1000000000.0
  poisson_ratio: 0.4
  first_clip_arc_m: 0.15
clips:
- position_m: [0.0, 0.0, 0.1058]
  heading_rad: 0.0
  arc_to_next_m: 0.2225
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.1961, 0.0111, 0.1184]
  heading_rad: -0.7101
  arc_to_next_m: 0.2569
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.2171, -0.2137, 0.1433]
  heading_rad: -1.0203
  arc_to_next_m: 0.1805
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.2337, -0.3758, 0.1065]
  heading_rad: -2.0017
  arc_to_next_m: 0.2386
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.187, -0.5941, 0.0916]
  heading_rad: -2.3827
  arc_to_next_m: 0.1541
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.0529, -0.6074, 0.1316]
  heading_rad: -2.7304
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
obstacles: []
board:
  position_m:
  - 0.6099
  - -0.3025
  - 0.0
  yaw_rad: 3.1051
generated:
  generator: cableroute-scenes/1
  seed: 18
  scene: 3
  attempt: 22
  hose: pa12
