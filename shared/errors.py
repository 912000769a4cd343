"""The project's error hierarchy: every error we raise on purpose derives from CableRouteError."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from shared.messages.codes import ErrorCode


class CableRouteError(Exception):
    """Base of every error cableroute raises on purpose."""


class ConfigError(CableRouteError):
    """A settings file, environment variable or command-line value is missing or wrong."""


class SceneError(ConfigError):
    """A scene file is unreadable or describes an impossible scene; the message names the field."""


class DecodeError(CableRouteError):
    """A payload could not be turned into its message; says which key and which field."""

    def __init__(self, key: str, field: str, reason: str) -> None:
        super().__init__(f"{key}: {field}: {reason}")
        self.key = key
        self.field = field
        self.reason = reason


class DriverError(CableRouteError):
    """A device driver (robot, gripper, tactile pads, simulated cell) failed."""


class BusError(CableRouteError):
    """A bus operation failed: no reply, a timeout, a closed session."""


class RequestError(CableRouteError):
    """A service answered a request with an error reply; `code` says what kind."""

    def __init__(self, code: ErrorCode, detail: str) -> None:
        super().__init__(f"{code}: {detail}")
        self.code = code
        self.detail = detail
