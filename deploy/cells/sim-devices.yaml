# The simulated cell behind the hardware drivers: the robot gateway runs its ABB driver
# (EGM + RWS 2.0) and the tactile gateway its pads driver (UDP), both against the
# simulated cell's devices (`python -m services.sim_devices`: a fake OmniCore and fake pads
# on 127.0.0.1 fed by sim_cell). All three services read this file (CABLEROUTE_CELL_FILE),
# so the devices listen where the drivers look. Relative paths are relative to the working
# directory: run from the repository's root. No secrets here: the RWS password comes from
# the environment (the drivers and the fake controller read the same variable).
name: sim-devices
robot:
  driver: abb
  rws:
    base_url: http://127.0.0.1:18080          # the fake controller: plain HTTP on loopback
    auth: basic
    timeout_s: 2.0
    credentials:
      username: cableroute
      password_env: CABLEROUTE_RWS_PASSWORD   # any value, set for every service
  egm:
    bind_host: 127.0.0.1                      # the driver listens here, the fake sends here
    bind_port: 6510
    stream_timeout_s: 0.1                     # 25 packets: the fake and the driver share a
                                              # loaded machine with the physics (GoFa: 0.04)
    connect_timeout_s: 5.0
  tool:
    name: tGripperPads
    tcp_m: [0.0, 0.0, 0.182]
    orientation_wxyz: [1.0, 0.0, 0.0, 0.0]
    mass_kg: 0.9
  gripper:                                    # the fake's signal names
    opening_command: AO_GripOpening_mm
    force_command: AO_GripForce_N
    execute: DO_GripGo
    opening_feedback: AI_GripOpening_mm
    min_opening_m: 0.0
    max_opening_m: 0.05                       # the simulated fingers' range
    max_force_n: 20.0
    geometry:                                 # the simulated gripper (as in sim.yaml);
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
  driver: pads
  udp: 127.0.0.1:5600                         # the gateway listens, the fake pads send here
  calibration_file: deploy/cells/sim-devices-pads-calibration.yaml
workspace:                                    # the simulated cell's box, as in sim.yaml
  min_m: [0.25, -0.35, 0.02]
  max_m: [0.75, 0.35, 0.45]
board:                                        # where a scene saying `board: cell` lies:
  position_m: [0.30, 0.0, 0.0]                # its origin where the four scenarios have
  yaw_rad: 0.0                                # clip 1, on the table (z = 0), x along x
