"""The one table of services: the local launcher and the systemd units both come from it."""

from __future__ import annotations

from dataclasses import dataclass, replace


@dataclass(frozen=True)
class ServiceSpec:
    """How to run one service process."""

    name: str
    module: str
    about: str
    after: tuple[str, ...] = ()
    restart_limit: int = 3  # restarts within restart_window_s before giving up
    restart_window_s: float = 60.0
    stop_timeout_s: float = 10.0
    watchdog_s: float = 5.0

    @property
    def argv(self) -> tuple[str, ...]:
        """The command after the Python interpreter."""
        return ("-m", self.module)


SERVICE_TABLE: tuple[ServiceSpec, ...] = (
    # First up, last down: the recording holds the whole bring-up and shutdown.
    ServiceSpec(
        "recorder",
        "services.recorder",
        "every key of the cell into one MCAP file per run",
        stop_timeout_s=30.0,
    ),
    ServiceSpec("sim_cell", "services.sim_cell", "simulated cell (MuJoCo) behind the drivers"),
    ServiceSpec(
        "tactile_gateway", "services.tactile_gateway", "tactile pads → frames", after=("sim_cell",)
    ),
    ServiceSpec(
        "robot_gateway",
        "services.robot_gateway",
        "robot and gripper driver, safety",
        after=("sim_cell",),
    ),
    ServiceSpec("shape_estimator", "services.shape_estimator", "global shape S_F (Sec. IV)"),
    ServiceSpec("field_planner", "services.field_planner", "potential field and path (Sec. V)"),
    ServiceSpec(
        "routing_supervisor",
        "services.routing_supervisor",
        "the routing loop (Fig. 6)",
        after=("tactile_gateway", "robot_gateway", "shape_estimator", "field_planner"),
    ),
)


SIM_DEVICES = ServiceSpec(
    "sim_devices",
    "services.sim_devices",
    "the simulated cell's devices (fake OmniCore, fake pads) for the hardware drivers",
    after=("sim_cell",),
)
"""A test and demo device, not a service of a cell: in no systemd unit and no ACL."""


def _behind_sim_devices(specs: tuple[ServiceSpec, ...]) -> tuple[ServiceSpec, ...]:
    """The table with sim_devices right after sim_cell, and the gateways after sim_devices."""
    rows: list[ServiceSpec] = []
    for spec in specs:
        behind = spec.after == ("sim_cell",)
        rows.append(replace(spec, after=(SIM_DEVICES.name,)) if behind else spec)
        if spec.name == "sim_cell":
            rows.append(SIM_DEVICES)
    return tuple(rows)


HARDWARE_SIM_TABLE: tuple[ServiceSpec, ...] = _behind_sim_devices(SERVICE_TABLE)
"""The simulated physics behind the hardware drivers: the gateways need a cell file that
names the ABB and pads drivers and sim_devices' addresses (deploy/cells/sim-devices.yaml)."""


VIEWER = ServiceSpec(
    "viewer",
    "services.viewer",
    "live Foxglove view of the cell (WebSocket, VIEWER_PORT)",
)
OPTIONAL_SERVICES: tuple[ServiceSpec, ...] = (VIEWER,)
"""Services a cell runs only when asked (`up --view PORT`, `up --only ...,viewer`)."""


def service(name: str) -> ServiceSpec:
    """The row of the service called `name` (of the table or the optional services)."""
    for spec in (*SERVICE_TABLE, *OPTIONAL_SERVICES):
        if spec.name == name:
            return spec
    known = [s.name for s in (*SERVICE_TABLE, *OPTIONAL_SERVICES)]
    raise KeyError(f"no service {name!r}; known: {known}")
