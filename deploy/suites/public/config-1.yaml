# Configuration I of the paper: the tube passes close to an intermediate clip and enters
# its repulsive region (radius planner.field.falloff_m, swept from 5 to 9 cm by
# `cableroute experiments`) almost head-on: clip 2 stands 2.2 cm inside the tube's rest
# line (the bow between clips 1 and 3 peaks at y = 6.5 cm). The fingers grasp the tube
# 3 cm before a clip (the supervisor's grasp point), which keeps them off clip 2 whichever
# strategy slides there; so that sliding there needs avoiding something, a post stands
# 2.4 cm inside the rest line, 11 cm along it past clip 1. Following the tube by touch
# alone (the baseline), whose straight steps cut inside the bow, runs a finger into it;
# the field steers the fingers outside it, pulling the tube out by a centimetre. The
# post has its own repulsive region of 3.2 cm (just past its radius and the fingers'
# reach), so the sweep varies the clips' only. Clips take the tube only from the gripper
# (in the simulated cell they do not touch the tube). Same tube as the default scenario.
# World frame: z up, SI units.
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
obstacles:
  - top_m: [0.4106, 0.0206, 0.12]
    radius_m: 0.012
    falloff_m: 0.032
