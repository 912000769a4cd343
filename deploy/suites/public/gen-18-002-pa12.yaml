# A generated board (cableroute-scenes/1): scene 2 of seed 18 (attempt 2),
# with the PA12 hose (E = 1e9 Pa). Drawn in the board's frame (clip 1 at the origin);
# `board` places it in the cell. SI units.
name: gen-18-002-pa12
cable:
  length_m: 1.0372
  mass_kg: 0.025575
  outer_diameter_m: 0.008
  inner_diameter_m: 0.006
  youngs_modulus_pa: 1000000000.0
  poisson_ratio: 0.4
  first_clip_arc_m: 0.15
clips:
- position_m: [0.0, 0.0, 0.1291]
  heading_rad: 0.0
  arc_to_next_m: 0.1325
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.1284, 0.0233, 0.125]
  heading_rad: -0.0067
  arc_to_next_m: 0.1985
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.3034, 0.013, 0.133]
  heading_rad: 0.1721
  arc_to_next_m: 0.1994
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.4598, 0.0864, 0.0907]
  heading_rad: 0.8752
  arc_to_next_m: 0.2068
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
- position_m: [0.6257, 0.1775, 0.0943]
  heading_rad: 1.0422
  radius_m: 0.015
  held_length_m: 0.01
  retention_force_n: 5.0
obstacles: []
board:
  position_m:
  - 0.4711
  - -0.3252
  - 0.0
  yaw_rad: 1.3076
generated:
  generator: cableroute-scenes/1
  seed: 18
  scene: 2
  attempt: 2
  hose: pa12
