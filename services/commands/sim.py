"""`cableroute sim`: build a scene's simulated cell, let it settle, look at it.

cableroute sim SCENE.yaml [--settle-s S] [--edges N] [--snapshot OUT.png] [--view]

Builds the MuJoCo world of the scene (services.sim_cell), lets the hose settle for up to
S seconds of simulated time and prints a summary (model size, settle time, lowest hose
point, largest edge strain). `--snapshot` renders an offscreen PNG; it needs an OpenGL
backend: the MUJOCO_GL given, or else egl then osmesa, each probed in a child process.
Where none works the snapshot is skipped with a message and the exit status stays 0.
`--view` opens MuJoCo's interactive viewer on the settled world; it needs a display and
runs the viewer's own physics loop (no capture or collision events there).

Exit status: 0 done (or snapshot skipped), 2 bad input or no display for --view.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from services.commands.exit_codes import EXIT_BAD_INPUT, EXIT_DONE, fail
from services.commands.outputs import picture_file
from shared.cell_config import gripper_of
from shared.errors import ConfigError, DriverError
from shared.scene import Scene, load_scene

if TYPE_CHECKING:
    from services.sim_cell.world import SimWorld

SNAPSHOT_SIZE = (960, 1280)  # height, width in pixels
HEADLESS_BACKENDS = ("egl", "osmesa")
_PROBE = (
    "import mujoco\n"
    "xml = '<mujoco><worldbody><geom size=\"0.1\"/></worldbody></mujoco>'\n"
    "m = mujoco.MjModel.from_xml_string(xml)\n"
    "d = mujoco.MjData(m)\n"
    "r = mujoco.Renderer(m, 16, 16)\n"
    "r.update_scene(d)\n"
    "r.render()\n"
)


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the `sim` subcommand."""
    p = sub.add_parser(
        "sim",
        help="build a scene's simulated cell, settle it, snapshot or view it",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("scene", type=Path, help="scene file (YAML or JSON)")
    p.add_argument("--settle-s", type=float, default=2.0, help="longest settling, sim s")
    p.add_argument("--edges", type=int, default=80, help="hose edges (default 80)")
    p.add_argument("--snapshot", type=Path, default=None, help="write an offscreen PNG")
    p.add_argument("--view", action="store_true", help="open MuJoCo's viewer")
    p.add_argument(
        "--cell", type=Path, help="cell file whose gripper to build (default: the simulated one)"
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Build, settle, report; then snapshot and/or view."""
    if args.settle_s < 0:
        return fail("sim", "--settle-s must be >= 0", EXIT_BAD_INPUT)
    if (
        args.view
        and sys.platform.startswith("linux")
        and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    ):
        return fail("sim", "--view needs a display (DISPLAY is not set)", EXIT_BAD_INPUT)
    try:
        scene = load_scene(args.scene)
        gripper = gripper_of(args.cell)
        snapshot = None if args.snapshot is None else picture_file(args.snapshot)
    except ConfigError as exc:
        return fail("sim", exc, EXIT_BAD_INPUT)
    tried = _candidates()
    backend = _pick_gl_backend(tried) if snapshot is not None else None
    from services.sim_cell.world import SimWorld

    cpu0 = time.process_time()
    try:
        world = SimWorld(scene, gripper, rng=None, n_edges=args.edges, settle_s=0.0)
        took_s = world.settle(args.settle_s)
    except (DriverError, ValueError) as exc:
        return fail("sim", exc, EXIT_BAD_INPUT)
    cpu_s = time.process_time() - cpu0
    hose = world.hose_centreline()
    sys.stdout.write(
        f"scene {scene.name}: {args.edges} edges, {world.model.nv} dofs, "
        f"{len(scene.clips)} clips, {len(scene.obstacles)} obstacles\n"
        f"settled in {took_s:.2f} s simulated ({cpu_s:.2f} s CPU incl. build), "
        f"fastest vertex {world.max_hose_speed_m_s() * 1e3:.3f} mm/s\n"
        f"lowest hose point z = {float(hose[:, 2].min()):.4f} m, "
        f"largest edge strain {float(np.abs(world.edge_strain()).max()) * 100:.3f} %\n"
    )
    if snapshot is not None:
        if backend is None:
            what = ", ".join(tried) or "none, mujoco was imported without a headless one"
            sys.stderr.write(
                "cableroute sim: snapshot skipped: no OpenGL backend renders here "
                f"(tried MUJOCO_GL={what}); install EGL or OSMesa\n"
            )
        else:
            _snapshot(world, scene, snapshot)
    if args.view:
        import mujoco.viewer

        mujoco.viewer.launch(world.model, world.data)
    return EXIT_DONE


def _candidates() -> tuple[str, ...]:
    """The MUJOCO_GL backends to try: the user's choice, else the headless ones.

    When mujoco is already imported in this process (a test run, say) its backend is
    fixed: only that one can be used, and only if it is a headless one.
    """
    if "mujoco" in sys.modules:
        gl_context = sys.modules.get("mujoco.rendering.classic.gl_context")
        active = str(getattr(gl_context, "_MUJOCO_GL", "")) if gl_context else ""
        return (active,) if active in HEADLESS_BACKENDS else ()
    chosen = os.environ.get("MUJOCO_GL")
    return (chosen,) if chosen else HEADLESS_BACKENDS


def _pick_gl_backend(candidates: tuple[str, ...]) -> str | None:
    """Find a MUJOCO_GL backend that renders, before mujoco is imported here.

    mujoco reads MUJOCO_GL once, on import, and a backend whose library is missing breaks
    the import itself; so each candidate (the user's MUJOCO_GL, else egl then osmesa) is
    tried in a child process rendering a 16 × 16 picture. The working one is put into
    this process's environment; if none works, MUJOCO_GL is removed so the simulation
    itself still imports.
    """
    for backend in candidates:
        env = {**os.environ, "MUJOCO_GL": backend}
        try:
            probe = subprocess.run(
                [sys.executable, "-c", _PROBE],
                check=False,
                env=env,
                capture_output=True,
                timeout=120,
            )
        except (OSError, subprocess.TimeoutExpired):
            continue
        if probe.returncode == 0:
            os.environ["MUJOCO_GL"] = backend
            return backend
    os.environ.pop("MUJOCO_GL", None)
    return None


def _snapshot(world: SimWorld, scene: Scene, out: Path) -> None:
    """Render the world offscreen to ``out``; skip with a message where GL is missing."""
    import mujoco
    from matplotlib import image

    height, width = SNAPSHOT_SIZE
    backend = os.environ.get("MUJOCO_GL", "default")
    try:
        renderer = mujoco.Renderer(world.model, height, width)
    except (mujoco.FatalError, RuntimeError, AttributeError, ImportError, OSError) as exc:
        sys.stderr.write(
            f"cableroute sim: snapshot skipped: no usable OpenGL backend (MUJOCO_GL={backend}: "
            f"{type(exc).__name__}: {exc}); try MUJOCO_GL=osmesa or a machine with EGL\n"
        )
        return
    points = np.array([c.position_m for c in scene.clips])
    camera = mujoco.MjvCamera()
    camera.lookat[:] = points.mean(axis=0)
    camera.distance = max(0.6, 1.6 * float(np.ptp(points[:, :2], axis=0).max()))
    camera.azimuth = -60.0
    camera.elevation = -30.0
    with renderer:
        renderer.update_scene(world.data, camera)
        pixels = renderer.render()
    image.imsave(out, pixels)
    sys.stdout.write(f"snapshot written to {out} ({width}×{height}, MUJOCO_GL={backend})\n")
