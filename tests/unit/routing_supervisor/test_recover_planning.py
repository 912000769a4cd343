"""The planning recoveries' decisions, with the planner and the estimator faked: a stuck
plan is planned again with the vortex once, an over-pulling step is halved until S_F says
it holds, and each gives up with its named cause when its budget is spent."""

from __future__ import annotations

import asyncio
from pathlib import Path
from typing import Any, cast

import numpy as np
import pytest

from services.routing_supervisor.inputs import Inputs
from services.routing_supervisor.machine import RoutingState
from services.routing_supervisor.pose import TcpPose
from services.routing_supervisor.procedure.actions import Actions
from services.routing_supervisor.procedure.recover import Recover
from services.routing_supervisor.robot_link import RobotLink
from services.routing_supervisor.route import Abort, Route
from services.routing_supervisor.settings import Settings
from services.routing_supervisor.transitions import Transitions
from shared.abort_reasons import AbortReason, RecoveryKind
from shared.messages import LocalShapeEstimate
from shared.scene import load_scene

REPO = Path(__file__).resolve().parents[3]
SCENE = load_scene(REPO / "deploy" / "scenarios" / "default.yaml")
LOCAL = LocalShapeEstimate(alpha_rad=0.0, q_m=0.0, gamma_rad=0.0)
S = RoutingState


class _Machine:
    def __init__(self) -> None:
        self.states: list[RoutingState] = []
        self.recoveries: list[RecoveryKind] = []

    def goto(self, state: RoutingState, detail: str = "") -> None:
        self.states.append(state)

    def recovery(self, kind: RecoveryKind, why: str) -> None:
        self.recoveries.append(kind)


class _Shape:
    def __init__(self, pull_n: float) -> None:
        self.clipped = (0, 1, 2)
        self.clip_forces_n = np.array([[0.0, 0, 0], [0, 0, -pull_n], [0, 0, 0]])


class _Requests:
    """S_F's pull on clip 2 grows with the step: `pull_per_m` × its length."""

    def __init__(self, pull_per_m: float) -> None:
        self.pull_per_m = pull_per_m
        self.asked: list[float] = []

    async def estimate(self, *args: Any) -> Any:
        end: TcpPose = args[3]
        slid = float(np.linalg.norm(end.position_m - START.position_m))
        self.asked.append(slid)

        class _Est:
            shape = _Shape(self.pull_per_m * slid)

        return _Est()


class _Actions:
    """A planner stuck `stuck` times without the vortex (or always, `always_stuck`)."""

    def __init__(self, requests: _Requests, stuck: int = 0, always_stuck: bool = False) -> None:
        self.requests = requests
        self.stuck = stuck
        self.always_stuck = always_stuck
        self.calls: list[tuple[float, bool]] = []

    async def plan(
        self, r: Route, tcp: TcpPose, delta_chi_m: float, local: Any, escape: bool = False
    ) -> tuple[list[TcpPose], float | None]:
        self.calls.append((delta_chi_m, escape))
        if self.always_stuck or (not escape and self.stuck > 0):
            self.stuck -= 1
            raise Abort(AbortReason.PLANNER_STUCK, "no_progress at [0.3, 0.0, 0.1] m")
        end = TcpPose(tcp.position_m + delta_chi_m * tcp.x_axis, tcp.quat_wxyz)
        return [end], None


START = TcpPose(np.array([0.56, 0.0, 0.1]), np.array([1.0, 0.0, 0.0, 0.0]))


def _route(recovery: bool = True) -> Route:
    r = Route("t", "field", SCENE, clipped=[0, 2, 1], next_clip=2, recovery=recovery)
    r.sbar_m = float(np.linalg.norm(START.position_m - np.asarray(SCENE.clips[1].position_m)))
    return r


def _recover(actions: _Actions, **settings: Any) -> tuple[Recover, _Machine]:
    machine = _Machine()
    s = Settings(cell="t", **settings)
    rec = Recover(
        s,
        cast(Inputs, None),
        cast(RobotLink, None),
        cast(Actions, actions),
        cast(Transitions, machine),
    )
    return rec, machine


def _plan(rec: Recover, r: Route, dchi: float = 0.02) -> tuple[list[TcpPose], float | None]:
    return asyncio.run(rec.planned_step(r, START, dchi, LOCAL))


def test_a_stuck_plan_is_planned_again_with_the_vortex() -> None:
    actions = _Actions(_Requests(pull_per_m=0.0), stuck=1)
    rec, machine = _recover(actions)
    r = _route()
    goals, _ = _plan(rec, r)
    assert actions.calls == [(0.02, False), (0.02, True)]
    assert machine.states == [S.ESCAPING]
    assert r.recoveries.entered == {RecoveryKind.ESCAPE: 1}
    assert r.recoveries.recovered == {RecoveryKind.ESCAPE: 1}
    np.testing.assert_allclose(goals[-1].position_m, [0.58, 0.0, 0.1])


def test_the_vortex_stuck_too_ends_the_route_as_stuck() -> None:
    rec, _ = _recover(_Actions(_Requests(0.0), always_stuck=True))
    r = _route()
    with pytest.raises(Abort, match="the vortex too") as raised:
        _plan(rec, r)
    assert raised.value.reason is AbortReason.PLANNER_STUCK
    assert r.recoveries.recovered == {}


def test_escapes_are_budgeted_per_clip() -> None:
    rec, _ = _recover(_Actions(_Requests(0.0), stuck=10), escape_tries=2)
    r = _route()
    _plan(rec, r)
    _plan(rec, r)
    with pytest.raises(Abort, match="2 local minimum recoveries towards clip 3 spent"):
        _plan(rec, r)


def test_without_recovery_a_stuck_plan_ends_the_route_and_no_prediction_is_asked() -> None:
    requests = _Requests(pull_per_m=1000.0)
    rec, _ = _recover(_Actions(requests, stuck=1))
    with pytest.raises(Abort) as raised:
        _plan(rec, _route(recovery=False))
    assert raised.value.reason is AbortReason.PLANNER_STUCK
    rec, _ = _recover(_Actions(requests))
    _plan(rec, _route(recovery=False))
    assert requests.asked == []


def test_an_over_pulling_step_is_halved_until_the_clip_holds() -> None:
    # 400 N/m: 0.02 m pulls 8 N, 0.01 m 4 N (the clip holds 5 N).
    requests = _Requests(pull_per_m=400.0)
    actions = _Actions(requests)
    rec, machine = _recover(actions)
    r = _route()
    goals, _ = _plan(rec, r)
    assert [c[0] for c in actions.calls] == pytest.approx([0.02, 0.01])
    assert machine.states == [S.REPLANNING]
    assert machine.recoveries == [RecoveryKind.OVER_PULL]
    assert r.recoveries.recovered == {RecoveryKind.OVER_PULL: 1}
    np.testing.assert_allclose(goals[-1].position_m, [0.57, 0.0, 0.1])


def test_no_shorter_step_holds_the_clip_ends_as_pulled_out() -> None:
    rec, machine = _recover(_Actions(_Requests(pull_per_m=1e6)), shorter_step_tries=2)
    r = _route()
    with pytest.raises(Abort, match=r"at Δχ 5\.0 mm too") as raised:
        _plan(rec, r)
    assert raised.value.reason is AbortReason.CABLE_PULLED_OUT
    assert machine.states == [S.REPLANNING, S.REPLANNING]
