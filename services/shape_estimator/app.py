"""The shape-estimator service: answers shape requests with the global shape S_F.

Each `ShapeRequest` on `shape_estimator/estimate` is solved in a worker thread (the solve
is numerics of about a millisecond or more) and answered with a `CableShape`; the same
estimate is published on `shape_estimator/estimate/out` for recordings. An impossible
request (a TCP the cable cannot reach, clips out of order, no convergence) is answered
with an ErrorReply whose code says what kind (`not_converged` for a solve that ran out of
iterations), never with a wrong shape.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from services.shape_estimator.errors import NotConvergedError
from services.shape_estimator.estimate import ShapeEstimate, TcpHold, estimate_shape
from services.shape_estimator.settings import Settings
from shared.errors import RequestError
from shared.messages import CableShape, ErrorCode, ShapeRequest
from shared.runtime import ServiceContext, serve_computed, service_main


def solve(req: ShapeRequest) -> tuple[ShapeEstimate, float]:
    """The estimate for a request and the solve time in ms (pure numerics + a timer)."""
    tcp = None
    if req.tcp is not None and req.tcp_arc_m is not None:
        tcp = TcpHold(req.tcp.position_m, req.tcp.orientation_wxyz, req.tcp_arc_m)
        if req.tcp_held_length_m is not None:
            tcp = dataclasses.replace(tcp, held_length_m=req.tcp_held_length_m)
    start = time.perf_counter()
    try:
        estimate = estimate_shape(
            req.scene, req.clipped, tcp, req.scene.planner.shape, req.solver, req.warm_start_m
        )
    except NotConvergedError as exc:
        raise RequestError(ErrorCode.NOT_CONVERGED, str(exc)) from None
    except ValueError as exc:
        raise RequestError(ErrorCode.INVALID_REQUEST, str(exc)) from None
    return estimate, (time.perf_counter() - start) * 1000.0


def to_message(req: ShapeRequest, estimate: ShapeEstimate, solve_ms: float) -> CableShape:
    """The estimate as a message."""
    reactions = estimate.clip_reactions
    grip = estimate.gripper_reaction
    return CableShape(
        request_id=req.request_id,
        nodes_m=estimate.nodes_m,
        clipped=tuple(req.clipped),
        clip_forces_n=np.array([r.force_n for r in reactions]).reshape(-1, 3),
        clip_moments_nm=np.array([r.moment_nm for r in reactions]).reshape(-1, 3),
        gripper_force_n=None if grip is None else grip.force_n,
        gripper_moment_nm=None if grip is None else grip.moment_nm,
        max_bending_strain=estimate.max_bending_strain,
        solver=estimate.solver,
        iterations=estimate.iterations,
        residual_n=estimate.residual_n,
        solve_ms=solve_ms,
    )


def answer(req: ShapeRequest) -> CableShape:
    """The reply to one request."""
    estimate, solve_ms = solve(req)
    return to_message(req, estimate, solve_ms)


async def run(ctx: ServiceContext) -> None:
    """Serve shape requests until stopped."""
    await serve_computed(
        ctx,
        "shape.request",
        answer,
        replies_topic="shape.estimate",
        requests_topic="shape.request.in",
    )


def main(argv: list[str] | None = None) -> None:
    """Entry point of `python -m services.shape_estimator`."""
    service_main(Settings, run, argv)
