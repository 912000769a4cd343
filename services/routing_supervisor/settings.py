"""Settings of the routing supervisor (env prefix ROUTING_SUPERVISOR_)."""

from __future__ import annotations

from pathlib import Path
from typing import ClassVar

from pydantic import Field, ValidationInfo, field_validator
from pydantic_settings import SettingsConfigDict

from services.routing_supervisor.clipping import GRASP_CLEARANCE_M
from shared.settings import ServiceSettings


class Settings(ServiceSettings):
    """Timeouts, freshness and the skill parameters of the routing loop."""

    model_config = SettingsConfigDict(env_prefix="ROUTING_SUPERVISOR_", extra="forbid", frozen=True)
    service: ClassVar[str] = "routing_supervisor"

    cell_file: Path | None = Field(
        None,
        description="cell file (CABLEROUTE_CELL_FILE): the gripper's geometry, sent to the "
        "planner with every plan request; none: the simulated cell's gripper",
    )

    # The robot gateway's deadman watches this heartbeat: keep it well under its 100 ms.
    heartbeat_period_s: float = Field(0.02, gt=0)
    max_data_age_s: float = Field(0.3, gt=0, description="never move on older data")
    hold_timeout_s: float = Field(
        10.0,
        gt=0,
        description="stale inputs or a missing service this long → abort (long enough for "
        "the launcher or systemd to restart a service)",
    )
    require_recorder: bool = Field(
        True, description="hold while the recorder is missing: every run is recorded"
    )
    guard_period_s: float = Field(
        0.02, gt=0, description="while moving, check inputs and services this often"
    )
    deadman_s: float = Field(
        0.1,
        gt=0,
        description="the robot gateway's deadman_s: set both at once as the settings file's "
        "top-level deadman_s (or CABLEROUTE_DEADMAN_S)",
    )
    keepalive_period_s: float = Field(
        0.02,
        gt=0,
        le=0.05,
        description="while a motion runs, send its keep-alive this often (at least 20 Hz)",
    )
    resume_tolerance_m: float = Field(
        0.01,
        gt=0,
        description="resume a held motion only if the TCP is this close to the path it was "
        "held on (it may have coasted along it; a restarted cell puts it elsewhere)",
    )
    request_timeout_s: float = Field(10.0, gt=0)
    motion_timeout_margin_s: float = Field(5.0, gt=0)
    waypoint_spacing_m: float = Field(0.01, gt=0, description="goal-pose spacing of moves")
    max_resumes: int = Field(5, ge=0, description="resume a motion stopped on stale data")
    approach_opening_m: float = Field(0.03, gt=0, description="opening before closing")
    closing_start_m: float = Field(0.014, gt=0, description="fast close to here, then step")
    slide_force_n: float = Field(1.5, gt=0, description="finger force limit while sliding")
    grasp_force_n: float = Field(5.0, gt=0, description="finger force limit when grasping")
    past_solid_force_n: float = Field(
        12.0,
        gt=0,
        description="finger force limit at D for a step whose fingers pass within "
        "past_solid_within_m of a solid, the sensing and aligning after it and the step "
        "after that: the cable pulled aside pushed the gripper open at the sliding force (to "
        "25 mm), the nearer finger into the solid or the cable out of the fingers",
    )
    past_solid_within_m: float = Field(
        0.008,
        ge=0,
        description="keep the fingers at D for a step whose planned path brings a gripper "
        "body's footprint (fingers, palm, ...) this close to a solid",
    )
    press_force_n: float = Field(
        5.0,
        gt=0,
        description="finger force limit at D while pressing into a clip: not squeezed, the "
        "cable slips between the pads before it is pulled out of the clip. At 2.2 N the "
        "free stretch springing back pushed the fingers open and slipped out from between "
        "them, and the clip missed it; at 12 N (the fingers held rigidly at D) the "
        "stretch landed worse in Configuration I",
    )
    grasp_clearance_m: float = Field(
        GRASP_CLEARANCE_M,
        ge=0,
        description="grasp where the fingers' front edge stays this far outside the next "
        "clip's enclosing cylinder (r_i): r_i + half a finger + this of arc before the clip",
    )
    final_slide_m: float = Field(
        0.02,
        ge=0,
        description="once the grasp point is this close along the cable, slide the rest "
        "along the sensed cable without the field (whose clip repulsion keeps the TCP out)",
    )
    sweep_m: float = Field(
        0.008, ge=0, description="the insertion zig-zags this far across the clip either way"
    )
    sweep_passes: int = Field(10, ge=0, description="legs of the insertion's zig-zag")
    sweep_bias_m: float = Field(
        0.004,
        ge=0,
        description="bring the held stretch down and centre the zig-zag this far off the "
        "clip's axis, away from the side the cable was grasped on (it springs back that way)",
    )
    clear_after_clip_m: float = Field(
        0.05,
        gt=0,
        description="close on the cable again this far past the clip point, so the next "
        "estimate holds the gripper's and the clip's model links apart",
    )
    start_arc_m: float = Field(0.06, gt=0, description="where to grasp past c_1 (arc length)")
    approach_height_m: float = Field(
        0.015, gt=0, description="clipping approach height: the hose clears the jaws"
    )
    press_depth_m: float = Field(
        0.02,
        ge=0,
        description="insertion goes this far below the clip point (the free stretch "
        "leaves the pads pitched up)",
    )
    clipping_speed_m_s: float = Field(0.05, gt=0)
    approach_speed_m_s: float = Field(0.1, gt=0)

    # Recovery (docs/recovery.md): budgets per clip approached, and each try's time.
    insertion_tries: int = Field(
        3, ge=1, description="insertions tried per clip, the first included (k)"
    )
    reacquire_tries: int = Field(
        3, ge=0, description="re-acquisitions of a cable lost from the fingers per clip"
    )
    escape_tries: int = Field(
        3, ge=0, description="vortex escapes from a local minimum per clip approached"
    )
    shorter_step_tries: int = Field(
        3, ge=0, description="halvings of Δχ tried when a step would over-pull a clip"
    )
    recovery_time_s: float = Field(
        120.0, gt=0, description="one recovery that has not brought the route back by then ends it"
    )
    travel_clearance_m: float = Field(
        0.01,
        gt=0,
        description="moving to the cable, the fingers' bottom clears every solid's top by "
        "this, and a descent keeps every gripper body this far from every solid",
    )

    @field_validator("keepalive_period_s")
    @classmethod
    def _keepalive_under_deadman(cls, period_s: float, info: ValidationInfo) -> float:
        # Two periods under the deadman: one keep-alive lost never stops a motion.
        deadman_s = info.data.get("deadman_s")
        if deadman_s is not None and 2 * period_s >= deadman_s:
            raise ValueError(
                f"{period_s:g} s must be under half the robot gateway's deadman_s "
                f"({deadman_s:g} s), so that one lost keep-alive does not stop a motion"
            )
        return period_s
