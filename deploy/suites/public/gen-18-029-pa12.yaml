# A generated board (cableroute-scenes/1): scene 29 of seed 18 (attempt 14),
# with the PA12 hose (E = 1e9 Pa). Drawn in the board's frame (clip 1 at the origin);
# `board` places it in the cell. SI units.
name: gen-18-029-pa12
cable:
  length_m: 0.9253
  mass_kg: 0.022816
  outer_diameter_m: 0.008
  inner_diameter_m: 0.006
  youngs_modulus_pa: 1000000000.0
  poisson_ratio: 0.4
  first_clip_arc_m: 0.15
clips:
- position_m: [0.0, 0.0, 0.0951]
  heading_rad: 0.0
  arc_to_next_m: 0.2064
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.1838, 0.0553, 0.13]
  heading_rad: -0.2474
  arc_to_next_m: 0.2177
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.3685, -0.0266, 0.1481]
  heading_rad: -0.1153
  arc_to_next_m: 0.2012
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.5635, -0.0009, 0.1227]
  heading_rad: 0.2489
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
obstacles:
- top_m: [0.2781, 0.085, 0.2167]
  radius_m: 0.0146
- top_m: [0.4484, 0.0047, 0.207]
  radius_m: 0.0065
- top_m: [0.1195, 0.1061, 0.1601]
  radius_m: 0.0123
board:
  position_m:
  - 0.527
  - -0.2815
  - 0.0
  yaw_rad: 1.6165
generated:
  generator: cableroute-scenes/1
  seed: 18
  scene: 29
  attempt: 14
  hose: pa12
