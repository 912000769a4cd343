"""The suite's pictures: one route picture per route, and a contact sheet of them all."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from services.commands.suite import Outcome


def route_pictures(folder: Path, outcomes: Sequence[Outcome]) -> list[tuple[str, Path]]:
    """`plot_route` of every route that ran, written to `folder`, as (title, file)."""
    from services.commands.route_plot import plot_route

    folder.mkdir(parents=True, exist_ok=True)
    pictures: list[tuple[str, Path]] = []
    for o in outcomes:
        if o.summary is None:
            continue
        file = folder / f"{o.row.scene}-{o.row.repeat}.png"
        plot_route(o.job.scene, o.summary, o.truth, str(file))
        mark = "✓" if o.row.succeeded else "✗"
        pictures.append((f"{mark} {o.row.scene} #{o.row.repeat}: {o.row.outcome}", file))
    return pictures


def contact_sheet(pictures: Sequence[tuple[str, Path]], out: Path, columns: int = 4) -> None:
    """The route pictures side by side, `columns` to a row, each titled."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.image as mpimg
    import matplotlib.pyplot as plt

    rows = math.ceil(len(pictures) / columns)
    fig, axes = plt.subplots(rows, columns, figsize=(4 * columns, 3.6 * rows), squeeze=False)
    for ax in axes.flat:
        ax.axis("off")
    for ax, (title, file) in zip(axes.flat, pictures, strict=False):
        ax.imshow(mpimg.imread(file))
        ax.set_title(title, fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=80)
    plt.close(fig)
