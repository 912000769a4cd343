# A generated board (cableroute-scenes/1): scene 6 of seed 18 (attempt 23),
# with the soft tube (E = 1e8 Pa). Drawn in the board's frame (clip 1 at the origin);
# `board` places it in the cell. SI units.
name: gen-18-006-soft
cable:
  length_m: 0.9879
  mass_kg: 0.024359
  outer_diameter_m: 0.008
  inner_diameter_m: 0.006
  youngs_modulus_pa: 100000000.0
  poisson_ratio: 0.4
  first_clip_arc_m: 0.15
clips:
- position_m: [0.0, 0.0, 0.095]
  heading_rad: 0.0
  arc_to_next_m: 0.1344
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.1048, -0.0637, 0.1166]
  heading_rad: -0.645
  arc_to_next_m: 0.1709
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.2434, -0.1203, 0.118]
  heading_rad: 0.3655
  arc_to_next_m: 0.1478
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.3625, -0.171, 0.1182]
  heading_rad: -0.0382
  arc_to_next_m: 0.2348
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.5865, -0.2151, 0.1467]
  heading_rad: -0.3412
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
obstacles:
- top_m: [0.2308, -0.1713, 0.1794]
  radius_m: 0.0072
board:
  position_m:
  - 0.4821
  - -0.3124
  - 0.0
  yaw_rad: 1.922
generated:
  generator: cableroute-scenes/1
  seed: 18
  scene: 6
  attempt: 23
  hose: soft
