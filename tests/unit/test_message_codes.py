"""The typed codes on messages: they must fit the status they come with, and the messages
that changed to carry them are at a new schema version that refuses the old one."""

from __future__ import annotations

import numpy as np
import pytest
from pydantic import ValidationError

from shared.abort_reasons import AbortReason
from shared.codec import decode, encode, encoding_for
from shared.errors import DecodeError
from shared.messages import (
    CollisionEvent,
    CommandStatus,
    ErrorReply,
    Message,
    MotionOutcome,
    OutcomeCause,
    RouteSummary,
    SimRobotState,
)
from shared.testing import example_messages

CHANGED = (MotionOutcome, ErrorReply, CollisionEvent, RouteSummary, SimRobotState)


def _outcome(status: CommandStatus, cause: OutcomeCause, by: str | None = None) -> MotionOutcome:
    return MotionOutcome(command_id=1, kind="motion", status=status, cause=cause, stopped_by=by)


@pytest.mark.parametrize(
    ("status", "cause", "by"),
    [
        (CommandStatus.ACCEPTED, OutcomeCause.ACCEPTED, None),
        (CommandStatus.COMPLETED, OutcomeCause.COMPLETED, None),
        (CommandStatus.COMPLETED, OutcomeCause.FORCE_LIMIT, None),
        (CommandStatus.STOPPED, OutcomeCause.STOP_COMMAND, "operator"),
        (CommandStatus.STOPPED, OutcomeCause.DEADMAN, None),
        (CommandStatus.REJECTED, OutcomeCause.WORKSPACE, None),
        (CommandStatus.FAULT, OutcomeCause.GRIPPER_TIMEOUT, None),
    ],
)
def test_an_outcome_whose_cause_fits_its_status_is_accepted(
    status: CommandStatus, cause: OutcomeCause, by: str | None
) -> None:
    assert _outcome(status, cause, by).cause is cause


@pytest.mark.parametrize(
    ("status", "cause", "by", "words"),
    [
        (CommandStatus.STOPPED, OutcomeCause.COMPLETED, None, "cannot end as stopped"),
        (CommandStatus.COMPLETED, OutcomeCause.DEADMAN, None, "cannot end as completed"),
        (CommandStatus.ACCEPTED, OutcomeCause.COMPLETED, None, "cannot end as accepted"),
        (CommandStatus.STOPPED, OutcomeCause.STOP_COMMAND, None, "stopped_by"),
        (CommandStatus.STOPPED, OutcomeCause.DEADMAN, "operator", "stopped_by"),
    ],
)
def test_an_outcome_whose_cause_does_not_fit_is_refused(
    status: CommandStatus, cause: OutcomeCause, by: str | None, words: str
) -> None:
    with pytest.raises(ValidationError, match=words):
        _outcome(status, cause, by)


def _summary(outcome: str, reason: AbortReason | None) -> RouteSummary:
    return RouteSummary.model_validate(
        {
            "route_id": "r",
            "outcome": outcome,
            "cause": reason,
            "reason": "" if reason is None else f"{reason}: test",
            "clips_inserted": (),
            "collisions": 0,
            "max_bending_strain": 0.0,
            "steps": 0,
            "compute_s": 0.0,
            "motion_s": 0.0,
            "executed_path_m": np.zeros((0, 3)),
        }
    )


def test_an_aborted_summary_says_why_in_a_code_and_a_routed_one_does_not() -> None:
    assert _summary("aborted", AbortReason.PLANNER_STUCK).reason.startswith("planner stuck")
    assert _summary("routed", None).cause is None
    with pytest.raises(ValidationError, match="cause"):
        _summary("aborted", None)
    with pytest.raises(ValidationError, match="cause"):
        _summary("routed", AbortReason.CABLE_LOST)


def test_a_lost_link_is_a_fault(rng: np.random.Generator) -> None:
    state = next(m for m in example_messages(rng) if isinstance(m, SimRobotState))
    with pytest.raises(ValidationError, match="link_lost"):
        SimRobotState.model_validate({**state.model_dump(), "link_lost": True, "fault": None})


@pytest.mark.parametrize("model", CHANGED, ids=lambda m: m.__name__)
def test_changed_messages_are_past_version_1_and_refuse_version_1(
    model: type[Message], rng: np.random.Generator
) -> None:
    message = next(m for m in example_messages(rng) if isinstance(m, model))
    version = model.SCHEMA_VERSION
    assert version >= 2
    assert encoding_for(model).endswith(f"{model.__name__}@{version}")
    old = encoding_for(model).replace(f"@{version}", "@1")
    with pytest.raises(DecodeError, match="@1"):
        decode("cableroute/test/x/y", encode(message), model, old)
