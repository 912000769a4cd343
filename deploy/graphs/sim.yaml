# The simulated cell: a Zenoh router on 127.0.0.1 and every service, started in the order
# written and stopped in reverse (`cableroute up`; `cableroute deploy units` renders the
# same graph as systemd units). Paths are relative to this file. The schema, with every
# field and its default: shared/deployment/service_table.py. A service may also have `module` (default
# services.<name>), `restart: {limit, window_s}`, `watchdog_s`, `environment` (variables
# only it gets) and `settings` (its section of the settings file).
name: sim
cell: cell1                             # the cell's name on the bus: cableroute/<cell>/...
cell_file: ../cells/sim.yaml            # every service gets it as CABLEROUTE_CELL_FILE
scene: ../scenarios/default.yaml        # the scene the simulated cell builds (up --scene)
router:
  port: 7447                            # the launcher's router, on 127.0.0.1 only
services:
  recorder:                             # first up, last down: the recording holds it all
    about: every key of the cell into one MCAP file per run
    stop_timeout_s: 30                  # time to finish its MCAP file
  sim_cell:
    about: simulated cell (MuJoCo) behind the drivers
  tactile_gateway:
    about: tactile pads → frames
    after: [sim_cell]
  robot_gateway:
    about: robot and gripper driver, safety
    after: [sim_cell]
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
