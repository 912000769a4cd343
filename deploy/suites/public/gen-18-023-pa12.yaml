# A generated board (cableroute-scenes/1): scene 23 of seed 18 (attempt 0),
# with the PA12 hose (E = 1e9 Pa). Drawn in the board's frame (clip 1 at the origin);
# `board` places it in the cell. SI units.
name: gen-18-023-pa12
cable:
  length_m: 1.2689
  mass_kg: 0.031288
  outer_diameter_m: 0.008
  inner_diameter_m: 0.006
  youngs_modulus_pa: 1000000000.0
  poisson_ratio: 0.4
  first_clip_arc_m: 0.15
clips:
- position_m: [0.0, 0.0, 0.1069]
  heading_rad: 0.0
  arc_to_next_m: 0.1552
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.115, -0.0804, 0.1123]
  heading_rad: 0.1484
  arc_to_next_m: 0.2111
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.2964, -0.1482, 0.1212]
  heading_rad: -0.0025
  arc_to_next_m: 0.1917
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.4103, -0.0236, 0.1291]
  heading_rad: 0.5779
  arc_to_next_m: 0.1548
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.4795, 0.1005, 0.1139]
  heading_rad: 0.6124
  arc_to_next_m: 0.2561
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.563, 0.317, 0.1223]
  heading_rad: 1.4581
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
obstacles:
- top_m: [0.0371, 0.0583, 0.166]
  radius_m: 0.0113
board:
  position_m:
  - 0.3574
  - -0.3225
  - 0.0
  yaw_rad: 0.9985
generated:
  generator: cableroute-scenes/1
  seed: 18
  scene: 23
  attempt: 0
  hose: pa12
