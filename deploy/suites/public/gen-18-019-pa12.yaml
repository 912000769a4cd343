# A generated board (cableroute-scenes/1): scene 19 of seed 18 (attempt 121),
# with the PA12 hose (E = 1e9 Pa). Drawn in the board's frame (clip 1 at the origin);
# `board` places it in the cell. SI units.
name: gen-18-019-pa12
cable:
  length_m: 1.2059
  mass_kg: 0.029735
  outer_diameter_m: 0.008
  inner_diameter_m: 0.006
  youngs_modulus_pa: 1000000000.0
  poisson_ratio: 0.4
  first_clip_arc_m: 0.15
clips:
- position_m: [0.0, 0.0, 0.1497]
  heading_rad: 0.0
  arc_to_next_m: 0.1428
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.1107, -0.0471, 0.0974]
  heading_rad: -0.1535
  arc_to_next_m: 0.1967
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.2579, 0.0404, 0.133]
  heading_rad: 0.9903
  arc_to_next_m: 0.1506
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.3271, 0.1622, 0.127]
  heading_rad: 1.3854
  arc_to_next_m: 0.1729
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.3827, 0.3072, 0.1397]
  heading_rad: 1.3773
  arc_to_next_m: 0.2429
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.4584, 0.531, 0.1032]
  heading_rad: 1.0785
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
obstacles: []
board:
  position_m:
  - 0.4093
  - -0.35
  - 0.0
  yaw_rad: 0.6476
generated:
  generator: cableroute-scenes/1
  seed: 18
  scene: 19
  attempt: 121
  hose: pa12
