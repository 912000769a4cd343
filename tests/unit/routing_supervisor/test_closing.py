"""The closing procedure ends, finds D where the pads pass the threshold, centres the TCP on
a cable that lies off it, and fails cleanly."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

import numpy as np
import pytest
from scipy.optimize import brentq

from services.routing_supervisor.closing import (
    ClosingOutcome,
    ClosingParams,
    ClosingStep,
    closing_step,
)
from shared import tactile_layout as layout
from shared.arrays import F64Array

from .synthetic_tactile import taxel_image

START_M = 0.02


def run_closing(
    sense: Callable[[float, float], F64Array], params: ClosingParams, start_m: float = START_M
) -> tuple[ClosingStep, int, float]:
    """Drive the step function as the supervisor would: sense(opening, shifted) is the image
    at that opening with the TCP shifted along y so far; the last step, the count, the shift."""
    opening, shifted = start_m, 0.0
    closings = math.ceil((start_m - params.min_opening_m) / params.step_m)
    limit = closings + math.ceil(start_m / params.step_m) + 1
    for calls in range(1, limit + 1):
        step = closing_step(opening, sense(opening, shifted), params, shifted)
        if step.outcome is ClosingOutcome.SHIFT:
            assert step.opening_m == opening  # keeps the opening
            assert abs(step.shift_m) == pytest.approx(0.5 * params.step_m)
            shifted += step.shift_m
            continue
        if step.outcome is not ClosingOutcome.CLOSE:
            return step, calls, shifted
        assert step.opening_m < opening  # always closes
        opening = step.opening_m
    raise AssertionError(f"closing did not end within {limit} calls")


@functools.cache
def stall_opening_m(offset_m: float, limit_n: float) -> float:
    """The opening (m) at which coupled fingers stop on a rigid cable `offset_m` off the TCP
    along y: there the near pad alone carries both fingers' force limit `limit_n` (N)."""

    def excess(opening: float) -> float:
        return float(taxel_image(0.0, 0.0, 0.0, opening, y0_m=offset_m).sum()) - limit_n

    return float(brentq(excess, 0.0, 0.03, xtol=1e-7))


def test_finds_d_where_both_pads_pass_the_threshold(rng: np.random.Generator) -> None:
    params = ClosingParams(step_m=0.0002, threshold_n=0.3)

    def sense(opening: float, shifted: float) -> F64Array:
        return taxel_image(0.0, 0.0005, 0.0, opening, y0_m=-shifted, rng=rng, noise_n=0.005)

    step, calls, shifted = run_closing(sense, params)
    assert shifted == 0.0  # a centred cable: no shift
    assert step.outcome is ClosingOutcome.DONE
    d = step.opening_m
    assert min(step.pad_force_n) >= 0.3
    # The first opening of the sequence with both pads at 0.3 N: one step wider did not pass.
    wider = taxel_image(0.0, 0.0005, 0.0, d + params.step_m).sum(axis=(1, 2))
    assert wider.min() < 0.3 + 0.05  # noise margin
    assert 2 * 0.004 - 0.0015 < d < 2 * 0.004  # just under the 8 mm hose
    assert calls == round((START_M - d) / params.step_m) + 1


def test_fully_closed_without_contact_fails(rng: np.random.Generator) -> None:
    params = ClosingParams(step_m=0.001)

    def sense(opening: float, shifted: float) -> F64Array:
        return np.abs(rng.normal(0.0, 0.005, layout.SHAPE))

    step, calls, _ = run_closing(sense, params)
    assert step.outcome is ClosingOutcome.FAILED
    assert step.opening_m == params.min_opening_m
    assert "not between the fingers" in step.reason
    assert calls == round(START_M / params.step_m) + 1


@pytest.mark.parametrize("offset_m", [-0.0016, 0.0016, -0.003, 0.0043])
def test_a_cable_off_the_tcp_is_centred_on_not_pushed(offset_m: float) -> None:
    # A cable too stiff to move (the PA12 hose 6 cm from clip 1), off the TCP along y by
    # the shape estimate's error. Coupled fingers with a 1.5 N limit each stop where the
    # near pad carries 3 N; pushing the cable to the centre is not possible.
    params = ClosingParams(step_m=0.0005, threshold_n=0.3, start_opening_m=0.014)

    def sense(opening: float, shifted: float) -> F64Array:
        offset = offset_m - shifted
        fingers = max(opening, stall_opening_m(round(offset, 9), 3.0))
        return taxel_image(0.0, 0.0, 0.0, fingers, y0_m=offset)

    step, _, shifted = run_closing(sense, params, start_m=0.014)
    assert step.outcome is ClosingOutcome.DONE, step.reason
    assert min(step.pad_force_n) >= 0.3
    assert abs(shifted - offset_m) <= 0.5 * params.step_m  # the TCP went onto the cable
    assert 2 * 0.004 - 0.0015 < step.opening_m < 2 * 0.004  # D as for a centred cable


def test_one_pad_alone_shifts_towards_it_unless_either_is_enough() -> None:
    one_pad = np.zeros(layout.SHAPE)
    one_pad[1, :, 1:3] = 0.1  # 1 N on pad 1 (on +y), nothing on pad 0
    both = closing_step(0.01, one_pad, ClosingParams())
    assert both.outcome is ClosingOutcome.SHIFT
    assert both.opening_m == 0.01
    assert both.shift_m == pytest.approx(0.00025)
    pad0 = closing_step(0.01, one_pad[::-1].copy(), ClosingParams(), shifted_m=-0.001)
    assert pad0.outcome is ClosingOutcome.SHIFT
    assert pad0.shift_m == pytest.approx(-0.00025)
    either = closing_step(0.01, one_pad, ClosingParams(require_both_pads=False))
    assert either.outcome is ClosingOutcome.DONE
    assert either.opening_m == 0.01


def test_after_crossing_the_cable_the_fingers_close() -> None:
    one_pad = np.zeros(layout.SHAPE)
    one_pad[1, :, 1:3] = 0.1  # pad 1 alone, after shifting towards pad 0
    step = closing_step(0.01, one_pad, ClosingParams(), shifted_m=-0.001)
    assert step.outcome is ClosingOutcome.CLOSE
    assert step.opening_m == pytest.approx(0.0095)
    at_end = closing_step(0.0, one_pad, ClosingParams(), shifted_m=-0.001)
    assert at_end.outcome is ClosingOutcome.FAILED
    assert "fully closed" in at_end.reason


def test_a_cable_that_stays_on_one_pad_fails_within_half_the_start_opening() -> None:
    one_pad = np.zeros(layout.SHAPE)
    one_pad[0, :, 1:3] = 0.1  # pad 0 pressed wherever the TCP goes: not the cable between

    params = ClosingParams(start_opening_m=0.014)
    step, calls, shifted = run_closing(lambda _o, _s: one_pad, params, start_m=0.014)
    assert step.outcome is ClosingOutcome.FAILED
    assert "cannot be centred" in step.reason
    assert shifted == pytest.approx(-0.007)  # half the starting opening, in 0.25 mm shifts
    assert step.opening_m == 0.014  # shifting, never closing
    assert calls == round(0.007 / 0.00025) + 1


def test_pinch_while_closing_fails() -> None:
    crushed = taxel_image(0.0, 0.0, 0.0, 0.004)
    assert crushed.sum(axis=(1, 2)).max() > 5.0
    step = closing_step(0.004, crushed, ClosingParams())
    assert step.outcome is ClosingOutcome.FAILED
    assert "pinched" in step.reason


def test_last_step_stops_at_fully_closed() -> None:
    params = ClosingParams(step_m=0.001, min_opening_m=0.002)
    step = closing_step(0.0025, np.zeros(layout.SHAPE), params)
    assert step.outcome is ClosingOutcome.CLOSE
    assert step.opening_m == 0.002


def test_bad_inputs_raise() -> None:
    image = np.zeros(layout.SHAPE)
    with pytest.raises(ValueError, match="outside"):
        closing_step(0.2, image)
    with pytest.raises(ValueError, match="outside"):
        closing_step(-0.001, image)
    with pytest.raises(ValueError, match="finite"):
        closing_step(math.nan, image)
    with pytest.raises(ValueError, match="shifted_m"):
        closing_step(0.01, image, shifted_m=math.inf)
    with pytest.raises(ValueError, match="shape"):
        closing_step(0.01, np.zeros((2, 4, 5)))
    bad = image.copy()
    bad[0, 0, 0] = math.nan
    with pytest.raises(ValueError, match="NaN"):
        closing_step(0.01, bad)
    with pytest.raises(ValueError, match="step_m"):
        ClosingParams(step_m=0.0)
    with pytest.raises(ValueError, match="min_opening_m"):
        ClosingParams(min_opening_m=0.06)
    with pytest.raises(ValueError, match="start_opening_m"):
        ClosingParams(start_opening_m=0.06)
