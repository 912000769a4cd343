# A generated board (cableroute-scenes/1): scene 16 of seed 18 (attempt 1),
# with the PA12 hose (E = 1e9 Pa). Drawn in the board's frame (clip 1 at the origin);
# `board` places it in the cell. SI units.
name: gen-18-016-pa12
cable:
  length_m: 0.7471
  mass_kg: 0.018422
  outer_diameter_m: 0.008
  inner_diameter_m: 0.006
  youngs_modulus_pa: 1000000000.0
  poisson_ratio: 0.4
  first_clip_arc_m: 0.15
clips:
- position_m: [0.0, 0.0, 0.1026]
  heading_rad: 0.0
  arc_to_next_m: 0.244
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.2317, 0.0117, 0.1275]
  heading_rad: 0.0024
  arc_to_next_m: 0.2031
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.3573, -0.1118, 0.1417]
  heading_rad: -0.6934
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
obstacles: []
board:
  position_m:
  - 0.5329
  - -0.1871
  - 0.0
  yaw_rad: 1.8495
generated:
  generator: cableroute-scenes/1
  seed: 18
  scene: 16
  attempt: 1
  hose: pa12
