"""The layout of every figure of sss.plots: a constrained-layout grid whose rows fit their content.

:func:`new_figure` makes the figure and its grid (the row heights are the largest each row may
take); :func:`finish` adds the title and shrinks every row of fixed-aspect panels (images,
snapshots, frames) to the height its panels fill, and the figure by as much, so no band of the
figure is left blank between rows. :func:`save` writes a figure in every format.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

TITLE_IN = 0.45   # inches for the figure title and the outer margins


def new_figure(width: float, heights, ncols: int = 1, **grid_kw):
    """(Figure, GridSpec) of ``len(heights)`` rows and ``ncols`` columns, constrained layout.

    ``heights`` (inches) are the panel heights of the rows; the figure is their sum plus the
    title. Rows whose panels all keep their aspect (images) shrink in :func:`finish`.
    """
    heights = [float(h) for h in heights]
    fig = plt.figure(figsize=(width, sum(heights) + TITLE_IN), layout="constrained")
    grid = fig.add_gridspec(len(heights), ncols, height_ratios=heights, **grid_kw)
    return fig, grid


def _is_colorbar(ax) -> bool:
    return hasattr(ax, "_colorbar")


def _fixed_aspect(ax) -> bool:
    return ax.get_aspect() != "auto" or ax.name == "3d"


def _row_heights(fig, grid):
    """{row: (cell height, height the panels need) in inches} of the rows of ``grid`` holding only
    fixed-aspect panels (each needs its width times its aspect)."""
    height = fig.get_figheight()
    rows, auto = {}, set()
    for ax in fig.axes:
        ss = ax.get_subplotspec()
        if ss is None or _is_colorbar(ax) or not ax.get_visible():
            continue
        top = ss.get_topmost_subplotspec()
        if top.get_gridspec() is not grid:
            continue
        span = top.rowspan
        if len(span) != 1 or ss.get_gridspec() is not grid or not _fixed_aspect(ax):
            auto.update(span)
            continue
        cell, active = ax.get_position(original=True), ax.get_position(original=False)
        need = active.height * cell.width / active.width if active.width > 0 else cell.height
        old = rows.get(span.start, (0.0, 0.0))
        rows[span.start] = (max(old[0], cell.height * height), max(old[1], need * height))
    return {r: v for r, v in rows.items() if r not in auto}


def fit_rows(fig, grid, iterations: int = 3, tol: float = 0.02) -> None:
    """Shrink the rows of fixed-aspect panels of ``grid`` to what their panels fill (never grow a
    row past its height in :func:`new_figure`), and the figure height by the same amount."""
    ratios = [float(r) for r in grid.get_height_ratios() or [1.0] * grid.nrows]
    for _ in range(iterations):
        fig.draw_without_rendering()
        rows = _row_heights(fig, grid)
        slack = {r: cell - need for r, (cell, need) in rows.items() if cell - need > tol * fig.get_figheight()}
        if not slack:
            return
        inner = {r: cell for r, (cell, _) in rows.items()}
        scale = sum(inner.values()) / sum(ratios[r] for r in inner) if inner else 1.0  # inches per ratio unit
        for r, s in slack.items():
            ratios[r] = max(ratios[r] - s / scale, 0.05 * ratios[r])
        fig.set_figheight(fig.get_figheight() - sum(slack.values()))
        grid.set_height_ratios(ratios)


def finish(fig, grid, title: str):
    """Title the figure, fit its rows (:func:`fit_rows`) and return it."""
    fig.suptitle(title)
    fit_rows(fig, grid)
    return fig


def save(fig, paths):
    """Write ``fig`` to every path (format from the suffix; PNG at 150 dpi) and close it."""
    for p in paths:
        Path(p).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(p, dpi=150, bbox_inches="tight")
    plt.close(fig)
