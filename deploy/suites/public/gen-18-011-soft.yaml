# A generated board (cableroute-scenes/1): scene 11 of seed 18 (attempt 199),
# with the soft tube (E = 1e8 Pa). Drawn in the board's frame (clip 1 at the origin);
# `board` places it in the cell. SI units.
name: gen-18-011-soft
cable:
  length_m: 1.1981
  mass_kg: 0.029542
  outer_diameter_m: 0.008
  inner_diameter_m: 0.006
  youngs_modulus_pa: 100000000.0
  poisson_ratio: 0.4
  first_clip_arc_m: 0.15
clips:
- position_m: [0.0, 0.0, 0.1113]
  heading_rad: 0.0
  arc_to_next_m: 0.1703
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.1442, 0.0691, 0.102]
  heading_rad: -0.0447
  arc_to_next_m: 0.166
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.2603, 0.1549, 0.1255]
  heading_rad: 1.4742
  arc_to_next_m: 0.1431
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.2677, 0.2926, 0.137]
  heading_rad: 1.9072
  arc_to_next_m: 0.2351
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.1623, 0.4736, 0.1245]
  heading_rad: 1.3067
  arc_to_next_m: 0.1836
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.1159, 0.6285, 0.144]
  heading_rad: 1.8086
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
obstacles:
- top_m: [0.2288, 0.2767, 0.1788]
  radius_m: 0.0127
- top_m: [0.0213, 0.0701, 0.1616]
  radius_m: 0.0165
board:
  position_m:
  - 0.3771
  - -0.3181
  - 0.0
  yaw_rad: 0.0876
generated:
  generator: cableroute-scenes/1
  seed: 18
  scene: 11
  attempt: 199
  hose: soft
