# The simulated cell: the sim drivers, the same tool and workspace as the GoFa cell.
name: sim
robot:
  driver: sim
  tool:
    name: tGripperPads
    tcp_m: [0.0, 0.0, 0.182]
    mass_kg: 0.9
  gripper:
    geometry:                                 # the simulated gripper (shared/gripper.py's defaults);
                                              # heights along z_E from the TCP (the pads' centre)
      estimated: false                        # the simulation is built from these numbers
      pad_length_m: 0.02                      # along x (the cable)
      pad_thickness_m: 0.003                  # along y (the closing axis)
      pad_height_m: 0.016                     # along z, centred on the TCP
      finger_width_m: 0.02
      finger_thickness_m: 0.006
      finger_bottom_m: -0.01                  # the fingertips, 1 cm below the TCP
      max_opening_m: 0.05                     # stroke, pad to pad
      slide_opening_m: 0.01                   # widest opening while sliding (D and more)
      blocks:                                 # bottom up; each starts where the one below ends
        - {name: palm, bottom_m: 0.05, top_m: 0.08, half_x_m: 0.015, half_y_m: 0.045}
        - {name: housing, bottom_m: 0.08, top_m: 0.182, radius_m: 0.0315}   # up to the flange
        - {name: wrist, bottom_m: 0.182, top_m: 0.282, radius_m: 0.045}     # the robot's
  max_rotation_rad_s: 0.5
tactile:
  driver: sim
workspace:
  min_m: [0.25, -0.35, 0.02]
  max_m: [0.75, 0.35, 0.45]
board:                                        # where a scene saying `board: cell` lies:
  position_m: [0.30, 0.0, 0.0]                # its origin where the four scenarios have
  yaw_rad: 0.0                                # clip 1, on the table (z = 0), x along x
