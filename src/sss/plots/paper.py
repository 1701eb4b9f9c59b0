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
from .figures import (_results_at, curvature, panel_lines, panel_map, panel_snapshots, plt, read_frames,
                      snapshot_rows, time_axis)


def point_speed(points: np.ndarray, fps: float) -> np.ndarray:
    """|r_i(t + 1) - r_i(t)| per point (px/s with fps > 0, else px/frame): points [frames, N, 2] ->
    [frames, N], NaN in the last frame and wherever either frame is NaN."""
    step = np.linalg.norm(np.diff(points, axis=0), axis=-1) * (fps if fps and fps > 0 else 1.0)
    return np.concatenate((step, np.full((1, points.shape[1]), np.nan)))


def _snapshots(fig, cell, inputs, sk, rows, title):
    from ..workflow_config import params_from_skeleton

    p = params_from_skeleton(inputs["skeleton"])
    frames = read_frames(inputs["source"], sk["frame"][rows], p.roi, p.channel)
    panel_snapshots(fig.add_subplot(cell), [frames[int(f)] for f in sk["frame"][rows]], _results_at(sk, rows),
                    title=title)


def kinematics(inputs, params, case):
    """Fig. 2A from a real video: coordinates, curvature and speed of every point over time."""
    from ..workflow_config import load_skeleton

    sk = load_skeleton(inputs["skeleton"])
    pts = np.where(sk["ok"][:, :1, None, None], sk["points"][:, :1], np.nan)[:, 0]
    fps = float(sk["fps"])
    t, tl = time_axis(len(pts), fps)
    stride = max(pts.shape[1] // 100, 1)
    speed_unit = "px/s" if fps > 0 else "px/frame"
    fig = plt.figure(figsize=(13, 10), constrained_layout=True)
    grid = fig.add_gridspec(3, 2)
    panel_map(fig.add_subplot(grid[0, 0]), pts[..., 0], t, tl, "x (px)", "x coordinate of each point")
    panel_map(fig.add_subplot(grid[0, 1]), pts[..., 1], t, tl, "y (px)", "y coordinate of each point")
    panel_map(fig.add_subplot(grid[1, 0]), curvature(pts[:, ::stride]), t, tl, "curvature (1/px)",
              "curvature kymograph", cmap="RdBu_r", ylabel=f"point index i / {stride}")
    panel_map(fig.add_subplot(grid[1, 1]), point_speed(pts[:, ::stride], fps), t, tl, f"speed ({speed_unit})",
              "speed kymograph |$\\Delta$r$_i$|", cmap="magma", ylabel=f"point index i / {stride}")
    rows = snapshot_rows(len(pts), params["snapshots"])
    _snapshots(fig, grid[2, :], inputs, sk, rows, f"snapshots at {', '.join(f'{v:.1f}' for v in t[rows])} "
                                                   f"{tl.split('(')[1][:-1]}")
    fig.suptitle(f"{case}: spine dynamics (flagged frames blank)")
    return fig


def arms(inputs, params, case):
    """Several arms from one basal point: snapshots with skeletons and every arm's length over time."""
    from ..workflow_config import load_skeleton

    sk = load_skeleton(inputs["skeleton"])
    fr = pd.read_csv(inputs["frames"])
    n_arms = sk["points"].shape[1]
    t, tl = time_axis(len(sk["frame"]), float(sk["fps"]))
    lengths = np.full((len(t), n_arms), np.nan)
    row_of = {int(f): k for k, f in enumerate(sk["frame"])}
    good = fr[fr["status"] == "ok"]
    lengths[[row_of[int(f)] for f in good["frame"]], good["arm"].to_numpy() - 1] = good["length_px"]
    fig = plt.figure(figsize=(13, 8), constrained_layout=True)
    grid = fig.add_gridspec(2, 1)
    _snapshots(fig, grid[0, 0], inputs, sk, snapshot_rows(len(t), params["snapshots"]), "snapshots with skeletons")
    panel_lines(fig.add_subplot(grid[1, 0]), t, lengths, tl, "length (px)", "arm lengths (ok frames)",
                labels=[f"arm #{a + 1}" for a in range(n_arms)])
    fig.suptitle(f"{case}: arms from one basal point")
    return fig


PAPER_FIGURES = {"agreement": agreement_figure, "kinematics": kinematics, "arms": arms}
