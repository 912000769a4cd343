# A generated board (cableroute-scenes/1): scene 9 of seed 18 (attempt 5),
# with the soft tube (E = 1e8 Pa). Drawn in the board's frame (clip 1 at the origin);
# `board` places it in the cell. SI units.
name: gen-18-009-soft
cable:
  length_m: 0.8412
  mass_kg: 0.020742
  outer_diameter_m: 0.008
  inner_diameter_m: 0.006
  youngs_modulus_pa: 100000000.0
  poisson_ratio: 0.4
  first_clip_arc_m: 0.15
clips:
- position_m: [0.0, 0.0, 0.1314]
  heading_rad: 0.0
  arc_to_next_m: 0.1387
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.1209, -0.0348, 0.1066]
  heading_rad: -0.7191
  arc_to_next_m: 0.2309
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.2295, -0.2173, 0.1344]
  heading_rad: -1.267
  arc_to_next_m: 0.1716
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.3035, -0.3706, 0.1459]
  heading_rad: -1.2501
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
obstacles:
- top_m: [0.1869, 0.0048, 0.1471]
  radius_m: 0.02
- top_m: [0.0535, -0.0713, 0.1457]
  radius_m: 0.0168
board:
  position_m:
  - 0.5377
  - -0.2393
  - 0.0
  yaw_rad: 2.4929
generated:
  generator: cableroute-scenes/1
  seed: 18
  scene: 9
  attempt: 5
  hose: soft
