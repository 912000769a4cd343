# Configuration II of the paper: two intermediate clips, the tube lying close to them.
# Each stands 2 cm inside the tube's rest line (clip 2 on the bow between clips 1 and 4,
# clip 3 on the bow once clip 2 holds it). The fingers grasp the tube 3 cm before a clip,
# which keeps them off the clips whichever strategy slides there; so that sliding there
# needs avoiding something, a post stands 2.4 cm inside the rest line, 10 cm along it
# past clip 1 (its own repulsive region 3.2 cm, as in Configuration I). Following the tube
# by touch alone (the baseline) runs a finger into it; the field steers the fingers
# outside it. The sweep of `cableroute experiments` varies (W_L, W_G). Same tube as the
# default scenario. World frame: z up, SI units.
name: config-2
cable:
  length_m: 0.73
  mass_kg: 0.018
  outer_diameter_m: 0.008
  inner_diameter_m: 0.006
  youngs_modulus_pa: 1.0e8
  poisson_ratio: 0.4
  first_clip_arc_m: 0.15
clips:
  - position_m: [0.25, 0.00, 0.10]
    heading_rad: 0.3
    arc_to_next_m: 0.175
    radius_m: 0.015
  - position_m: [0.4134, 0.0458, 0.10]
    heading_rad: 0.329
    arc_to_next_m: 0.185
    radius_m: 0.015
  - position_m: [0.5912, 0.0542, 0.10]
    heading_rad: -0.295
    arc_to_next_m: 0.17
    radius_m: 0.015
  - position_m: [0.75, 0.00, 0.10]
    heading_rad: -0.3
    radius_m: 0.015
obstacles:
  - top_m: [0.3525, 0.0162, 0.12]
    radius_m: 0.012
    falloff_m: 0.032
