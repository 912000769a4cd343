"""The scripted clipping skill on the robot (paper §V): lay the held stretch into a clip
along `clipping.py`'s poses, then clear the clip and close on the cable again past it.

Explicit arguments in; nothing here changes the route.
"""

from __future__ import annotations

from services.routing_supervisor.clipping import (
    ClippingParams,
    clearing_poses,
    clipping_poses,
    clipping_x_axis,
)
from services.routing_supervisor.inputs import Inputs
from services.routing_supervisor.pose import TcpPose
from services.routing_supervisor.robot_link import RobotLink
from services.routing_supervisor.settings import Settings
from shared.arrays import F64Array
from shared.curve import CableCurve
from shared.scene import Clip

OVER_CLIP_M = 0.03
"""TCP height above a clip point when moving over it, fingers open."""


class ClipSkill:
    """Runs the skill's motions with the settings' speeds, forces and geometry."""

    def __init__(self, settings: Settings, inputs: Inputs, link: RobotLink) -> None:
        self.s = settings
        self.inputs = inputs
        self.link = link

    async def insert(
        self, clip: Clip, opening_d_m: float, grasp_before_m: float, missed: int = 0
    ) -> F64Array:
        """From the grasp `grasp_before_m` before `clip`, fingers closed firmly, press the
        stretch ahead into it; the clipping heading x_E (3,). After `missed` insertions
        into it missed, the fingers press with `past_solid_force_n` (held at D) instead of
        `press_force_n`: the misses recorded let the stretch spring out of the loose
        fingers during the zig-zag."""
        s = self.s
        tcp = await self.inputs.tcp()
        x_axis = clipping_x_axis(clip, tcp)
        params = ClippingParams(
            approach_height_m=s.approach_height_m,
            press_depth_m=s.press_depth_m,
            grasp_before_m=grasp_before_m,
            sweep_m=s.sweep_m,
            sweep_passes=s.sweep_passes,
            sweep_bias_m=s.sweep_bias_m,
        )
        loose = False
        for step in clipping_poses(clip, tcp, params):
            if step.loose != loose:
                loose = step.loose
                if loose:
                    force = s.press_force_n if missed == 0 else s.past_solid_force_n
                    await self.link.gripper(opening_d_m, force)
                else:
                    await self.link.gripper(0.0, s.grasp_force_n)
            await self.link.move([step.pose], s.clipping_speed_m_s, f"clipping: {step.name}")
        return x_axis

    async def regrasp(
        self,
        clip: Clip,
        tcp: TcpPose,
        x_axis: F64Array,
        curve: CableCurve | None,
        opening_d_m: float,
    ) -> None:
        """With the fingers open at `tcp`: over `clip` to past it, down on the cable (where
        S_F `curve` puts it, if given) and close to D."""
        poses = clearing_poses(clip, tcp, x_axis, OVER_CLIP_M, self.s.clear_after_clip_m, curve)
        await self.link.move(list(poses), self.s.clipping_speed_m_s, "clear of the clip")
        await self.link.gripper(opening_d_m, self.s.slide_force_n)
