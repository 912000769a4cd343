"""Numbers as MJCF attribute text."""

from __future__ import annotations

from shared.arrays import F64Array


def num(x: float) -> str:
    """One number, 9 significant digits."""
    return f"{x:.9g}"


def vec(xs: F64Array | tuple[float, ...] | list[float]) -> str:
    """Numbers separated by spaces."""
    return " ".join(num(float(x)) for x in xs)
