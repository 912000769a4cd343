"""A fake pair of pads: frames in the pad wire format at a fixed rate, over UDP or a byte sink.

For tests, the benchmark and bench demos (`python -m services.tactile_gateway.drivers.fake_pads
--to 127.0.0.1:5600`). Each taxel is linear with noise, like the simulated pads:

    counts = round(offset + load_n / gain + N(0, noise)), clipped to 0 .. full_scale

with known offsets and gains (`truth`: drawn from `seed`, or a given calibration), so a
calibration run can be checked against them. The load comes from `set_load` and frames go
out at `rate_hz` from the device's own thread (`start`), or a frame per `push(load)` when
something else paces the device (services/sim_devices: one frame per simulated pad frame).
Faults on demand: corrupt every n-th frame (one byte flipped), drop every n-th (its sequence
number is used up, so the receiver sees a gap), delay every n-th (sent after the next one,
so it arrives late), flag a pad unhealthy, pause.
"""

from __future__ import annotations

import argparse
import contextlib
import socket
import threading
import time
from collections.abc import Callable
from types import TracebackType

import numpy as np

from services.tactile_gateway.calibration import FULL_SCALE_12_BIT, Calibration
from services.tactile_gateway.drivers.pad_wire import SEQ_MODULUS, pack_frame
from shared import tactile_layout as layout
from shared.arrays import F64Array


class FakePads:
    """A device thread sending frames at `rate_hz` (deadline-paced), or frames on `push`."""

    def __init__(
        self,
        target: tuple[str, int] | None = None,
        *,
        send: Callable[[bytes], None] | None = None,
        rate_hz: float = 100.0,
        seed: int = 1,
        noise_counts: float = 1.5,
        first_seq: int = 0,
        calibration: Calibration | None = None,
    ) -> None:
        if (target is None) == (send is None):
            raise ValueError("give exactly one of target=(host, port) or send=")
        rng = np.random.default_rng(seed)
        self.truth = calibration or Calibration(
            offset_counts=np.rint(rng.normal(600.0, 50.0, size=layout.SHAPE)),
            gain_n_per_count=0.002 * rng.uniform(0.8, 1.2, size=layout.SHAPE),
            full_scale_counts=FULL_SCALE_12_BIT,
        )
        self._rng = np.random.default_rng(seed + 1)
        self._noise = noise_counts
        self._load_n = np.zeros(layout.SHAPE)
        self.period_s = 1.0 / rate_hz
        self.corrupt_every: int | None = None
        self.drop_every: int | None = None
        self.delay_every: int | None = None
        self.pad_ok = [True, True]
        self.sent = 0
        self.dropped = 0
        self.corrupted = 0
        self.delayed = 0
        self._seq = first_seq % SEQ_MODULUS
        self._n = 0
        self._held: bytes | None = None
        self._lock = threading.Lock()
        self._sent_cond = threading.Condition(self._lock)
        self._running = threading.Event()
        self._stop = threading.Event()
        self._sock: socket.socket | None = None
        self._target = target
        self._send: Callable[[bytes], None]
        if send is None:
            self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            self._send = self._send_udp
        else:
            self._send = send
        self._thread = threading.Thread(target=self._loop, name="fake-pads", daemon=True)

    def _send_udp(self, data: bytes) -> None:
        if self._sock is not None and self._target is not None:
            with contextlib.suppress(OSError):  # nobody listening (yet): a device keeps sending
                self._sock.sendto(data, self._target)

    # -- control ---------------------------------------------------------------------------

    def start(self) -> FakePads:
        """Start sending."""
        self._running.set()
        self._thread.start()
        return self

    def pause(self) -> None:
        """Go silent (the thread keeps running)."""
        self._running.clear()

    def resume(self) -> None:
        """Send again."""
        self._running.set()

    def close(self) -> None:
        """Stop the thread, close the socket."""
        self._stop.set()
        self._running.set()
        if self._thread.is_alive():
            self._thread.join(2.0)
        if self._sock is not None:
            self._sock.close()

    def __enter__(self) -> FakePads:
        return self.start()

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def set_load(self, load_n_per_taxel: F64Array | float) -> None:
        """Press every taxel with this force, N (broadcast to (2, 5, 4))."""
        with self._lock:
            self._load_n = np.broadcast_to(
                np.asarray(load_n_per_taxel, dtype=np.float64), layout.SHAPE
            ).copy()

    def push(self, load_n_per_taxel: F64Array | float) -> None:
        """Set the load and send one frame now (a device paced by its source, not started)."""
        self.set_load(load_n_per_taxel)
        self._tick()

    def wait_sent(self, n: int, timeout_s: float) -> bool:
        """Block until `n` frames have been sent in total (False on timeout)."""
        with self._sent_cond:
            return self._sent_cond.wait_for(lambda: self.sent >= n, timeout_s)

    # -- the device ------------------------------------------------------------------------

    def _frame(self) -> bytes:
        counts = self.truth.offset_counts + self._load_n / self.truth.gain_n_per_count
        counts = counts + self._rng.normal(0.0, self._noise, size=layout.SHAPE)
        raw = np.clip(np.rint(counts), 0, self.truth.full_scale_counts).astype(np.int32)
        data = pack_frame(self._seq, time.time_ns(), raw, (self.pad_ok[0], self.pad_ok[1]))
        self._seq = (self._seq + 1) % SEQ_MODULUS
        return data

    @staticmethod
    def _every(n: int | None, k: int) -> bool:
        return n is not None and k % n == 0

    def _tick(self) -> None:
        with self._lock:
            self._n += 1
            k = self._n
            data = self._frame()
            if self._every(self.drop_every, k):
                self.dropped += 1
                return
            if self._every(self.corrupt_every, k):
                buf = bytearray(data)
                buf[20] ^= 0x5A
                data = bytes(buf)
                self.corrupted += 1
            out = [data]
            if self._held is not None:
                out.append(self._held)  # the delayed frame goes after a newer one
                self._held = None
            elif self._every(self.delay_every, k):
                self._held = data
                self.delayed += 1
                out = []
        for item in out:
            self._send(item)
        with self._sent_cond:
            self.sent += len(out)
            self._sent_cond.notify_all()

    def _loop(self) -> None:
        deadline = time.monotonic()
        while not self._stop.is_set():
            if not self._running.is_set():
                self._running.wait()
                deadline = time.monotonic()
                continue
            self._tick()
            deadline += self.period_s
            remaining = deadline - time.monotonic()
            if remaining > 0:
                self._stop.wait(remaining)
            elif remaining < -0.25:
                deadline = time.monotonic()


def main(argv: list[str] | None = None) -> None:
    """Send fake frames until interrupted (a bench stand-in for the pads)."""
    parser = argparse.ArgumentParser(description="fake fingertip pads (pad wire format, UDP)")
    parser.add_argument("--to", default="127.0.0.1:5600", help="HOST:PORT to send to")
    parser.add_argument("--rate-hz", type=float, default=100.0)
    parser.add_argument("--load-n", type=float, default=0.0, help="force on every taxel, N")
    parser.add_argument("--corrupt-every", type=int)
    parser.add_argument("--drop-every", type=int)
    parser.add_argument("--delay-every", type=int)
    args = parser.parse_args(argv)
    host, _, port = str(args.to).rpartition(":")
    pads = FakePads((host, int(port)), rate_hz=args.rate_hz)
    pads.corrupt_every, pads.drop_every, pads.delay_every = (
        args.corrupt_every,
        args.drop_every,
        args.delay_every,
    )
    pads.set_load(args.load_n)
    with pads, contextlib.suppress(KeyboardInterrupt):
        pads._stop.wait()


if __name__ == "__main__":
    main()
