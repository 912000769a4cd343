# The default scenario: a flexible tube (a wire-harness branch, E = 1e8 Pa; the paper's
# PA12 hose is 10 times stiffer, see configuration scenarios), both ends held by clips 1
# and 3 whose headings bow it sideways (it lies flat, at clip height), and one
# intermediate clip 5 cm inside the bow that the tube must be routed into.
# World frame: z up, SI units.
name: default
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
    arc_to_next_m: 0.21
    radius_m: 0.015
  - position_m: [0.50, 0.008, 0.10]
    heading_rad: 0.0
    arc_to_next_m: 0.21
    radius_m: 0.015
  - position_m: [0.70, 0.00, 0.10]
    heading_rad: -0.3
    radius_m: 0.015
obstacles: []
