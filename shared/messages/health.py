"""Heartbeats and health replies, the same message for both."""

from __future__ import annotations

from typing import ClassVar

from pydantic import Field

from shared.messages.base import Message
from shared.messages.codes import ErrorCode


class Health(Message):
    """A service's health: streamed as a heartbeat and returned by its health query."""

    service: str
    pid: int = Field(ge=0)
    state: str = Field(description="starting, ready, degraded, stopping")
    healthy: bool
    uptime_s: float = Field(ge=0)
    counters: dict[str, int] = Field(default_factory=dict)
    detail: str = ""


class ErrorReply(Message):
    """A service could not answer a request: `code` says what kind, `detail` says why."""

    SCHEMA_VERSION: ClassVar[int] = 2

    code: ErrorCode
    detail: str
    request_id: int | None = None


class Empty(Message):
    """A request that carries nothing (health queries)."""
