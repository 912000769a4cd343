"""MuJoCo's offscreen renderer on a headless GL context, and a camera for a recorded route.

The GL context is made here from MUJOCO_GL (egl, the default, or osmesa) whatever mujoco
was imported with; shadows and reflections are off (docs/video.md has the timings).
"""

from __future__ import annotations

import importlib
import math
import os
from typing import Any

import numpy as np

from shared.arrays import F64Array
from shared.errors import CableRouteError, ConfigError
from shared.scene import Scene

ELEVATION_DEG = -30.0
GL_BACKENDS = ("egl", "osmesa")
GL_PACKAGES = "libegl1 libegl-mesa0 libopengl0 libgl1-mesa-dri"


class RenderError(CableRouteError):
    """The offscreen renderer or the video writer could not run on this machine."""


def view_of(
    scene: Scene, points_m: F64Array, size: tuple[int, int], fovy_deg: float
) -> tuple[F64Array, float, float]:
    """(look-at point (3,) m, distance m, azimuth deg) of a camera that sees the scene and
    `points_m` (k, 3) from the side of its clips' line, ELEVATION_DEG down, all of them
    across the frame's width (size in pixels, vertical field of view in degrees)."""
    clips = np.array([c.position_m for c in scene.clips])
    parts = [clips, np.asarray(points_m, dtype=np.float64).reshape(-1, 3)]
    if scene.obstacles:
        parts.append(np.array([o.top_m for o in scene.obstacles]))
    pts = np.vstack(parts)
    centre = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
    along = clips[-1, :2] - clips[0, :2]
    length = float(np.hypot(*along))
    u = along / length if length > 0.0 else np.array([1.0, 0.0])
    n = np.array([-u[1], u[0]])
    half_width = float(np.abs((pts[:, :2] - centre[:2]) @ u).max())
    half_depth = float(np.abs((pts[:, :2] - centre[:2]) @ n).max())
    tan_half = math.tan(math.radians(fovy_deg) / 2.0) * size[0] / size[1]
    distance = 1.05 * half_width / tan_half + half_depth
    azimuth = math.degrees(math.atan2(u[1], u[0])) + 90.0
    return centre, distance, azimuth


class Offscreen:
    """MuJoCo's offscreen renderer on a headless GL context (egl or osmesa)."""

    def __init__(self, model: Any, size: tuple[int, int]) -> None:
        import mujoco

        backend = os.environ.get("MUJOCO_GL", "egl").strip().lower() or "egl"
        if backend not in GL_BACKENDS:
            raise ConfigError(f"MUJOCO_GL={backend}: a video renders headless with egl or osmesa")
        width, height = size
        model.vis.global_.offwidth = max(int(model.vis.global_.offwidth), width)
        model.vis.global_.offheight = max(int(model.vis.global_.offheight), height)
        model.vis.headlight.ambient[:] = 0.35
        model.vis.headlight.diffuse[:] = 0.5
        try:
            context = importlib.import_module(f"mujoco.{backend}").GLContext(width, height)
            context.make_current()
        except (ImportError, RuntimeError, OSError, AttributeError) as exc:
            raise RenderError(
                f"no {backend} OpenGL for MuJoCo's offscreen renderer ({exc}); on Debian: "
                f"apt-get install {GL_PACKAGES}"
            ) from None
        self._gl = context
        self._mujoco = mujoco
        self._context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._context)
        self._scene = mujoco.MjvScene(model, maxgeom=10000)
        for flag in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION):
            self._scene.flags[flag] = 0  # a shadow pass triples the software renderer's time
        self._option = mujoco.MjvOption()
        self._perturb = mujoco.MjvPerturb()
        self.camera = mujoco.MjvCamera()
        self._rect = mujoco.MjrRect(0, 0, width, height)
        self._rgb = np.empty((height, width, 3), dtype=np.uint8)
        self._model = model

    def render(self, data: Any, text: str) -> Any:
        """The frame (height, width, 3) uint8 RGB, top row first, `text` at its top left."""
        mj = self._mujoco
        everything = mj.mjtCatBit.mjCAT_ALL
        mj.mjv_updateScene(
            self._model, data, self._option, self._perturb, self.camera, everything, self._scene
        )
        mj.mjr_render(self._rect, self._scene, self._context)
        font, corner = mj.mjtFont.mjFONT_NORMAL, mj.mjtGridPos.mjGRID_TOPLEFT
        mj.mjr_overlay(font, corner, self._rect, text, "", self._context)
        mj.mjr_readPixels(self._rgb, None, self._rect, self._context)
        return np.ascontiguousarray(self._rgb[::-1])

    def close(self) -> None:
        """Free the GL resources."""
        self._context.free()
        self._gl.free()
