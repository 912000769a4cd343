# A generated board (cableroute-scenes/1): scene 20 of seed 18 (attempt 0),
# with the soft tube (E = 1e8 Pa). Drawn in the board's frame (clip 1 at the origin);
# `board` places it in the cell. SI units.
name: gen-18-020-soft
cable:
  length_m: 0.6147
  mass_kg: 0.015157
  outer_diameter_m: 0.008
  inner_diameter_m: 0.006
  youngs_modulus_pa: 100000000.0
  poisson_ratio: 0.4
  first_clip_arc_m: 0.15
clips:
- position_m: [0.0, 0.0, 0.0985]
  heading_rad: 0.0
  arc_to_next_m: 0.1766
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.1185, 0.0994, 0.1099]
  heading_rad: 0.9972
  arc_to_next_m: 0.1381
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.2259, 0.1805, 0.119]
  heading_rad: 0.3977
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
obstacles:
- top_m: [0.0466, 0.0599, 0.1823]
  radius_m: 0.0092
board:
  position_m:
  - 0.5017
  - -0.1446
  - 0.0
  yaw_rad: 0.8961
generated:
  generator: cableroute-scenes/1
  seed: 18
  scene: 20
  attempt: 0
  hose: soft
