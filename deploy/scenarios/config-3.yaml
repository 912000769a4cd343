# Configuration III of the paper: one intermediate clip and two obstacles whose repulsive
# regions (d_h = 5 cm) overlap across the way the tube goes: they stand 4.7 cm to either
# side of its rest line, 12 cm along it past clip 1. Round (no reshaping, or Γ_min =
# 2·d_h = 10 cm) the regions close the way and the planner is stuck in front of them;
# reshaped with the paper's Γ_min of 5 to 8.75 cm they reach at most 4.375 cm across the
# way and the planner passes between them. Their tops (12 cm, apex 13.2 cm, the tube at
# 10 cm) stay below the gripper's palm, which is wider than the gap between them. Clip 2 stands 2.2 cm inside
# the tube's rest line as in Configuration I (the baseline runs a finger into it). Same
# tube as the default scenario. World frame: z up, SI units.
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
  - top_m: [0.393, 0.090, 0.12]
    radius_m: 0.012
  - top_m: [0.428, 0.003, 0.12]
    radius_m: 0.012
planner:
  field:
    reshape: true
    gamma_min_m: 0.075
