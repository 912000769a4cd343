# A generated board (cableroute-scenes/1): scene 15 of seed 18 (attempt 280),
# with the soft tube (E = 1e8 Pa). Drawn in the board's frame (clip 1 at the origin);
# `board` places it in the cell. SI units.
name: gen-18-015-soft
cable:
  length_m: 1.2111
  mass_kg: 0.029863
  outer_diameter_m: 0.008
  inner_diameter_m: 0.006
  youngs_modulus_pa: 100000000.0
  poisson_ratio: 0.4
  first_clip_arc_m: 0.15
clips:
- position_m: [0.0, 0.0, 0.1202]
  heading_rad: 0.0
  arc_to_next_m: 0.1951
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.175, 0.0639, 0.1323]
  heading_rad: 0.082
  arc_to_next_m: 0.1533
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.3101, 0.0113, 0.1346]
  heading_rad: -0.6318
  arc_to_next_m: 0.2401
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.5094, -0.0726, 0.093]
  heading_rad: -0.8862
  arc_to_next_m: 0.1312
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.5215, -0.1921, 0.1149]
  heading_rad: -1.853
  arc_to_next_m: 0.1914
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.5563, -0.3659, 0.1423]
  heading_rad: -1.9729
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
obstacles:
- top_m: [0.6183, -0.3058, 0.1977]
  radius_m: 0.006
- top_m: [0.3694, -0.0482, 0.1972]
  radius_m: 0.0086
- top_m: [0.489, -0.3023, 0.1159]
  radius_m: 0.0191
board:
  position_m:
  - 0.6032
  - -0.3329
  - 0.0
  yaw_rad: 2.1412
generated:
  generator: cableroute-scenes/1
  seed: 18
  scene: 15
  attempt: 280
  hose: soft
