# A generated board (cableroute-scenes/1): scene 27 of seed 18 (attempt 839),
# with the soft tube (E = 1e8 Pa). Drawn in the board's frame (clip 1 at the origin);
# `board` places it in the cell. SI units.
name: gen-18-027-soft
cable:
  length_m: 1.1879
  mass_kg: 0.029291
  outer_diameter_m: 0.008
  inner_diameter_m: 0.006
  youngs_modulus_pa: 100000000.0
  poisson_ratio: 0.4
  first_clip_arc_m: 0.15
clips:
- position_m: [0.0, 0.0, 0.0991]
  heading_rad: 0.0
  arc_to_next_m: 0.1388
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.1252, 0.0485, 0.1147]
  heading_rad: 0.033
  arc_to_next_m: 0.148
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.2308, -0.0235, 0.0955]
  heading_rad: 0.2677
  arc_to_next_m: 0.1339
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.334, 0.0157, 0.1486]
  heading_rad: 0.3455
  arc_to_next_m: 0.2405
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.544, 0.0454, 0.1369]
  heading_rad: 0.7206
  arc_to_next_m: 0.2267
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.6382, 0.2262, 0.0929]
  heading_rad: 1.5497
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
obstacles:
- top_m: [0.3174, 0.0843, 0.2119]
  radius_m: 0.0158
- top_m: [0.7116, 0.2125, 0.1568]
  radius_m: 0.0177
board:
  position_m:
  - 0.4736
  - -0.3377
  - 0.0
  yaw_rad: 1.3015
generated:
  generator: cableroute-scenes/1
  seed: 18
  scene: 27
  attempt: 839
  hose: soft
