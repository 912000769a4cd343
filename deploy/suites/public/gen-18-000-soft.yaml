# A generated board (cableroute-scenes/1): scene 0 of seed 18 (attempt 0),
# with the soft tube (E = 1e8 Pa). Drawn in the board's frame (clip 1 at the origin);
# `board` places it in the cell. SI units.
name: gen-18-000-soft
cable:
  length_m: 0.678
  mass_kg: 0.016718
  outer_diameter_m: 0.008
  inner_diameter_m: 0.006
  youngs_modulus_pa: 100000000.0
  poisson_ratio: 0.4
  first_clip_arc_m: 0.15
clips:
- position_m: [0.0, 0.0, 0.114]
  heading_rad: 0.0
  arc_to_next_m: 0.1703
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.1223, -0.0925, 0.1238]
  heading_rad: 0.0815
  arc_to_next_m: 0.2077
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.3108, -0.084, 0.1088]
  heading_rad: -0.5125
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
obstacles: []
board:
  position_m:
  - 0.4703
  - -0.161
  - 0.0
  yaw_rad: 1.8204
generated:
  generator: cableroute-scenes/1
  seed: 18
  scene: 0
  attempt: 0
  hose: soft
