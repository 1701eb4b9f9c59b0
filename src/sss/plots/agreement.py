"""Figure ``agreement``: our skeleton against the curves drawn over the frames (sss.cases.agreement).

Top row: the distributions over frames of the two directed mean distances per curve, and the
length ratio over time; bottom row: the worst frames with both curves drawn.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from .data import read_frames, time_axis
from .layout import finish, new_figure
from .palette import arm_colour


def panel_distance_histograms(ax, table: pd.DataFrame):
    """Histograms of ours -> theirs and theirs -> ours (px) over the ok frames, one colour per curve."""
    good = table[table["ours_ok"]].dropna(subset=["mean_ours_to_theirs_px"])
    top = float(np.nanpercentile(good[["mean_ours_to_theirs_px", "mean_theirs_to_ours_px"]], 99)) if len(good) else 1
    from matplotlib.lines import Line2D

    bins = np.linspace(0, max(top, 1.0), 40)
    handles = []   # lines, not the step outlines: a step histogram's legend patch drops its line style
    for k, (name, g) in enumerate(good.groupby("curve", sort=False)):
        c = arm_colour(k)
        ax.hist(g["mean_ours_to_theirs_px"], bins, histtype="step", color=c)
        ax.hist(g["mean_theirs_to_ours_px"], bins, histtype="step", color=c, ls="--")
        handles += [Line2D([], [], color=c, label=f"{name}: ours -> theirs"),
                    Line2D([], [], color=c, ls="--", label=f"{name}: theirs -> ours")]
    ax.set(xlabel="mean distance per frame (px)", ylabel="frames", title="distance distributions (ok frames)")
    ax.legend(handles=handles, fontsize=6)


def panel_length_ratio(ax, table: pd.DataFrame, fps: float):
    """Our length over theirs per frame and curve (flagged frames hollow)."""
    t, tl = time_axis(int(table["frame"].max()) + 1, fps)
    for k, (name, g) in enumerate(table.groupby("curve", sort=False)):
        c = arm_colour(k)
        ok = g["ours_ok"].to_numpy()
        ax.plot(t[g["frame"][ok]], g["length_ratio"][ok], ".", ms=3, color=c, label=name)
        ax.plot(t[g["frame"][~ok]], g["length_ratio"][~ok], "o", ms=3, mfc="none", color=c)
    if (~table["ours_ok"]).any():
        ax.plot([], [], "o", ms=3, mfc="none", color="k", label="our frame flagged")
    ax.axhline(1, color="k", lw=0.5)
    ax.set(xlabel=tl, ylabel="length ours / theirs", title="length ratio (hollow: our frame flagged)")
    ax.legend(fontsize=6)


def panel_frame_pair(ax, gray, ours: np.ndarray, theirs: dict, title: str, margin: int = 15,
                     arm: int | None = None, curve: str | None = None):
    """One frame with our curves [arms, N, 2] (solid) and the drawn ones {name: [n, 2]} (dashed),
    cropped to both; with ``arm`` (0-based) and ``curve``, that pair is drawn bold, the rest thin."""
    ax.imshow(gray, cmap="gray", interpolation="nearest")
    xy = [c for c in ours if np.isfinite(c).all()] + [c for c in theirs.values() if c is not None]
    first = True
    for a, c in enumerate(ours):
        if np.isfinite(c).all():
            bold = arm is None or a == arm
            ax.plot(c[:, 0], c[:, 1], color="red", lw=1.6 if bold else 0.6, alpha=1 if bold else 0.6,
                    label="ours" if first else None)
            ax.plot(*c[0], "r+", ms=8)
            first = False
    first = True
    for name, c in theirs.items():
        if c is not None:
            bold = curve is None or name == curve
            ax.plot(c[:, 0], c[:, 1], color="cyan", lw=1.4 if bold else 0.6, ls="--", alpha=1 if bold else 0.6,
                    label="theirs (drawn)" if first else None)
            ax.plot(*c[0], "cx", ms=6)
            first = False
    if xy:
        allxy = np.vstack(xy)
        (x0, y0), (x1, y1) = allxy.min(0) - margin, allxy.max(0) + margin
        ax.set(xlim=(max(x0, 0), min(x1, gray.shape[1] - 1)), ylim=(min(y1, gray.shape[0] - 1), max(y0, 0)))
    ax.set_title(title, fontsize=9)
    ax.set(xticks=[], yticks=[])
    ax.legend(fontsize=6, loc="lower right")


def agreement_figure(inputs, params, case, worst: int = 3):
    """The agreement figure of a case (inputs: skeleton, source, agreement, drawn)."""
    from ..io.skeleton_file import load_skeleton, params_from_skeleton
    from ..cases.agreement import worst_frames
    from ..cases.drawn import load_drawn

    sk = load_skeleton(inputs["skeleton"])
    p = params_from_skeleton(inputs["skeleton"])
    table = pd.read_csv(inputs["agreement"])
    frames, curves, _ = load_drawn(inputs["drawn"])
    bad = worst_frames(table, worst, apart=20)   # distinct events, not one event's neighbouring frames
    picks = list(dict.fromkeys(int(f) for f in bad["frame"]))
    grays = read_frames(inputs["source"], picks, p.roi, p.channel) if picks else {}
    row_of = {int(f): k for k, f in enumerate(sk["frame"])}
    drawn_of = {int(f): k for k, f in enumerate(frames)}
    fig, grid = new_figure(13, [3.6, 3.8], max(len(picks), 2))
    panel_distance_histograms(fig.add_subplot(grid[0, : grid.ncols // 2]), table)
    panel_length_ratio(fig.add_subplot(grid[0, grid.ncols // 2:]), table, float(sk["fps"]))
    for j, f in enumerate(picks):
        r = bad[bad["frame"] == f].iloc[0]
        several = sk["points"].shape[1] > 1
        panel_frame_pair(fig.add_subplot(grid[1, j]), grays[f], sk["points"][row_of[f]], curves[drawn_of[f]],
                         f"frame {f}{f', arm {r.arm} / {r.curve}' if several else ''}\n"
                         f"{r.mean_ours_to_theirs_px:.1f} / {r.mean_theirs_to_ours_px:.1f} px, "
                         f"length x{r.length_ratio:.2f}", arm=int(r.arm) - 1 if several else None,
                         curve=r.curve if several else None)
    return finish(fig, grid, f"{case}: our skeleton (red) against the authors' drawn skeleton (cyan, dashed)")
