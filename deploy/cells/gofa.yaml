# The paper's cell: ABB GoFa CRB 15000 on an OmniCore C30, capacitive pads on the fingers.
# No secrets here: the RWS password comes from the environment or a credential file.
name: gofa
robot:
  driver: abb
  rws:
    base_url: https://192.168.125.1          # OmniCore management port, HTTPS only
    auth: basic                               # OmniCore RWS 2.0 (IRC5 used digest)
    verify: /etc/cableroute/omnicore-ca.pem   # the controller's self-signed certificate
    timeout_s: 2.0
    credentials:
      username: cableroute                    # a user with Remote Start/Stop grants
      password_env: CABLEROUTE_RWS_PASSWORD   # or: password_file: ${CREDENTIALS_DIRECTORY}/rws
  egm:
    bind_host: 192.168.125.50                 # this PC on the controller network, not 0.0.0.0
    bind_port: 6510                           # = RemotePortNumber of the UDPUC device
    stream_timeout_s: 0.04                    # 10 missed 4 ms packets → fault
    connect_timeout_s: 5.0
  tool:
    name: tGripperPads                        # RAPID tooldata the EGM module activates
    tcp_m: [0.0, 0.0, 0.182]                  # pads' centre from the flange
    orientation_wxyz: [1.0, 0.0, 0.0, 0.0]
    mass_kg: 0.9
  gripper:
    opening_command: AO_GripOpening_mm
    force_command: AO_GripForce_N
    execute: DO_GripGo
    opening_feedback: AI_GripOpening_mm
    min_opening_m: 0.0
    max_opening_m: 0.04
    max_force_n: 15.0
    geometry:                                 # ESTIMATE: no Camozzi datasheet was found. Sized
      estimated: true                         # like a DH-Robotics PGC-140 (50 mm stroke, 0.5 kg:
                                              # body 98 mm tall, 73 x 53 mm, base 75 mm across)
                                              # on the GoFa's flange, with the project's pads on
                                              # fingers down to the TCP 182 mm from the flange.
                                              # Measure the real gripper and replace these.
      pad_length_m: 0.02                      # the capacitive pads (5 x 4 taxels), as simulated
      pad_thickness_m: 0.003
      pad_height_m: 0.016
      finger_width_m: 0.02
      finger_thickness_m: 0.006
      finger_bottom_m: -0.01
      max_opening_m: 0.04                     # as max_opening_m above
      slide_opening_m: 0.01
      blocks:
        - {name: palm, bottom_m: 0.084, top_m: 0.182, half_x_m: 0.0265, half_y_m: 0.0375}
                                              # the gripper body: 182 - 98 mm above the TCP up
                                              # to the flange, 53 x 75 mm (its base's width)
        - {name: wrist, bottom_m: 0.182, top_m: 0.282, radius_m: 0.045}
                                              # the GoFa's axis-6 housing above the flange: a
                                              # guess, 90 mm across like cobot wrists at a
                                              # 63 mm ISO 9409-1-50 flange, 10 cm up the axis
  max_rotation_rad_s: 0.5
tactile:
  driver: pads
  udp: 192.168.125.50:5600                    # the pads' bridge sends frames here
  calibration_file: /etc/cableroute/pads-calibration.yaml
workspace:                                    # world frame = robot base frame, m
  min_m: [0.25, -0.35, 0.02]
  max_m: [0.75, 0.35, 0.45]
