# A generated board (cableroute-scenes/1): scene 10 of seed 18 (attempt 22),
# with the soft tube (E = 1e8 Pa). Drawn in the board's frame (clip 1 at the origin);
# `board` places it in the cell. SI units.
name: gen-18-010-soft
cable:
  length_m: 1.0023
  mass_kg: 0.024714
  outer_diameter_m: 0.008
  inner_diameter_m: 0.006
  youngs_modulus_pa: 100000000.0
  poisson_ratio: 0.4
  first_clip_arc_m: 0.15
clips:
- position_m: [0.0, 0.0, 0.1003]
  heading_rad: 0.0
  arc_to_next_m: 0.2401
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.2302, -0.0034, 0.1447]
  heading_rad: 0.2541
  arc_to_next_m: 0.1662
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.3658, -0.0404, 0.1023]
  heading_rad: -1.0676
  arc_to_next_m: 0.1594
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.3945, -0.1769, 0.0969]
  heading_rad: -1.9948
  arc_to_next_m: 0.1366
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.4171, -0.301, 0.1008]
  heading_rad: -1.3982
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
obstacles:
- top_m: [0.2021, -0.0677, 0.2301]
  radius_m: 0.0091
- top_m: [0.3602, -0.1282, 0.1031]
  radius_m: 0.0051
board:
  position_m:
  - 0.5784
  - -0.2571
  - 0.0
  yaw_rad: 2.1666
generated:
  generator: cableroute-scenes/1
  seed: 18
  scene: 10
  attempt: 22
  hose: soft
