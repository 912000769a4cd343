# A generated board (cableroute-scenes/1): scene 26 of seed 18 (attempt 10),
# with the soft tube (E = 1e8 Pa). Drawn in the board's frame (clip 1 at the origin);
# `board` places it in the cell. SI units.
name: gen-18-026-soft
cable:
  length_m: 1.0422
  mass_kg: 0.025698
  outer_diameter_m: 0.008
  inner_diameter_m: 0.006
  youngs_modulus_pa: 100000000.0
  poisson_ratio: 0.4
  first_clip_arc_m: 0.15
clips:
- position_m: [0.0, 0.0, 0.1012]
  heading_rad: 0.0
  arc_to_next_m: 0.1556
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.1494, 0.0172, 0.1132]
  heading_rad: 0.4358
  arc_to_next_m: 0.1828
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.3005, 0.1028, 0.0985]
  heading_rad: 0.8584
  arc_to_next_m: 0.2266
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.4257, 0.2818, 0.1428]
  heading_rad: 0.7796
  arc_to_next_m: 0.1772
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.5132, 0.4112, 0.1256]
  heading_rad: 0.9143
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
obstacles:
- top_m: [0.0047, 0.0614, 0.1576]
  radius_m: 0.0143
- top_m: [0.1873, 0.1024, 0.1265]
  radius_m: 0.0192
board:
  position_m:
  - 0.4416
  - -0.3287
  - 0.0
  yaw_rad: 0.8646
generated:
  generator: cableroute-scenes/1
  seed: 18
  scene: 26
  attempt: 10
  hose: soft
