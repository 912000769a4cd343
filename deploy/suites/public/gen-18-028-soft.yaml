# A generated board (cableroute-scenes/1): scene 28 of seed 18 (attempt 3),
# with the soft tube (E = 1e8 Pa). Drawn in the board's frame (clip 1 at the origin);
# `board` places it in the cell. SI units.
name: gen-18-028-soft
cable:
  length_m: 0.7379
  mass_kg: 0.018195
  outer_diameter_m: 0.008
  inner_diameter_m: 0.006
  youngs_modulus_pa: 100000000.0
  poisson_ratio: 0.4
  first_clip_arc_m: 0.15
clips:
- position_m: [0.0, 0.0, 0.1168]
  heading_rad: 0.0
  arc_to_next_m: 0.2447
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.2376, 0.0186, 0.0992]
  heading_rad: -0.1049
  arc_to_next_m: 0.1932
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.4146, 0.0764, 0.0991]
  heading_rad: 0.5875
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
obstacles:
- top_m: [0.3168, 0.1021, 0.1776]
  radius_m: 0.0196
- top_m: [0.036, 0.0567, 0.1669]
  radius_m: 0.0052
- top_m: [0.3985, -0.0155, 0.1735]
  radius_m: 0.018
board:
  position_m:
  - 0.4892
  - -0.2108
  - 0.0
  yaw_rad: 1.3934
generated:
  generator: cableroute-scenes/1
  seed: 18
  scene: 28
  attempt: 3
  hose: soft
