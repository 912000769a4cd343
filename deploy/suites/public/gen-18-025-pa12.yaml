# A generated board (cableroute-scenes/1): scene 25 of seed 18 (attempt 3),
# with the PA12 hose (E = 1e9 Pa). Drawn in the board's frame (clip 1 at the origin);
# `board` places it in the cell. SI units.
name: gen-18-025-pa12
cable:
  length_m: 0.9274
  mass_kg: 0.022867
  outer_diameter_m: 0.008
  inner_diameter_m: 0.006
  youngs_modulus_pa: 1000000000.0
  poisson_ratio: 0.4
  first_clip_arc_m: 0.15
clips:
- position_m: [0.0, 0.0, 0.1161]
  heading_rad: 0.0
  arc_to_next_m: 0.2283
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.2226, 0.0255, 0.1182]
  heading_rad: -0.2169
  arc_to_next_m: 0.1422
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.3257, -0.0637, 0.1156]
  heading_rad: -0.225
  arc_to_next_m: 0.2569
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.5573, -0.0577, 0.1372]
  heading_rad: -0.2613
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
obstacles:
- top_m: [0.2169, -0.0032, 0.1916]
  radius_m: 0.008
- top_m: [0.0223, 0.0783, 0.1837]
  radius_m: 0.0199
board:
  position_m:
  - 0.5168
  - -0.28
  - 0.0
  yaw_rad: 1.7015
generated:
  generator: cableroute-scenes/1
  seed: 18
  scene: 25
  attempt: 3
  hose: pa12
