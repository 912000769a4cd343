# A generated board (cableroute-scenes/1): scene 17 of seed 18 (attempt 1),
# with the soft tube (E = 1e8 Pa). Drawn in the board's frame (clip 1 at the origin);
# `board` places it in the cell. SI units.
name: gen-18-017-soft
cable:
  length_m: 0.8415
  mass_kg: 0.020749
  outer_diameter_m: 0.008
  inner_diameter_m: 0.006
  youngs_modulus_pa: 100000000.0
  poisson_ratio: 0.4
  first_clip_arc_m: 0.15
clips:
- position_m: [0.0, 0.0, 0.0987]
  heading_rad: 0.0
  arc_to_next_m: 0.2236
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.2137, 0.0566, 0.0986]
  heading_rad: 0.4614
  arc_to_next_m: 0.1387
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.3404, 0.0611, 0.0961]
  heading_rad: -0.4291
  arc_to_next_m: 0.1792
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.502, 0.0879, 0.121]
  heading_rad: 0.2284
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
obstacles: []
board:
  position_m:
  - 0.5101
  - -0.2548
  - 0.0
  yaw_rad: 1.4033
generated:
  generator: cableroute-scenes/1
  seed: 18
  scene: 17
  attempt: 1
  hose: soft
