"""`cableroute tactile calibrate` against the fake pads: it fits the fake's offsets and gains."""

from __future__ import annotations

import argparse
import socket
from pathlib import Path

import numpy as np
import pytest

from services.commands.exit_codes import EXIT_CANNOT_RUN, EXIT_FAILED
from services.commands.tactile import register, run_calibrate
from services.tactile_gateway.drivers.calibration_file import load_calibration
from services.tactile_gateway.drivers.fake_pads import FakePads

pytestmark = pytest.mark.integration

LOAD_N_PER_PAD = 2.0  # 0.1 N per taxel: about 50 counts on the fake's gains


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


def _args(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    register(parser.add_subparsers())
    return parser.parse_args(argv)


async def test_calibrate_recovers_the_fake_pads_truth(tmp_path: Path) -> None:
    port = _free_udp_port()
    out = tmp_path / "pads.yaml"
    prompts: list[str] = []
    with FakePads(("127.0.0.1", port), rate_hz=200.0, noise_counts=1.5) as fake:

        async def operator(message: str) -> None:
            prompts.append(message)
            fake.set_load(0.0 if len(prompts) == 1 else LOAD_N_PER_PAD / 20)

        args = _args(
            [
                "tactile",
                "calibrate",
                "--udp",
                f"127.0.0.1:{port}",
                "--load-n",
                str(LOAD_N_PER_PAD),
                "--out",
                str(out),
                "--frames",
                "200",
                "--settle-s",
                "0.05",
            ]
        )
        assert await run_calibrate(args, operator) == 0
    assert len(prompts) == 2
    cal = load_calibration(out)
    # 200 frames of σ = 1.5 counts: offsets to ±5σ/√200 = ±0.53 counts; the response of
    # ~50 counts to about 1 %, so the gains to 2 %.
    np.testing.assert_allclose(cal.offset_counts, fake.truth.offset_counts, atol=0.6)
    np.testing.assert_allclose(cal.gain_n_per_count, fake.truth.gain_n_per_count, rtol=0.02)
    forces, saturated = cal.apply(fake.truth.offset_counts + 0.1 / fake.truth.gain_n_per_count)
    np.testing.assert_allclose(forces, 0.1, rtol=0.03)
    assert not saturated


async def test_no_load_means_no_file(tmp_path: Path) -> None:
    port = _free_udp_port()
    out = tmp_path / "pads.yaml"
    with FakePads(("127.0.0.1", port), rate_hz=200.0) as fake:

        async def forgetful_operator(message: str) -> None:
            fake.set_load(0.0)

        args = _args(
            [
                "tactile",
                "calibrate",
                "--udp",
                f"127.0.0.1:{port}",
                "--load-n",
                "2",
                "--out",
                str(out),
                "--frames",
                "20",
                "--settle-s",
                "0",
            ]
        )
        assert await run_calibrate(args, forgetful_operator) == EXIT_FAILED
    assert not out.exists()


async def test_no_pads_means_exit_3_could_not_run(tmp_path: Path) -> None:
    args = _args(
        [
            "tactile",
            "calibrate",
            "--udp",
            f"127.0.0.1:{_free_udp_port()}",
            "--load-n",
            "2",
            "--out",
            str(tmp_path / "x.yaml"),
            "--open-timeout-s",
            "0.2",
        ]
    )

    async def operator(message: str) -> None:
        raise AssertionError("must not prompt without pads")

    assert await run_calibrate(args, operator) == EXIT_CANNOT_RUN
