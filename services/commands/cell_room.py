"""What a scene needs of the cell it is routed in: the cell file, the workspace box, the
routing supervisor's geometry and the gripper's palm (the CLI side of `workspace_check` and
the scenario generator)."""

from __future__ import annotations

from pathlib import Path

from services.commands.packaged import cell_file
from services.commands.scene_generator import Cell
from services.commands.scene_shapes import stage_shapes
from services.commands.workspace_check import Box, TcpMoves, workspace_problems
from services.routing_supervisor.clipping import ClippingParams
from services.routing_supervisor.settings import Settings as SupervisorSettings
from services.shape_estimator.errors import ShapeRequestError
from shared.cell_config import CellConfig
from shared.gripper import GripperGeometry
from shared.scene import Scene


def default_cell() -> Path:
    """The simulated cell's file, as shipped with the package."""
    return cell_file("sim.yaml")


def palm_bottom_m(cell: CellConfig) -> float:
    """Height (m) of the palm's bottom above the TCP along the approach axis, from the cell
    file's gripper."""
    return cell.robot.gripper.geometry.palm.bottom_m


def tcp_moves(
    settings: SupervisorSettings | None = None, gripper: GripperGeometry | None = None
) -> TcpMoves:
    """The routing supervisor's geometry, from its settings (defaults and environment), with
    `gripper` (default: the simulated cell's)."""
    s = settings if settings is not None else SupervisorSettings()
    return TcpMoves(
        gripper=gripper if gripper is not None else GripperGeometry(),
        start_arc_m=s.start_arc_m,
        clear_after_clip_m=s.clear_after_clip_m,
        grasp_clearance_m=s.grasp_clearance_m,
        clipping=ClippingParams(
            approach_height_m=s.approach_height_m,
            press_depth_m=s.press_depth_m,
            sweep_m=s.sweep_m,
            sweep_passes=s.sweep_passes,
            sweep_bias_m=s.sweep_bias_m,
        ),
    )


def workspace_box(cell: CellConfig) -> Box:
    """The cell file's workspace box."""
    return Box(min_m=cell.workspace.min_m, max_m=cell.workspace.max_m)


def generator_cell(cell: CellConfig) -> Cell:
    """The generator's view of the cell: box, board height (0 without a board), palm."""
    board_z = cell.board.position_m[2] if cell.board is not None else 0.0
    return Cell(
        box=workspace_box(cell),
        board_z_m=board_z,
        palm_bottom_m=palm_bottom_m(cell),
        moves=tcp_moves(gripper=cell.robot.gripper.geometry),
    )


def refusal(scene: Scene, cell: CellConfig) -> str | None:
    """Why `scene` (world frame) cannot be routed in `cell`'s workspace, in one line
    (None: it can): the first problem `workspace_check` finds, and how many more."""
    try:
        stages = stage_shapes(scene)
    except ShapeRequestError as exc:
        return f"no shape estimate of the cable for the workspace check: {exc}"
    problems = workspace_problems(
        scene, stages, workspace_box(cell), tcp_moves(gripper=cell.robot.gripper.geometry)
    )
    if not problems:
        return None
    more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
    return f"{problems[0]}{more}"
