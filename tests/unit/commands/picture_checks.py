"""Checks on a drawn matplotlib figure: legends outside the plots and in words, units on
every axis, which artists carry which gid."""

from __future__ import annotations

import re

from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.legend import Legend

UNIT = re.compile(r"\[[^\]]+\]")
WORD = re.compile(r"[A-Za-z]{4,}")


def legends(fig: Figure) -> list[Legend]:
    """Every legend of the figure: the figure's own and each axes'."""
    found = list(fig.legends)
    found += [leg for ax in fig.axes if (leg := ax.get_legend()) is not None]
    return found


def assert_legends_outside(fig: Figure, plots: list[Axes]) -> None:
    """No legend box overlaps any of `plots` once drawn."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
    assert legends(fig), "the figure has no legend"
    for leg in legends(fig):
        box = leg.get_window_extent(renderer)
        for ax in plots:
            area = ax.get_window_extent(renderer)
            assert not box.overlaps(area), f"legend over the plot {ax.get_title()!r}"


def assert_legends_in_words(fig: Figure) -> None:
    """Every legend entry says what it is in at least one word (not a bare symbol)."""
    for leg in legends(fig):
        for text in leg.get_texts():
            assert WORD.search(text.get_text()), f"legend entry {text.get_text()!r} has no word"


def assert_units(ax: Axes, *, z: bool = False) -> None:
    """The axes' x and y labels (and z, for 3-D axes) name a unit in brackets."""
    labels = [ax.get_xlabel(), ax.get_ylabel()]
    if z:
        labels.append(ax.get_zlabel())  # type: ignore[attr-defined]
    for label in labels:
        assert UNIT.search(label), f"axis label {label!r} has no [unit]"


def gids(ax: Axes) -> set[str]:
    """The gids of the axes' patches, lines and collections."""
    artists = [*ax.patches, *ax.lines, *ax.collections]
    return {g for a in artists if (g := a.get_gid()) is not None}
