# A generated board (cableroute-scenes/1): scene 21 of seed 18 (attempt 0),
# with the soft tube (E = 1e8 Pa). Drawn in the board's frame (clip 1 at the origin);
# `board` places it in the cell. SI units.
name: gen-18-021-soft
cable:
  length_m: 0.814
  mass_kg: 0.020071
  outer_diameter_m: 0.008
  inner_diameter_m: 0.006
  youngs_modulus_pa: 100000000.0
  poisson_ratio: 0.4
  first_clip_arc_m: 0.15
clips:
- position_m: [0.0, 0.0, 0.1053]
  heading_rad: 0.0
  arc_to_next_m: 0.1469
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.1149, -0.07, 0.1099]
  heading_rad: -0.999
  arc_to_next_m: 0.1647
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.2184, -0.1774, 0.1203]
  heading_rad: -1.3912
  arc_to_next_m: 0.2024
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.3576, -0.2942, 0.0935]
  heading_rad: -1.4164
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
obstacles:
- top_m: [0.0013, -0.0607, 0.1427]
  radius_m: 0.0154
board:
  position_m:
  - 0.5103
  - -0.2315
  - 0.0
  yaw_rad: 2.2721
generated:
  generator: cableroute-scenes/1
  seed: 18
  scene: 21
  attempt: 0
  hose: soft
