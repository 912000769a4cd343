# A generated board (cableroute-scenes/1): scene 8 of seed 18 (attempt 0),
# with the PA12 hose (E = 1e9 Pa). Drawn in the board's frame (clip 1 at the origin);
# `board` places it in the cell. SI units.
name: gen-18-008-pa12
cable:
  length_m: 0.6943
  mass_kg: 0.01712
  outer_diameter_m: 0.008
  inner_diameter_m: 0.006
  youngs_modulus_pa: 1000000000.0
  poisson_ratio: 0.4
  first_clip_arc_m: 0.15
clips:
- position_m: [0.0, 0.0, 0.1106]
  heading_rad: 0.0
  arc_to_next_m: 0.2471
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.2211, -0.0894, 0.1064]
  heading_rad: -0.4193
  arc_to_next_m: 0.1472
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.3595, -0.1024, 0.1305]
  heading_rad: -0.4687
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
obstacles:
- top_m: [0.2546, -0.1523, 0.1684]
  radius_m: 0.0111
- top_m: [0.0721, 0.0608, 0.1895]
  radius_m: 0.0143
board:
  position_m:
  - 0.491
  - -0.1869
  - 0.0
  yaw_rad: 1.8603
generated:
  generator: cableroute-scenes/1
  seed: 18
  scene: 8
  attempt: 0
  hose: pa12
