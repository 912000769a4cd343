# The simulated physics behind the hardware drivers: the robot gateway runs its ABB driver
# (EGM + RWS 2.0) and the tactile gateway its pads driver (UDP) against sim_devices, the
# simulated cell's fake OmniCore and fake pads on 127.0.0.1, all placed by one cell file
# (../cells/sim-devices.yaml; its calibration file is relative to the working directory:
# run from the repository's root). Set CABLEROUTE_RWS_PASSWORD (any value) in the
# environment: the drivers and the fake controller read the same variable. sim_devices is
# a test and demo device, not a service of a real cell. Schema: shared/deployment/service_table.py.
name: sim-devices
cell: cell1
cell_file: ../cells/sim-devices.yaml
scene: ../scenarios/default.yaml
router:
  port: 7447
services:
  recorder:
    about: every key of the cell into one MCAP file per run
    stop_timeout_s: 30
  sim_cell:
    about: simulated cell (MuJoCo) behind the drivers
  sim_devices:
    about: the simulated cell's devices (fake OmniCore, fake pads) for the hardware drivers
    after: [sim_cell]
  tactile_gateway:
    about: tactile pads → frames
    after: [sim_devices]
  robot_gateway:
    about: robot and gripper driver, safety
    after: [sim_devices]
  shape_estimator:
    about: global shape S_F (Sec. IV)
  field_planner:
    about: potential field and path (Sec. V)
  routing_supervisor:
    about: the routing loop (Fig. 6)
    after: [tactile_gateway, robot_gateway, shape_estimator, field_planner]
optional:                               # started only when asked, after all the others
  viewer:                               # `up --view PORT` / `route --view PORT`
    about: live Foxglove view of the cell (WebSocket, VIEWER_PORT)
