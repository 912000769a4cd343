# Configuration I of the paper: the tube passes close to an intermediate clip and enters
# its repulsive region (radius planner.field.falloff_m, swept from 5 to 9 cm by
# `cableroute experiments`) almost head-on. Clip 2 stands 2.2 cm inside the tube's rest
# line (the bow between clips 1 and 3 peaks at y = 6.5 cm), so following the tube by
# touch alone (the baseline) runs a finger into it (finger half-width 1 cm + clip radius
# 1.5 cm > 2.2 cm); the field steers the fingers past it, and the clipping skill then
# lays the tube in. Clips take the tube
# only from the gripper (in the simulated cell they do not touch the tube). Same tube as
# the default scenario. World frame: z up, SI units.
name: config-1
cable:
  length_m: 0.73
  mass_kg: 0.018
  outer_diameter_m: 0.008
  inner_diameter_m: 0.006
  youngs_modulus_pa: 1.0e8
  poisson_ratio: 0.4
  first_clip_arc_m: 0.15
clips:
  - position_m: [0.30, 0.00, 0.10]
    heading_rad: 0.3
    arc_to_next_m: 0.212
    radius_m: 0.015
  - position_m: [0.50, 0.043, 0.10]
    heading_rad: 0.0
    arc_to_next_m: 0.212
    radius_m: 0.015
  - position_m: [0.70, 0.00, 0.10]
    heading_rad: -0.3
    radius_m: 0.015
obstacles: []
