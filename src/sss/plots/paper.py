"""Figures of the paper from its own recordings (rule paper_figure, workflow/rules/paper.smk).

- ``kinematics``: Fig. 2A of one body from a real video: x and y of every point, curvature and
  speed kymographs, snapshots.
- ``arms``: several arms from one basal point (the hydra's tentacles): snapshots with skeletons, the
  length of every arm over time.
- ``agreement``: :func:`sss.plots.agreement.agreement_figure`.

Each takes the input files of rule paper_figure (skeleton, source, frames; agreement and drawn for
a case with an ``agreement:`` block), its params and the case name, and returns a Figure.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from .agreement import agreement_figure
from .data import (
    _results_at,
    cell_edges,
    curvature,
    read_frames,
    snapshot_rows,
    time_axis,
)
from .layout import finish, new_figure
from .palette import arm_colour
from .panels import mark_flagged, panel_map, panel_snapshots


def point_speed(points: np.ndarray, fps: float) -> np.ndarray:
    """|r_i(t + 1) - r_i(t)| per point (px/s with fps > 0, else px/frame): points [frames, N, 2] ->
    [frames, N], NaN in the last frame and wherever either frame is NaN."""
    step = np.linalg.norm(np.diff(points, axis=0), axis=-1) * (fps if fps and fps > 0 else 1.0)
    return np.concatenate((step, np.full((1, points.shape[1]), np.nan)))


def _snapshots(fig, cell, inputs, sk, rows, title):
    from ..io.skeleton_file import params_from_skeleton

    p = params_from_skeleton(inputs["skeleton"])
    frames = read_frames(inputs["source"], sk["frame"][rows], p.roi, p.channel)
    panel_snapshots(fig.add_subplot(cell), [frames[int(f)] for f in sk["frame"][rows]], _results_at(sk, rows),
                    title=title)


def kinematics(inputs, params, case):
    """Fig. 2A from a real video: coordinates, curvature and speed of every point over time."""
    from ..io.skeleton_file import load_skeleton

    sk = load_skeleton(inputs["skeleton"])
    pts = np.where(sk["ok"][:, :1, None, None], sk["points"][:, :1], np.nan)[:, 0]
    fps = float(sk["fps"])
    t, tl = time_axis(len(pts), fps)
    stride = max(pts.shape[1] // 100, 1)
    speed_unit = "px/s" if fps > 0 else "px/frame"
    flagged = ~np.asarray(sk["ok"])[:, 0]
    fig, grid = new_figure(13, [3.0, 3.0, 3.4], 2)
    panel_map(fig.add_subplot(grid[0, 0]), pts[..., 0], t, tl, "x (px)", "x coordinate of each point",
              flagged=flagged)
    panel_map(fig.add_subplot(grid[0, 1]), pts[..., 1], t, tl, "y (px)", "y coordinate of each point",
              flagged=flagged)
    # tangent angle smoothed over 4 of the ~100 samples (4 % of the body): a real centreline wiggles
    # by a pixel, which at 1 px spacing would swamp the body's bends
    panel_map(fig.add_subplot(grid[1, 0]), curvature(pts[:, ::stride], smooth=4), t, tl, "curvature (1/px)",
              "curvature kymograph", cmap="RdBu_r", ylabel=f"point index i / {stride}", flagged=flagged)
    panel_map(fig.add_subplot(grid[1, 1]), point_speed(pts[:, ::stride], fps), t, tl, f"speed ({speed_unit})",
              "speed kymograph |$\\Delta$r$_i$|", cmap="magma", ylabel=f"point index i / {stride}",
              flagged=flagged)
    rows = snapshot_rows(len(pts), params["snapshots"])
    _snapshots(fig, grid[2, :], inputs, sk, rows, f"snapshots at {', '.join(f'{v:.1f}' for v in t[rows])} "
                                                   f"{tl.split('(')[1][:-1]}")
    return finish(fig, grid, f"{case}: spine dynamics (flagged frames blank, hatched)")


def stem_and_arm_lengths(points: np.ndarray, ok: np.ndarray, stride: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """(stem [frames], arms [frames, arms]) px: the stretch the ok curves share from the basal point
    (:func:`sss.cases.agreement.shared_stretch`, the body column up to where the arms part) and each ok
    arm's length beyond it (NaN where an arm is flagged). points [frames, arms, N, 2]; every
    ``stride``-th point is used for the shared stretch (1000 points on a ~300 px arm: ~1 px)."""
    from ..curve import arc_length
    from ..cases.agreement import shared_stretch

    stem = np.array([shared_stretch([c[::stride] for c, good in zip(frame, keep) if good])
                     for frame, keep in zip(points, ok)])
    total = np.array([[arc_length(c)[-1] if good else np.nan for c, good in zip(frame, keep)]
                      for frame, keep in zip(points, ok)])
    return stem, total - stem[:, None]


def drawn_stem_and_arm_lengths(curves: list[dict], stem: str, names: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """The same from the drawn curves (each run from the basal point through the hub, the stem
    ``stem`` put in front, sss.cases.drawn.prefix_stem): (stem length [frames], length beyond it
    [frames, len(names)]) px, NaN where a curve was not found."""
    from ..curve import arc_length

    def length(c):
        return np.nan if c is None else arc_length(c)[-1]

    stems = np.array([length(c.get(stem)) for c in curves])
    return stems, np.array([[length(c.get(n)) for n in names] for c in curves]) - stems[:, None]


def arms(inputs, params, case):
    """Several arms from one basal point: snapshots with skeletons, every arm's length beyond the
    body column, and the body column's length (basal point to where the arms part) over time; with
    drawn curves (an ``agreement:`` case) theirs dashed beside ours."""
    from ..io.skeleton_file import load_skeleton
    from ..cases.drawn import load_drawn

    sk = load_skeleton(inputs["skeleton"])
    n_arms = sk["points"].shape[1]
    t, tl = time_axis(len(sk["frame"]), float(sk["fps"]))
    stem, lengths = stem_and_arm_lengths(np.asarray(sk["points"], float), np.asarray(sk["ok"]))
    fig, grid = new_figure(13, [4.0, 3.4, 2.4])
    _snapshots(fig, grid[0, 0], inputs, sk, snapshot_rows(len(t), params["snapshots"]), "snapshots with skeletons")
    ax_arm, ax_stem = fig.add_subplot(grid[1, 0]), fig.add_subplot(grid[2, 0])
    for a in range(n_arms):
        ax_arm.plot(t, lengths[:, a], lw=0.9, color=arm_colour(a), label=f"arm #{a + 1}")
    ax_stem.plot(t, stem, lw=0.9, color="k", label="ours (where our curves part)")
    if "drawn" in inputs and "agreement" in inputs:
        frames, curves, names = load_drawn(inputs["drawn"])
        matched = pd.read_csv(inputs["agreement"]).groupby("arm")["curve"].first()
        stem_name = (params.get("agreement") or {}).get("stem")
        row_of = {int(f): k for k, f in enumerate(frames)}
        take = [row_of.get(int(f)) for f in sk["frame"]]
        curves = [curves[k] if k is not None else {} for k in take]
        if stem_name in names:
            their_stem, theirs = drawn_stem_and_arm_lengths(curves, stem_name, list(matched))
            for j, a in enumerate(matched.index):
                ax_arm.plot(t, theirs[:, j], lw=0.7, ls="--", color=arm_colour(a - 1),
                            label=f"theirs ({matched[a]})")
            ax_stem.plot(t, their_stem, lw=0.9, ls="--", color="tab:red", label=f"theirs (drawn {stem_name})")
    flagged = ~np.asarray(sk["ok"]).all(axis=1)
    edges = cell_edges(t)
    marks = [mark_flagged(ax, edges, flagged, what="frames (an arm or more)", alpha=0.2)
             for ax in (ax_arm, ax_stem)]
    ax_arm.set(xlabel=tl, ylabel="length (px)", title="arm lengths beyond the body column (ok frames; dashed: "
                                                       "the authors' drawn curves)")
    ax_arm.legend(handles=ax_arm.get_legend_handles_labels()[0] + marks[:1] * (marks[0] is not None), fontsize=6,
                  ncol=6, loc="upper right")
    ax_stem.set(xlabel=tl, ylabel="length (px)", title="body column: basal point (deepest point) to where the "
                                                        "arms part (the hypostome)")
    ax_stem.legend(handles=ax_stem.get_legend_handles_labels()[0] + marks[1:] * (marks[1] is not None), fontsize=7,
                   loc="upper right")
    return finish(fig, grid, f"{case}: arms from one basal point")


PAPER_FIGURES = {"agreement": agreement_figure, "kinematics": kinematics, "arms": arms}
