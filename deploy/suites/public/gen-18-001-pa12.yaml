# A generated board (cableroute-scenes/1): scene 1 of seed 18 (attempt 0),
# with the PA12 hose (E = 1e9 Pa). Drawn in the board's frame (clip 1 at the origin);
# `board` places it in the cell. SI units.
name: gen-18-001-pa12
cable:
  length_m: 0.9401
  mass_kg: 0.023181
  outer_diameter_m: 0.008
  inner_diameter_m: 0.006
  youngs_modulus_pa: 1000000000.0
  poisson_ratio: 0.4
  first_clip_arc_m: 0.15
clips:
- position_m: [0.0, 0.0, 0.1262]
  heading_rad: 0.0
  arc_to_next_m: 0.1541
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.1321, -0.0355, 0.14]
  heading_rad: 0.4466
  arc_to_next_m: 0.2326
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.3155, -0.1067, 0.092]
  heading_rad: 0.4632
  arc_to_next_m: 0.2534
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.5409, -0.1335, 0.1254]
  heading_rad: -0.5838
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
obstacles: []
board:
  position_m:
  - 0.4905
  - -0.2786
  - 0.0
  yaw_rad: 1.8229
generated:
  generator: cableroute-scenes/1
  seed: 18
  scene: 1
  attempt: 0
  hose: pa12
