"""The errors a shape request raises when it cannot be answered with a right shape."""

from __future__ import annotations

from shared.errors import CableRouteError


class ShapeRequestError(CableRouteError):
    """The request is impossible (cable would stretch, bad clip list, NaN) or the solve failed."""


class NotConvergedError(ShapeRequestError):
    """The solver stopped at its iteration limit before converging."""
