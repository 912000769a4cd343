# A generated board (cableroute-scenes/1): scene 24 of seed 18 (attempt 0),
# with the soft tube (E = 1e8 Pa). Drawn in the board's frame (clip 1 at the origin);
# `board` places it in the cell. SI units.
name: gen-18-024-soft
cable:
  length_m: 0.7098
  mass_kg: 0.017502
  outer_diameter_m: 0.008
  inner_diameter_m: 0.006
  youngs_modulus_pa: 100000000.0
  poisson_ratio: 0.4
  first_clip_arc_m: 0.15
clips:
- position_m: [0.0, 0.0, 0.1187]
  heading_rad: 0.0
  arc_to_next_m: 0.2335
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.1731, 0.1213, 0.1202]
  heading_rad: -0.1131
  arc_to_next_m: 0.1763
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.3156, 0.1864, 0.102]
  heading_rad: 0.4356
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
obstacles:
- top_m: [0.1822, 0.174, 0.1645]
  radius_m: 0.0182
- top_m: [0.2495, 0.225, 0.1728]
  radius_m: 0.0107
board:
  position_m:
  - 0.5069
  - -0.1833
  - 0.0
  yaw_rad: 1.0328
generated:
  generator: cableroute-scenes/1
  seed: 18
  scene: 24
  attempt: 0
  hose: soft
