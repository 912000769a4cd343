# A generated board (cableroute-scenes/1): scene 13 of seed 18 (attempt 49),
# with the PA12 hose (E = 1e9 Pa). Drawn in the board's frame (clip 1 at the origin);
# `board` places it in the cell. SI units.
name: gen-18-013-pa12
cable:
  length_m: 0.8105
  mass_kg: 0.019985
  outer_diameter_m: 0.008
  inner_diameter_m: 0.006
  youngs_modulus_pa: 1000000000.0
  poisson_ratio: 0.4
  first_clip_arc_m: 0.15
clips:
- position_m: [0.0, 0.0, 0.1444]
  heading_rad: 0.0
  arc_to_next_m: 0.1348
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.1173, 0.0434, 0.1272]
  heading_rad: 0.7854
  arc_to_next_m: 0.1373
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.2179, 0.1328, 0.1174]
  heading_rad: 0.9642
  arc_to_next_m: 0.2384
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.3646, 0.2938, 0.1469]
  heading_rad: 1.0024
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
obstacles:
- top_m: [0.1019, 0.0929, 0.1733]
  radius_m: 0.0108
- top_m: [0.4215, 0.2547, 0.1493]
  radius_m: 0.0181
- top_m: [0.2836, 0.2975, 0.1883]
  radius_m: 0.0129
board:
  position_m:
  - 0.479
  - -0.2341
  - 0.0
  yaw_rad: 0.8741
generated:
  generator: cableroute-scenes/1
  seed: 18
  scene: 13
  attempt: 49
  hose: pa12
