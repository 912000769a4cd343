"""The viewer service shell: the cell's topics, live in Foxglove over a WebSocket.

It serves foxglove-sdk's WebSocket server (subprotocol `foxglove.sdk.v1`) on
`host:port` with its own `foxglove.Context`, so nothing else logged in the process reaches
the clients. The topics it draws (`VIEWED`) go into bus mailboxes: Zenoh's callback copies
the bytes and wakes nothing; state topics keep only the newest sample, event topics the
newest `event_depth`. Every 1/view_rate_hz the loop takes what arrived, decodes it and
draws it (`drivers/foxglove_sink.py`); a slow Foxglove client loses its oldest messages
past `client_backlog`. So the cell never waits for the view. A client that subscribes
late gets each drawing channel's last message again (the scene is announced only once).
`sim/truth` is the simulated cell's ground truth: a real cell sends none, and the hose
channel stays empty. Measured costs and limits: docs/live-view.md.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging

import foxglove
from foxglove.websocket import ChannelView, Client, ServerListener

from services.viewer.drivers.foxglove_sink import FoxgloveViews
from services.viewer.settings import Settings
from shared import keys
from shared.bus_endpoints import Mailbox, RateLimitedLog
from shared.cell_config import gripper_of
from shared.codec import decode
from shared.errors import ConfigError, DecodeError
from shared.runtime import ServiceContext, service_main

log = logging.getLogger("cableroute.viewer")

VIEWED = (
    "routing.scene",  # first: the gripper and the hose's thickness come from the scene
    "routing.event",
    "routing.summary",
    "robot.cmd.motion",
    "plan.result",
    "shape.estimate",
    "sim.truth",
    "robot.state",
    "tactile.frame",
)


class _LateSubscriber(ServerListener):
    """Foxglove's server listener: a new subscription gets the channel's last message."""

    def __init__(self, loop: asyncio.AbstractEventLoop, views: FoxgloveViews) -> None:
        self._loop = loop
        self._views = views
        self.subscriptions = 0

    def on_subscribe(self, client: Client, channel: ChannelView) -> None:
        # Called on the server's thread: hand over to the loop, which owns the views.
        self.subscriptions += 1
        with contextlib.suppress(RuntimeError):  # the loop closed while a client came
            self._loop.call_soon_threadsafe(self._views.resend, channel.topic)


def _boxes(ctx: ServiceContext, settings: Settings) -> list[tuple[keys.TopicSpec, Mailbox]]:
    boxes = []
    for name in VIEWED:
        spec = keys.topic(name)
        depth = 1 if spec.delivery is keys.Delivery.LATEST else settings.event_depth
        boxes.append((spec, ctx.bus.mailbox(spec.key(settings.cell), depth)))
    return boxes


def draw_arrived(
    boxes: list[tuple[keys.TopicSpec, Mailbox]],
    views: FoxgloveViews,
    now_ns: int,
    bad_log: RateLimitedLog,
) -> tuple[int, int]:
    """Decode and draw every sample waiting in `boxes`; (drawn, undecodable)."""
    drawn = bad = 0
    for spec, box in boxes:
        for sample in box.take():
            try:
                msg = decode(sample.key, sample.payload, spec.message, sample.encoding)
            except DecodeError as exc:
                bad += 1
                bad_log.warning(sample.key, f"not drawn: {exc}", field=exc.field)
                continue
            views.add(msg, now_ns)
            drawn += 1
    return drawn, bad


async def run(ctx: ServiceContext) -> None:
    """Serve the live view until cancelled."""
    settings = ctx.settings
    if not isinstance(settings, Settings):
        raise ConfigError(f"viewer needs its own settings, got {type(settings).__name__}")
    context = foxglove.Context()  # our own: the process's other logging never reaches clients
    views = FoxgloveViews(
        context,
        tactile_full_scale_n=settings.tactile_full_scale_n,
        taxel_px=settings.taxel_px,
        executed_spacing_m=settings.executed_spacing_m,
        executed_period_ns=round(settings.executed_period_s * 1e9),
        gripper=gripper_of(settings.cell_file),
    )
    listener = _LateSubscriber(asyncio.get_running_loop(), views)
    try:
        server = foxglove.start_server(
            name=f"cableroute {settings.cell}",
            host=settings.host,
            port=settings.port,
            context=context,
            server_listener=listener,
            message_backlog_size=settings.client_backlog,
        )
    except RuntimeError as exc:
        raise ConfigError(
            f"{settings.host}:{settings.port}: cannot serve the view: {exc}"
        ) from None
    try:
        boxes = _boxes(ctx, settings)
        bad_log = RateLimitedLog(log)
        drawn = bad = 0
        ctx.ready()
        log.info("serving", extra={"url": f"ws://{settings.host}:{server.port}"})
        period = 1.0 / settings.view_rate_hz
        deadline = ctx.clock.monotonic()
        while True:
            n, b = draw_arrived(boxes, views, ctx.clock.time_ns(), bad_log)
            drawn, bad = drawn + n, bad + b
            dropped = sum(
                box.dropped for spec, box in boxes if spec.delivery is keys.Delivery.EVERY
            )
            ctx.counters.update(
                drawn=drawn,
                undecodable=bad,
                events_dropped=dropped,
                subscriptions=listener.subscriptions,
            )
            deadline += period
            await ctx.clock.sleep_until(deadline)
    finally:
        server.stop()


def main(argv: list[str] | None = None) -> None:
    """Entry point of `python -m services.viewer`."""
    service_main(Settings, run, argv)
