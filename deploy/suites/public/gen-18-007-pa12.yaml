# A generated board (cableroute-scenes/1): scene 7 of seed 18 (attempt 49),
# with the PA12 hose (E = 1e9 Pa). Drawn in the board's frame (clip 1 at the origin);
# `board` places it in the cell. SI units.
name: gen-18-007-pa12
cable:
  length_m: 1.1023
  mass_kg: 0.02718
  outer_diameter_m: 0.008
  inner_diameter_m: 0.006
  youngs_modulus_pa: 1000000000.0
  poisson_ratio: 0.4
  first_clip_arc_m: 0.15
clips:
- position_m: [0.0, 0.0, 0.1496]
  heading_rad: 0.0
  arc_to_next_m: 0.1767
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.1403, -0.0879, 0.1381]
  heading_rad: -0.6889
  arc_to_next_m: 0.2184
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.25, -0.2534, 0.1403]
  heading_rad: -1.5551
  arc_to_next_m: 0.1222
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.25, -0.3738, 0.1477]
  heading_rad: -1.8251
  arc_to_next_m: 0.133
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.2671, -0.4947, 0.1128]
  heading_rad: -1.5314
  arc_to_next_m: 0.152
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.2256, -0.6366, 0.1225]
  heading_rad: -2.1862
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
obstacles:
- top_m: [0.2802, -0.1391, 0.1961]
  radius_m: 0.0086
board:
  position_m:
  - 0.576
  - -0.3377
  - 0.0
  yaw_rad: 2.8041
generated:
  generator: cableroute-scenes/1
  seed: 18
  scene: 7
  attempt: 49
  hose: pa12
