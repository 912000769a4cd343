# A generated board (cableroute-scenes/1): scene 18 of seed 18 (attempt 15),
# with the soft tube (E = 1e8 Pa). Drawn in the board's frame (clip 1 at the origin);
# `board` places it in the cell. SI units.
name: gen-18-018-soft
cable:
  length_m: 1.2002
  mass_kg: 0.029594
  outer_diameter_m: 0.008
  inner_diameter_m: 0.006
  youngs_modulus_pa: 100000000.0
  poisson_ratio: 0.4
  first_clip_arc_m: 0.15
clips:
- position_m: [0.0, 0.0, 0.1228]
  heading_rad: 0.0
  arc_to_next_m: 0.2566
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.2206, 0.0892, 0.1121]
  heading_rad: 0.9713
  arc_to_next_m: 0.1959
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.2573, 0.2609, 0.1414]
  heading_rad: 1.5544
  arc_to_next_m: 0.1842
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.1873, 0.4108, 0.1]
  heading_rad: 2.0841
  arc_to_next_m: 0.2635
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.1857, 0.6399, 0.0964]
  heading_rad: 1.7295
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
obstacles: []
board:
  position_m:
  - 0.3982
  - -0.3317
  - 0.0
  yaw_rad: 0.1893
generated:
  generator: cableroute-scenes/1
  seed: 18
  scene: 18
  attempt: 15
  hose: soft
