# A generated board (cableroute-scenes/1): scene 14 of seed 18 (attempt 54),
# with the soft tube (E = 1e8 Pa). Drawn in the board's frame (clip 1 at the origin);
# `board` places it in the cell. SI units.
name: gen-18-014-soft
cable:
  length_m: 0.9951
  mass_kg: 0.024537
  outer_diameter_m: 0.008
  inner_diameter_m: 0.006
  youngs_modulus_pa: 100000000.0
  poisson_ratio: 0.4
  first_clip_arc_m: 0.15
clips:
- position_m: [0.0, 0.0, 0.1449]
  heading_rad: 0.0
  arc_to_next_m: 0.1692
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.1433, 0.0309, 0.106]
  heading_rad: -0.0359
  arc_to_next_m: 0.1888
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.255, -0.0906, 0.1393]
  heading_rad: -0.2866
  arc_to_next_m: 0.2117
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.3973, -0.2265, 0.1229]
  heading_rad: -0.4282
  arc_to_next_m: 0.1254
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.5057, -0.2837, 0.1195]
  heading_rad: -0.6127
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
obstacles:
- top_m: [0.0452, 0.0883, 0.1931]
  radius_m: 0.018
- top_m: [0.2815, -0.1748, 0.1615]
  radius_m: 0.0168
- top_m: [0.1206, -0.0314, 0.1793]
  radius_m: 0.0113
board:
  position_m:
  - 0.5528
  - -0.289
  - 0.0
  yaw_rad: 2.163
generated:
  generator: cableroute-scenes/1
  seed: 18
  scene: 14
  attempt: 54
  hose: soft
