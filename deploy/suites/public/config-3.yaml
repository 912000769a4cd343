# Configuration III of the paper: one intermediate clip and two obstacles whose repulsive
# regions (d_h = 5 cm) overlap across the way the tube goes: they stand 4.7 cm to either
# side of its rest line, 12 cm along it past clip 1. Round (no reshaping, or Γ_min = 2·d_h
# = 10 cm) the regions close the way and the planner is stuck in front of them; reshaped
# with the paper's Γ_min of 5 to 8.75 cm they reach at most 4.375 cm across the way and
# the planner passes between them. Their tops (12 cm, apex 13.2 cm, the tube at 10 cm) stay
# below the gripper's palm, which is wider than the gap between them. The pair leaves the
# rest line clear, so, as in Configurations I and II, a post (its own repulsive region
# 3.2 cm) stands 2.2 cm inside the rest line past them, 18 cm along it: following the tube
# by touch alone (the baseline) runs a finger into it; the field steers the fingers
# outside it. Clip 2 stands 2.2 cm inside the tube's rest line, 26 cm along it from clip 1
# (the span is longer than in Configuration I to make room for the post between the pair
# and the grasp point). Same tube as the default scenario. World frame: z up, SI units.
name: config-3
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
    arc_to_next_m: 0.2593
    radius_m: 0.015
  - position_m: [0.5486, 0.0404, 0.10]
    heading_rad: -0.068
    arc_to_next_m: 0.2207
    radius_m: 0.015
  - position_m: [0.76, 0.00, 0.10]
    heading_rad: -0.3
    radius_m: 0.015
obstacles:
  - top_m: [0.3975, 0.0856, 0.12]
    radius_m: 0.012
  - top_m: [0.4279, -0.0032, 0.12]
    radius_m: 0.012
  - top_m: [0.4747, 0.0355, 0.12]
    radius_m: 0.012
    falloff_m: 0.032
planner:
  field:
    reshape: true
    gamma_min_m: 0.075
