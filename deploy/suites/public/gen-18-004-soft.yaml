# A generated board (cableroute-scenes/1): scene 4 of seed 18 (attempt 2),
# with the soft tube (E = 1e8 Pa). Drawn in the board's frame (clip 1 at the origin);
# `board` places it in the cell. SI units.
name: gen-18-004-soft
cable:
  length_m: 0.7025
  mass_kg: 0.017322
  outer_diameter_m: 0.008
  inner_diameter_m: 0.006
  youngs_modulus_pa: 100000000.0
  poisson_ratio: 0.4
  first_clip_arc_m: 0.15
clips:
- position_m: [0.0, 0.0, 0.1099]
  heading_rad: 0.0
  arc_to_next_m: 0.1739
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.1682, 0.0104, 0.1242]
  heading_rad: 0.3824
  arc_to_next_m: 0.2286
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.3646, 0.0441, 0.1177]
  heading_rad: 0.9463
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
obstacles:
- top_m: [0.2548, 0.0612, 0.1667]
  radius_m: 0.0189
board:
  position_m:
  - 0.4949
  - -0.1836
  - 0.0
  yaw_rad: 1.4489
generated:
  generator: cableroute-scenes/1
  seed: 18
  scene: 4
  attempt: 2
  hose: soft
