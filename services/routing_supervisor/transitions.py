"""The state machine's shell: the current `RoutingState`, changed only by the transitions
`machine.py` allows, each published as a `RoutingEvent`, and the `RoutingStatus`; and the
phase of the executed path the route is in (`machine.phase_in`)."""

from __future__ import annotations

import logging

from services.routing_supervisor.machine import RoutingState, allowed, phase_in
from services.routing_supervisor.route import Route
from shared import keys
from shared.abort_reasons import RecoveryKind
from shared.messages import RoutingEvent, RoutingStatus
from shared.route_phases import RoutePhase
from shared.runtime import ServiceContext

log = logging.getLogger("cableroute.routing_supervisor")
S = RoutingState
_AT_REST = (S.IDLE, S.ROUTED, S.ABORTED)


class Transitions:
    """Where the loop is, for the route running (`route`), and who is told."""

    def __init__(self, ctx: ServiceContext, cell: str) -> None:
        self.ctx = ctx
        self.state = S.IDLE
        self.route: Route | None = None
        self.phase = RoutePhase.APPROACH
        self._event_key = keys.topic("routing.event").key(cell)
        self._status_key = keys.topic("routing.status").key(cell)

    def begin(self, route: Route) -> None:
        """A new route starts, idle."""
        self.route = route
        self.state = S.IDLE
        self.phase = RoutePhase.APPROACH

    @property
    def running(self) -> bool:
        """Whether a route is under way (not idle, not finished)."""
        return self.route is not None and self.state not in _AT_REST

    def goto(self, state: RoutingState, detail: str = "") -> None:
        """Take a transition of the machine, publish it."""
        r = self.route
        if r is None:
            raise RuntimeError("no route running")
        if not allowed(self.state, state):
            raise RuntimeError(f"transition {self.state} → {state} is not in the machine")
        self.ctx.bus.publish(
            self._event_key,
            RoutingEvent(
                kind="transition",
                from_state=self.state.value,
                to_state=state.value,
                step=r.step,
                detail=detail,
            ),
        )
        log.info(
            "transition",
            extra={"from": self.state.value, "to": state.value, "step": r.step, "detail": detail},
        )
        self.state = state
        self.phase = phase_in(state, self.phase)
        self.publish_status()

    def recovery(self, kind: RecoveryKind, why: str) -> None:
        """A recovery of `kind` begins, for `why`: say so (its states follow)."""
        r = self.route
        step = 0 if r is None else r.step
        self.ctx.bus.publish(
            self._event_key,
            RoutingEvent(
                kind="recovery", from_state=self.state.value, step=step, detail=f"{kind}: {why}"
            ),
        )
        log.warning("recovering", extra={"recovery": kind.value, "why": why, "step": step})

    def hold(self, why: str) -> RoutingState:
        """Enter HOLDING; the state to resume once the inputs are back."""
        resume = self.state
        self.goto(S.HOLDING, why)
        return resume

    def aborted(self, reason: str) -> None:
        """The route ended ABORTED (from any state): say so."""
        step = 0 if self.route is None else self.route.step
        self.state = S.ABORTED
        self.ctx.bus.publish(
            self._event_key,
            RoutingEvent(kind="abort", to_state=S.ABORTED.value, step=step, detail=reason),
        )
        log.warning("route aborted", extra={"reason": reason})

    def idle(self) -> None:
        """Back to IDLE once a route's summary is out."""
        self.state = S.IDLE

    def publish_status(self, outcome: str | None = None, reason: str = "") -> None:
        """The supervisor's state, for anyone watching."""
        r = self.route
        if r is None:
            return
        self.ctx.bus.publish(
            self._status_key,
            RoutingStatus(
                state=self.state.value,
                strategy=r.strategy,
                next_clip=r.next_clip if r.next_clip < len(r.scene.clips) else None,
                clipped=tuple(sorted(r.clipped)),
                delta_s_m=max(r.sbar_m, 0.0),
                lookahead_m=r.lookahead_m,
                step=r.step,
                outcome=outcome,
                reason=reason,
            ),
            reliable=False,
        )
