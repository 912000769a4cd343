"""Tunable parameters of the method, with the paper's values as defaults (SI units).

They live in the scene file's `planner` section and can be overridden per run; they travel
inside plan and shape requests, so every service computes with the same numbers. The
gripper's geometry is the cell's, not the scene's (`shared.gripper`, the cell file).
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ConfigDict, Field, model_validator


class _Frozen(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)


class ShapeParams(_Frozen):
    """The mass-spring model of paper Section IV."""

    n_links: int = Field(19, ge=2, le=2000, description="the paper's n")
    spline_points: int = Field(8, ge=4, description="a, points per initial spline (even)")
    length_tolerance_m: float = Field(0.005, gt=0, description="L of Algorithm 1")
    damping_n_s_per_m: float = Field(0.05, ge=0, description="k^d of equation (1)")

    @model_validator(mode="after")
    def _even(self) -> ShapeParams:
        if self.spline_points % 2:
            raise ValueError(f"spline_points (a) must be even, got {self.spline_points}")
        return self


class LookaheadParams(_Frozen):
    """Equation (2): Δχ = W_c / sqrt(W_α α² + W_q q² + W_γ γ²), α, γ in deg, q in cm."""

    w_c_m: float = Field(0.08, gt=0, description="W_c")
    w_c_near_m: float = Field(0.02, gt=0, description="W̄_c, used once s_i − ΔS is short")
    near_clip_m: float = Field(0.06, ge=0, description="remaining arc below which W̄_c is used")
    w_alpha_per_deg: float = Field(0.4, ge=0)
    w_q_per_cm: float = Field(0.02, ge=0)
    w_gamma_per_deg: float = Field(0.8, ge=0)
    max_m: float = Field(0.08, gt=0, description="cap on Δχ (unbounded when aligned)")
    min_m: float = Field(0.005, gt=0, description="smallest step worth planning")


class FieldParams(_Frozen):
    """The potential field and gradient planner of paper Section V."""

    w_local: float = Field(0.5, ge=0, description="W_L")
    w_global: float = Field(0.5, ge=0, description="W_G")
    mu_m: float = Field(0.005, gt=0, description="μ: minimum |z_OT − z_E|")
    falloff_m: float = Field(
        0.05, gt=0, description="d_h: the repulsive region's radius (the paper's 5–9 cm)"
    )
    reshape: bool = Field(True, description="make overlapping repulsive sections elliptical")
    gamma_min_m: float = Field(0.05, gt=0, description="Γ_min, smallest minor axis")
    repulsive_gain: float = Field(1.0, gt=0, description="scale of every repulsive bump")
    step_m: float = Field(0.004, gt=0, description="fixed gradient step")
    tolerance_m: float = Field(0.004, gt=0, description="stop within this of O_T")
    max_steps: int = Field(400, ge=1)
    waypoint_spacing_m: float = Field(0.01, gt=0, description="spacing of goal poses")
    slerp_blend: float | None = Field(
        None, ge=0, le=1, description="Q_E→Q_G blend; None means W_G/(W_L+W_G)"
    )

    @model_validator(mode="after")
    def _weights(self) -> FieldParams:
        if self.w_local + self.w_global <= 0:
            raise ValueError("w_local + w_global must be > 0")
        return self


class MotionParams(_Frozen):
    """How the robot moves and how fresh data must be."""

    speed_limit_m_s: float = Field(0.15, gt=0, le=0.5)
    max_data_age_s: float = Field(0.5, gt=0, description="never move on older data")
    max_steps: int = Field(200, ge=1, description="step budget of a whole route")


class PlannerParams(_Frozen):
    """Everything tunable, grouped as in the paper."""

    shape: ShapeParams = ShapeParams()
    lookahead: LookaheadParams = LookaheadParams()
    field: FieldParams = FieldParams()
    motion: MotionParams = MotionParams()

    @model_validator(mode="before")
    @classmethod
    def _no_gripper(cls, data: Any) -> Any:
        if isinstance(data, dict) and "gripper" in data:
            raise ValueError(
                "gripper: the gripper's geometry is the cell file's (robot.gripper.geometry), "
                "not the scene's"
            )
        return data
