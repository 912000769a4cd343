"""The simulated pads: forces from the `sim_cell` service, turned into raw counts.

counts = offset + force / gain + noise, rounded and clipped to the 12-bit range, with the
offsets and gains of `simulated_calibration(seed)`, so the gateway's calibration runs
exactly as on hardware. A frame not newer than the last one on the simulation clock
(duplicated or overtaken in transit) is dropped and counted, unless the clock went back by
more than a second (the cell restarted).
"""

from __future__ import annotations

import asyncio

import numpy as np

from services.tactile_gateway.calibration import Calibration
from services.tactile_gateway.drivers.base import RawFrame
from shared import keys
from shared.bus_endpoints import Subscription
from shared.bus_protocol import Bus
from shared.errors import DriverError
from shared.messages import SimPadForces
from shared.ordering import NewerOnly


class SimTactileDriver:
    """TactileDriver over the bus to the simulated cell."""

    def __init__(
        self,
        bus: Bus,
        cell: str,
        calibration: Calibration,
        rng: np.random.Generator,
        *,
        noise_counts: float = 2.0,
        connect_timeout_s: float = 15.0,
    ) -> None:
        self._bus = bus
        self._key = keys.topic("sim.pads").key(cell)
        self._cal = calibration
        self._rng = rng
        self._noise = noise_counts
        self._timeout_s = connect_timeout_s
        self._sub: Subscription[SimPadForces] | None = None
        self._seq = 0
        self._order = NewerOnly()  # duplicated or overtaken frames are dropped

    async def open(self) -> None:
        """Wait for the simulated pads' stream."""
        self._sub = self._bus.subscribe(self._key, SimPadForces, latest_only=True)
        try:
            await asyncio.wait_for(self._sub.wait_received(1), self._timeout_s)
        except TimeoutError:
            raise DriverError("simulated pads not reachable") from None

    async def close(self) -> None:
        """Stop listening."""
        if self._sub is not None:
            self._sub.close()

    async def next_frame(self) -> RawFrame:
        """The next frame, as raw counts."""
        if self._sub is None:
            raise DriverError("driver not open")
        msg = await self._sub.recv()
        while not self._order.accept(msg.sim_time_s):
            msg = await self._sub.recv()
        counts = self._cal.offset_counts + msg.forces_n / self._cal.gain_n_per_count
        counts += self._rng.normal(0.0, self._noise, size=counts.shape)
        raw = np.clip(np.rint(counts), 0, self._cal.full_scale_counts).astype(np.int32)
        self._seq += 1
        return RawFrame(frame_seq=self._seq, sensor_stamp_ns=msg.stamp_ns, counts=raw)
