"""Panels of the paper's figures: each function takes arrays and a matplotlib Axes and draws one
panel with labelled axes and units (coordinates in pixels, x right, y down).

Flagged frames are blank in kymographs and time series; :func:`mark_flagged` hatches those
stretches (and draws a solid bar along the top edge, visible even for one frame of many) and
gives them a legend entry.
"""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import PatchCollection  # noqa: E402
from matplotlib.patches import Patch, Rectangle  # noqa: E402
from matplotlib.transforms import blended_transform_factory  # noqa: E402

from .data import cell_edges, stretches  # noqa: E402
from .palette import FLAG_COLOUR, FLAG_HATCH, arm_colour, category_style  # noqa: E402


def mark_flagged(ax, edges, flagged, bands=None, what="frames", alpha=0.6):
    """Hatch the flagged stretches of ``flagged`` [T] (or [T, arms] with ``bands`` [(row0, row1)]
    per arm: each arm's rows only) between time ``edges`` [T + 1] (hatch opacity ``alpha``: lower
    where other curves go on through the stretch); returns the legend handle ("flagged: k of T
    frames"), or None when nothing is flagged."""
    flagged = np.asarray(flagged, bool)
    if not flagged.any():
        return None
    per_arm = flagged.reshape(len(flagged), -1)
    y0, y1 = ax.get_ylim()
    bands = bands or [(min(y0, y1), max(y0, y1))] * per_arm.shape[1]
    boxes, top = [], []
    for a in range(per_arm.shape[1]):
        lo, hi = bands[a]
        for i, j in stretches(per_arm[:, a]):
            boxes.append(Rectangle((edges[i], lo), edges[j] - edges[i], hi - lo))
    for i, j in stretches(per_arm.any(axis=1)):
        top.append(Rectangle((edges[i], 0.97), edges[j] - edges[i], 0.03))
    ax.add_collection(PatchCollection(boxes, facecolor="none", edgecolor=FLAG_COLOUR, hatch=FLAG_HATCH, lw=0,
                                      alpha=alpha, zorder=3))
    ax.add_collection(PatchCollection(top, facecolor=FLAG_COLOUR, edgecolor=FLAG_COLOUR, lw=0.5, zorder=4,
                                      transform=blended_transform_factory(ax.transData, ax.transAxes)))
    ax.set_ylim(y0, y1)
    n, k = per_arm.shape
    count = f"{int(per_arm.any(axis=1).sum())} of {n} {what}" if k == 1 else \
        f"{int(per_arm.sum())} of {n * k} frame/arms"
    return Patch(facecolor="white", edgecolor=FLAG_COLOUR, hatch=FLAG_HATCH, label=f"flagged: {count}")


def panel_image(ax, image, title, cmap="gray", extent=None, colorbar=None, **kw):
    """An image or scalar field; ``colorbar`` is the label (with units) of an added colour bar."""
    im = ax.imshow(image, cmap=cmap, extent=extent, interpolation="nearest", **kw)
    ax.set(title=title, xlabel="x (px)", ylabel="y (px)")
    if colorbar:
        ax.figure.colorbar(im, ax=ax, label=colorbar, fraction=0.046, pad=0.03)
    return im


def panel_points(ax, points, marker, colour, label):
    """Mark points [k, 2] (x, y px) on an image panel."""
    points = np.atleast_2d(points)
    ax.plot(points[:, 0], points[:, 1], marker, color=colour, ms=7, mew=1.5, ls="none", label=label)


def panel_curves(ax, gray, curves, basal=None, tips=None, title="skeletal curves"):
    """The frame with one curve per arm, basal point and tips. curves [arms, N, 2]."""
    panel_image(ax, gray, title)
    for a, c in enumerate(curves):
        ax.plot(c[:, 0], c[:, 1], color=arm_colour(a), lw=1.5, label=f"arm #{a + 1}")
    if basal is not None:
        panel_points(ax, basal, "+", "red", "basal point s(t)")
    if tips is not None:
        panel_points(ax, tips, "o", "yellow", "tips d(t)")
    ax.set(xlim=(0, gray.shape[1] - 1), ylim=(gray.shape[0] - 1, 0))


def panel_map(ax, values, times, tlabel, label, title, cmap="viridis", ylabel="point index i (basal -> tip)",
              bounds=None, flagged=None):
    """Colour map of values [frames, N] over time (x axis) and point index (y axis); ``flagged``
    [frames] (or [frames, arms], the arms stacked at ``bounds``) hatched (:func:`mark_flagged`)."""
    values = np.asarray(values, float)
    extent = (times[0], times[-1] if len(times) > 1 else times[0] + 1, values.shape[1] - 0.5, -0.5)
    lo, hi = np.nanpercentile(values, [1, 99]) if np.isfinite(values).any() else (0, 1)
    im = ax.imshow(values.T, aspect="auto", cmap=cmap, extent=extent, vmin=lo, vmax=hi,
                   interpolation="nearest")
    for b in bounds or []:
        ax.axhline(b - 0.5, color="white", lw=0.8)
    ax.set(xlabel=tlabel, ylabel=ylabel, title=title)
    ax.figure.colorbar(im, ax=ax, label=label, fraction=0.046, pad=0.02)
    if flagged is not None:
        edges = np.linspace(extent[0], extent[1], len(values) + 1)
        rows = [0, *(bounds or []), values.shape[1]]
        arms = np.asarray(flagged).reshape(len(values), -1).shape[1]
        bands = [(rows[a] - 0.5, rows[a + 1] - 0.5) for a in range(arms)] if arms == len(rows) - 1 else None
        handle = mark_flagged(ax, edges, flagged, bands)
        if handle is not None:
            ax.legend(handles=[handle], fontsize=6, loc="lower right", framealpha=0.9)
    return im


def panel_snapshots(ax, frames, results, scale=2, title="snapshots", margin=20):
    """Frames with their skeletons drawn (sss.plots.preview.draw_skeleton), side by side, cropped to
    the region the skeletons cover (plus ``margin`` px)."""
    import cv2

    from .preview import draw_skeleton

    xy = np.concatenate([r.points.reshape(-1, 2) for r in results] + [r.basal[None] for r in results])
    xy = xy[np.isfinite(xy).all(axis=1)]
    h, w = frames[0].shape
    x0, y0 = (np.clip(xy.min(axis=0) - margin, 0, None).astype(int) if len(xy) else (0, 0))
    x1, y1 = (np.minimum(xy.max(axis=0) + margin, (w - 1, h - 1)).astype(int) + 1 if len(xy) else (w, h))
    tiles = [draw_skeleton(g, r, scale)[y0 * scale:y1 * scale, x0 * scale:x1 * scale]
             for g, r in zip(frames, results)]
    h = max(t.shape[0] for t in tiles)
    gap = np.full((h, 4, 3), 255, np.uint8)
    strip = np.hstack(sum([[np.pad(t, ((0, h - t.shape[0]), (0, 0), (0, 0))), gap] for t in tiles], [])[:-1])
    ax.imshow(cv2.cvtColor(strip, cv2.COLOR_BGR2RGB))
    ax.set(title=title, xticks=[], yticks=[])


def panel_curve_overlay(ax, points, times, tlabel, shape=None, title="skeletons over time"):
    """Every curve of points [frames, N, 2] drawn in one panel, coloured by time; on the frame of
    ``shape`` (H, W), or on the part of it the curves cover when that is under half of it (a small
    animal in a large dish)."""
    cmap = plt.get_cmap("viridis")
    span = (times[-1] - times[0]) or 1
    for c, t in zip(points, times):
        if np.isfinite(c).all():
            ax.plot(c[:, 0], c[:, 1], color=cmap((t - times[0]) / span), lw=0.6, alpha=0.8)
    ax.set(xlabel="x (px)", ylabel="y (px)", title=title, aspect="equal")
    if shape is not None:
        lo, hi = np.zeros(2), np.array([shape[1] - 1, shape[0] - 1], float)
        drawn = points[np.isfinite(points).all(axis=(1, 2))]
        if len(drawn) and (np.ptp(drawn, axis=(0, 1)) < 0.5 * hi).all():
            pad = 0.15 * np.ptp(drawn, axis=(0, 1)).max() + 5
            lo, hi = np.maximum(lo, drawn.min(axis=(0, 1)) - pad), np.minimum(hi, drawn.max(axis=(0, 1)) + pad)
        ax.set(xlim=(lo[0], hi[0]), ylim=(hi[1], lo[1]))
    else:
        ax.invert_yaxis()
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(times[0], times[-1]))
    ax.figure.colorbar(sm, ax=ax, label=tlabel, fraction=0.046, pad=0.02)


def panel_correlation(ax, matrix, labels, title, block=1, highlight=(), label="Pearson r"):
    """Correlation matrix with arm blocks of size ``block`` and dotted boxes around the
    ``highlight`` block pairs (0-based arm indices)."""
    n = len(matrix)
    im = ax.imshow(matrix, cmap="RdBu_r", vmin=-1, vmax=1, interpolation="nearest")
    ticks = np.arange(len(labels)) * block + (block - 1) / 2
    ax.set(xticks=ticks, yticks=ticks, xticklabels=labels, yticklabels=labels, title=title)
    if block > 1:
        for b in range(block, n, block):
            ax.axhline(b - 0.5, color="k", lw=0.5)
            ax.axvline(b - 0.5, color="k", lw=0.5)
    for i, j in highlight:
        for r, c in ((i, j), (j, i)):
            ax.add_patch(plt.Rectangle((c * block - 0.5, r * block - 0.5), block, block, fill=False,
                                       ls=":", lw=1.8, ec="k"))
    ax.figure.colorbar(im, ax=ax, label=label, fraction=0.046, pad=0.03)


def panel_leading(ax, times, lead, tlabel, arms, truth=None):
    """Leading arm (1-based; 0: not moving) over time, with the generator's truth if given."""
    moving = lead > 0
    ax.plot(times[moving], lead[moving], "o", ms=2, color="C0", label="this run")
    if truth is not None:
        ax.step(truth[0], truth[1], where="post", color="k", lw=1, ls="--", label="ground truth")
    ax.set(yticks=range(1, arms + 1), yticklabels=[f"#{a}" for a in range(1, arms + 1)], ylim=(0.5, arms + 0.5),
           xlabel=tlabel, ylabel="leading arm", title="leading arm over time")
    ax.legend(loc="best", fontsize=7)


def panel_lines(ax, times, values, tlabel, ylabel, title, labels=None, offset=0.0, flagged=None, **kw):
    """Time series values [T, k] (one line per column, each its own colour; stacked by ``offset``
    per column); ``flagged`` [T] hatched (:func:`mark_flagged`)."""
    values = np.asarray(values, float).reshape(len(times), -1)
    for j in range(values.shape[1]):
        style = category_style(j)
        line = dict(color=style["color"], ls=style["ls"]) if "color" not in kw else {}
        ax.plot(times, values[:, j] + j * offset, lw=0.8, label=None if labels is None else labels[j], **line, **kw)
    ax.set(xlabel=tlabel, ylabel=ylabel, title=title)
    handle = None if flagged is None else mark_flagged(ax, cell_edges(times), flagged)
    handles = [h for h in ax.get_legend_handles_labels()[0]] if labels is not None and len(labels) <= 12 else []
    if handle is not None:
        handles.append(handle)
    if handles:
        ax.legend(handles=handles, fontsize=6, ncol=min(len(handles), 5), loc="upper right")


def panel_quality(ax, frames_df, fps):
    """Per-frame quality: curve length (px) of each arm, flagged frames marked, solve time."""
    for a, rows in frames_df.groupby("arm"):
        t = rows["frame"].to_numpy() / fps if fps else rows["frame"].to_numpy()
        ax.plot(t, rows["length_px"], lw=0.8, color=arm_colour(a - 1), label=f"arm #{a} length")
        bad = rows["status"] != "ok"
        ax.plot(t[bad], rows["length_px"][bad], "x", color=FLAG_COLOUR, ms=4,
                label=f"flagged ({int((frames_df['status'] != 'ok').sum())} frame/arms)"
                if a == frames_df["arm"].min() else None)
    ax.set(xlabel="time (s)" if fps else "time (frames)", ylabel="curve length (px)",
           title=f"quality: {(frames_df['status'] == 'ok').mean():.1%} of frame-arms ok, "
                 f"{frames_df['ms'].mean():.1f} ms/frame")
    ax.legend(fontsize=7, loc="best")


def panel_memory_function(ax, memory):
    """MI_n against delay n for each N_select (mean over trials), sensors dotted (Fig. 4A left)."""
    memory = memory.astype({"n_select": str})
    sizes = [s for s in memory["n_select"].unique() if s != "sensors"]
    cmap = plt.get_cmap("viridis")
    for k, s in enumerate(sizes):
        m = memory[memory["n_select"] == s].groupby("delay")["mi_bits"].mean()
        ax.plot(m.index, m.to_numpy(), color=cmap(k / max(len(sizes) - 1, 1)), lw=1, label=s)
    sens = memory[memory["n_select"] == "sensors"]
    if len(sens):
        m = sens.groupby("delay")["mi_bits"].mean()
        ax.plot(m.index, m.to_numpy(), "k:", lw=1.5, label="sensors")
    ax.set(xlabel="delay n (input steps)", ylabel="MI$_n$ (bits)", title="memory function", ylim=(0, 1.02))
    ax.legend(title="N$_{select}$", fontsize=6, ncol=2)


#: the spread over the random subsets that :func:`panel_nmse` draws (its caption says so)
QUANTILES = (0.10, 0.90)


def _spread(ax, df, column, label, spread="std", **kw):
    """Mean over the trials of ``column`` against N_select (log x), sensors as a dotted line.

    ``spread``: "std" error bars (mean +- one standard deviation, for a linear y axis) or
    "quantile": a band from the 10th to the 90th percentile over the trials (stays positive
    on a log y axis when the values are)."""
    df = df.astype({"n_select": str})
    skel = df[df["n_select"] != "sensors"].astype({"n_select": int})
    g = skel.groupby("n_select")[column]
    stats = g.agg(["mean", "std"]).sort_index()
    if spread == "quantile":
        lo, hi = (g.quantile(q).sort_index() for q in QUANTILES)
        ax.fill_between(stats.index, lo, hi, color=kw.get("color"), alpha=0.2, lw=0,
                        label=f"{label}: {QUANTILES[0]:.0%}-{QUANTILES[1]:.0%} of the subsets")
        ax.plot(stats.index, stats["mean"], marker="o", ms=3, label=f"{label}: mean", **kw)
    else:
        ax.errorbar(stats.index, stats["mean"], yerr=stats["std"].fillna(0), capsize=3, marker="o", ms=3,
                    label=label, **kw)
    sens = df.loc[df["n_select"] == "sensors", column]
    if len(sens):
        ax.axhline(sens.mean(), ls=":", color=kw.get("color", "k"), label=f"{label}: sensors")
    ax.set_xscale("log")


def panel_capacity(ax, capacity):
    """Capacity sum_n MI_n against N_select, error bars: std over trials; sensors dotted (Fig. 4A right)."""
    _spread(ax, capacity, "capacity", "raw", color="C0")
    _spread(ax, capacity, "capacity_corrected", "bias-corrected", color="C1")
    ax.set(xlabel="N$_{select}$ (nodes)", ylabel="capacity $\\sum_n$ MI$_n$ (bits)", title="memory capacity")
    ax.legend(fontsize=7)


def panel_nmse(ax, nmse):
    """Summed NMSE of the sensors against N_select (log-log): the mean over the random subsets
    (markers) and the 10th-90th percentile band over them (:data:`QUANTILES`); the sensors'
    own signals dotted (Fig. 4B right)."""
    summed = nmse.groupby(["n_select", "trial"], as_index=False)["nmse"].sum()
    _spread(ax, summed, "nmse", "sum of NMSE", spread="quantile", color="C3")
    ax.set(xlabel="N$_{select}$ (nodes)", ylabel="$\\sum_i$ NMSE$(y_i, z_i)$", title="reconstruction error")
    ax.set_yscale("log")
    ax.legend(fontsize=7)


def panel_reconstruction(ax, rec, n_steps=60):
    """Each sensor (dotted) and its ridge reconstruction (red), stacked (Fig. 4B left)."""
    for j, rows in rec.groupby("sensor"):
        rows = rows.iloc[:n_steps]
        z = rows["actual"].to_numpy()
        mu, sd = z.mean(), z.std() or 1
        ax.plot(rows["step"], (z - mu) / sd / 3 + j, "k:", lw=0.8)
        ax.plot(rows["step"], (rows["predicted"] - mu) / sd / 3 + j, color="red", lw=0.8)
    n = int(rec["n_select"].iloc[0]) if len(rec) else 0
    ax.set(xlabel="step t' (input steps, evaluation part)", ylabel="sensor (standardised, offset)",
           yticks=range(rec["sensor"].nunique()), title=f"sensor reconstruction from N$_{{select}}$ = {n}")


def panel_3d(ax, curves, truth=None, labels=None):
    """3D curves [k, N, 3] (front px) at a few instants; truth dashed. z (row) points down."""
    for i, c in enumerate(curves):
        colour = plt.get_cmap("viridis")(i / max(len(curves) - 1, 1))
        ax.plot(c[:, 0], c[:, 1], c[:, 2], color=colour, lw=1.5, label=None if labels is None else labels[i])
        if truth is not None:
            ax.plot(truth[i][:, 0], truth[i][:, 1], truth[i][:, 2], color=colour, ls="--", lw=0.8)
    ax.set(xlabel="x (px)", ylabel="y (px)", title="3D skeletons (dashed: truth)")
    ax.set_zlabel("z (px, down)", labelpad=8)
    ax.set_box_aspect(None, zoom=0.82)   # keeps the z label inside the panel (the next panel's y label)
    ax.invert_zaxis()
    if labels is not None:
        ax.legend(fontsize=6)
