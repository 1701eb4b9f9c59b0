"""The paper's figures, one function per panel (data + a matplotlib Axes), assembled per figure.

Panel functions (``panel_*``) take arrays and an Axes and draw one panel with labelled axes and
units. Figure functions (:data:`FIGURES`) take the input files of the workflow's ``figure`` rule
(a dict of paths), its params and the case name, and return a Figure; :func:`save` writes it in
every format. Coordinates are pixels (x right, y down), time in seconds when the video has a frame
rate, else in frames.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

ARM_COLOURS = plt.get_cmap("tab10").colors


# -- small helpers --------------------------------------------------------------------------------

def tangent_angle(points):
    """Unwrapped tangent angle (rad) along each curve, points [..., N, 2] -> [..., N - 1]."""
    d = np.diff(np.asarray(points, float), axis=-2)
    return np.unwrap(np.arctan2(d[..., 1], d[..., 0]), axis=-1)


def curvature(points, smooth=1.5):
    """Signed curvature (1/px) along each curve, points [..., N, 2] -> [..., N - 2].

    The tangent angle is smoothed along the curve by a Gaussian of ``smooth`` samples first.
    """
    from scipy.ndimage import gaussian_filter1d

    d = np.diff(np.asarray(points, float), axis=-2)
    ds = np.linalg.norm(d, axis=-1)
    theta = tangent_angle(points)
    if smooth:
        theta = gaussian_filter1d(theta, smooth, axis=-1, mode="nearest")
    return np.diff(theta, axis=-1) / (0.5 * (ds[..., 1:] + ds[..., :-1]) + 1e-12)


def time_axis(n, fps, start=0):
    """(times [n], label) in seconds when fps > 0, else in frames."""
    t = np.arange(start, start + n, dtype=float)
    return (t / fps, "time (s)") if fps and fps > 0 else (t, "time (frames)")


def snapshot_rows(n_rows, count):
    """``count`` row indices evenly spread over ``n_rows`` frames."""
    return np.unique(np.linspace(0, n_rows - 1, min(count, n_rows)).astype(int))


def read_frames(video, indices, roi=None, channel="gray"):
    """{index: gray frame} for the wanted frame indices (one pass over the video)."""
    from ..io.video import open_frames

    wanted, out = set(int(i) for i in indices), {}
    stop = max(wanted) + 1
    for index, gray in open_frames(video, roi, (min(wanted), stop), channel):
        if index in wanted:
            out[index] = gray
    return out


def _load(inputs, key="skeleton"):
    from ..io.skeleton_file import load_skeleton

    return load_skeleton(inputs[key])


def _video(inputs):
    from ..io.skeleton_file import source_video

    return source_video(inputs["source"])


def save(fig, paths):
    """Write ``fig`` to every path (format from the suffix; PNG at 150 dpi) and close it."""
    for p in paths:
        Path(p).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(p, dpi=150, bbox_inches="tight")
    plt.close(fig)


# -- panels ---------------------------------------------------------------------------------------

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
        ax.plot(c[:, 0], c[:, 1], color=ARM_COLOURS[a % 10], lw=1.5, label=f"arm #{a + 1}")
    if basal is not None:
        panel_points(ax, basal, "+", "red", "basal point s(t)")
    if tips is not None:
        panel_points(ax, tips, "o", "yellow", "tips d(t)")
    ax.set(xlim=(0, gray.shape[1] - 1), ylim=(gray.shape[0] - 1, 0))


def panel_map(ax, values, times, tlabel, label, title, cmap="viridis", ylabel="point index i (basal -> tip)",
              bounds=None):
    """Colour map of values [frames, N] over time (x axis) and point index (y axis)."""
    values = np.asarray(values, float)
    extent = (times[0], times[-1] if len(times) > 1 else times[0] + 1, values.shape[1] - 0.5, -0.5)
    lo, hi = np.nanpercentile(values, [1, 99]) if np.isfinite(values).any() else (0, 1)
    im = ax.imshow(values.T, aspect="auto", cmap=cmap, extent=extent, vmin=lo, vmax=hi,
                   interpolation="nearest")
    for b in bounds or []:
        ax.axhline(b - 0.5, color="white", lw=0.8)
    ax.set(xlabel=tlabel, ylabel=ylabel, title=title)
    ax.figure.colorbar(im, ax=ax, label=label, fraction=0.046, pad=0.02)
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
    """Every curve of points [frames, N, 2] drawn in one panel, coloured by time."""
    cmap = plt.get_cmap("viridis")
    span = (times[-1] - times[0]) or 1
    for c, t in zip(points, times):
        if np.isfinite(c).all():
            ax.plot(c[:, 0], c[:, 1], color=cmap((t - times[0]) / span), lw=0.6, alpha=0.8)
    ax.set(xlabel="x (px)", ylabel="y (px)", title=title, aspect="equal")
    if shape is not None:
        ax.set(xlim=(0, shape[1] - 1), ylim=(shape[0] - 1, 0))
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


def panel_lines(ax, times, values, tlabel, ylabel, title, labels=None, offset=0.0, **kw):
    """Time series values [T, k] (one line per column; stacked by ``offset`` per column)."""
    values = np.asarray(values, float).reshape(len(times), -1)
    for j in range(values.shape[1]):
        ax.plot(times, values[:, j] + j * offset, lw=0.8, label=None if labels is None else labels[j], **kw)
    ax.set(xlabel=tlabel, ylabel=ylabel, title=title)
    if labels is not None and len(labels) <= 12:
        ax.legend(fontsize=6, ncol=5, loc="upper right")


def panel_quality(ax, frames_df, fps):
    """Per-frame quality: curve length (px) of each arm, flagged frames marked, solve time."""
    for a, rows in frames_df.groupby("arm"):
        t = rows["frame"].to_numpy() / fps if fps else rows["frame"].to_numpy()
        ax.plot(t, rows["length_px"], lw=0.8, color=ARM_COLOURS[(a - 1) % 10], label=f"arm #{a} length")
        bad = rows["status"] != "ok"
        ax.plot(t[bad], rows["length_px"][bad], "x", color="red", ms=4,
                label="flagged" if a == frames_df["arm"].min() else None)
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


def _errorbars(ax, df, column, label, **kw):
    df = df.astype({"n_select": str})
    skel = df[df["n_select"] != "sensors"].astype({"n_select": int})
    g = skel.groupby("n_select")[column].agg(["mean", "std"]).sort_index()
    ax.errorbar(g.index, g["mean"], yerr=g["std"].fillna(0), capsize=3, marker="o", ms=3, label=label, **kw)
    sens = df.loc[df["n_select"] == "sensors", column]
    if len(sens):
        ax.axhline(sens.mean(), ls=":", color=kw.get("color", "k"), label=f"{label}: sensors")
    ax.set_xscale("log")


def panel_capacity(ax, capacity):
    """Capacity sum_n MI_n against N_select, error bars: std over trials; sensors dotted (Fig. 4A right)."""
    _errorbars(ax, capacity, "capacity", "raw", color="C0")
    _errorbars(ax, capacity, "capacity_corrected", "bias-corrected", color="C1")
    ax.set(xlabel="N$_{select}$ (nodes)", ylabel="capacity $\\sum_n$ MI$_n$ (bits)", title="memory capacity")
    ax.legend(fontsize=7)


def panel_nmse(ax, nmse):
    """Summed NMSE of the sensors against N_select, error bars: std over trials (Fig. 4B right)."""
    summed = nmse.groupby(["n_select", "trial"], as_index=False)["nmse"].sum()
    _errorbars(ax, summed, "nmse", "sum of NMSE", color="C3")
    ax.set(xlabel="N$_{select}$ (nodes)", ylabel="$\\sum_i$ NMSE$(y_i, z_i)$", title="reconstruction error")
    ax.set_yscale("log")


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
    ax.invert_zaxis()
    if labels is not None:
        ax.legend(fontsize=6)


# -- figures --------------------------------------------------------------------------------------

def _results_at(sk, rows):
    from .overlay import frame_result

    return [frame_result(sk, k) for k in rows]


def fig1(inputs, params, case):
    """Fig. 1: the algorithm on the first frame (raw, mask, D with s, F, T with tips, curves)."""
    from ..fields import distance_field, travel_time
    from ..io.skeleton_file import params_from_skeleton
    from ..track import Tracker

    p = params_from_skeleton(inputs["skeleton"])
    first = int(_load(inputs)["frame"][0])
    gray = read_frames(_video(inputs), [first], p.roi, p.channel)[first]
    result = Tracker(p)(gray, first)
    x0, y0, x1, y1 = result.box
    offset = np.array([x0, y0], float)
    D = distance_field(result.mask)
    T = travel_time(result.mask, D, result.basal - offset, p.alpha, p.fmm_order)
    ext = (x0 - 0.5, x1 - 0.5, y1 - 0.5, y0 - 0.5)
    body = result.mask.astype(bool)
    fig, axes = plt.subplots(2, 3, figsize=(13, 8), constrained_layout=True)
    panel_image(axes[0, 0], gray, "(A-i) raw image $I_1$")
    panel_image(axes[0, 1], result.mask, "(A-ii) body mask $\\Omega_1$", extent=ext)
    panel_image(axes[0, 2], np.where(body, D, np.nan), "(A-iii) distance field D, basal point",
                cmap="magma", extent=ext, colorbar="D (px)")
    panel_points(axes[0, 2], result.basal, "+", "cyan", "basal point s")
    panel_image(axes[1, 0], np.where(body, np.exp(p.alpha * D), np.nan),
                f"(B-i) speed F = exp({p.alpha:g} D)", cmap="viridis", extent=ext, colorbar="F (1)", norm="log")
    panel_image(axes[1, 1], np.where(body, T, np.nan), "(B-ii) travel time T, tips", cmap="plasma",
                extent=ext, colorbar="T (px / F)")
    panel_points(axes[1, 1], result.tips, "o", "cyan", "tips d$^n$")
    panel_curves(axes[1, 2], gray, result.points, result.basal, result.tips, "(C) skeletal curves")
    axes[1, 2].legend(fontsize=6, loc="lower right")
    fig.suptitle(f"{case}: the algorithm on frame {first}")
    return fig


def fig2a(inputs, params, case):
    """Fig. 2A: x and y of every skeleton point over time (colour maps) plus snapshots."""
    sk = _load(inputs)
    pts = np.where(sk["ok"][:, :1, None, None], sk["points"][:, :1], np.nan)[:, 0]
    t, tl = time_axis(len(pts), float(sk["fps"]))
    rows = snapshot_rows(len(pts), params["snapshots"])
    used = sk["params"]  # a video case's skeleton is in ROI coordinates
    frames = read_frames(_video(inputs), sk["frame"][rows], used.get("roi"), used.get("channel", "gray"))
    fig = plt.figure(figsize=(13, 8), constrained_layout=True)
    grid = fig.add_gridspec(2, 3)
    panel_map(fig.add_subplot(grid[0, 0]), pts[..., 0], t, tl, "x (px)", "x coordinate of each point")
    panel_map(fig.add_subplot(grid[0, 1]), pts[..., 1], t, tl, "y (px)", "y coordinate of each point")
    panel_curve_overlay(fig.add_subplot(grid[0, 2]), pts[::2], t[::2], tl, next(iter(frames.values())).shape)
    panel_snapshots(fig.add_subplot(grid[1, :]), [frames[int(f)] for f in sk["frame"][rows]],
                    _results_at(sk, rows), title=f"snapshots at {', '.join(f'{v:.1f}' for v in t[rows])} "
                                                 f"{tl.split('(')[1][:-1]}")
    fig.suptitle(f"{case}: spine dynamics")
    return fig


def fig2b(inputs, params, case):
    """Fig. 2B: relative coordinates per arm, speed correlations between arms, leading arm."""
    sk = _load(inputs)
    pts = np.where(sk["ok"][:, :, None, None], sk["points"], np.nan)
    rel = pts - sk["basal"][:, None, None, :]
    arms = pts.shape[1]
    t, tl = time_axis(len(pts), float(sk["fps"]))
    fig = plt.figure(figsize=(3.2 * arms, 11), constrained_layout=True)
    grid = fig.add_gridspec(3, arms)
    for a in range(arms):
        for r, (c, name) in enumerate(((0, "x"), (1, "y"))):
            ax = fig.add_subplot(grid[r, a])
            panel_map(ax, rel[:, a, :, c], t, tl, f"{name} - s$_{name}$ (px)", f"arm #{a + 1}: {name} relative",
                      cmap="coolwarm", ylabel="point index i" if a == 0 else "")
    labels = [f"#{a + 1}" for a in range(arms)]
    pairs = [(0, 2), (1, 3)] if arms >= 4 else []
    pc = np.load(inputs["points"])
    panel_correlation(fig.add_subplot(grid[2, : max(arms // 2, 1)]), pc, labels,
                      "point speed correlation |$\\Delta$r$_i^n$|", block=len(pc) // arms, highlight=pairs)
    ac = pd.read_csv(inputs["arms"], index_col=0).to_numpy()
    panel_correlation(fig.add_subplot(grid[2, max(arms // 2, 1)]), ac, labels, "arm speed correlation",
                      highlight=pairs)
    lead = pd.read_csv(inputs["leading"])
    truth = None
    if "truth" in inputs and (Path(inputs["truth"]).parent / "leading_arm.csv").exists():
        tr = pd.read_csv(Path(inputs["truth"]).parent / "leading_arm.csv")
        truth = (time_axis(len(tr), float(sk["fps"]))[0][tr["frame"] - tr["frame"].iloc[0]]
                 if len(tr) else [], tr.iloc[:, 1].to_numpy())
    tt, _ = time_axis(len(lead), float(sk["fps"]))
    panel_leading(fig.add_subplot(grid[2, max(arms // 2, 1) + 1:]), tt, lead["leading_arm"].to_numpy(), tl,
                  arms, truth)
    fig.suptitle(f"{case}: relative coordinates, speed correlations, leading arm")
    return fig


def body(inputs, params, case):
    """A single-arm body: snapshots with skeletons, length, tip position, curvature kymograph."""
    sk = _load(inputs)
    fr = pd.read_csv(inputs["frames"])
    pts = np.where(sk["ok"][:, :1, None, None], sk["points"][:, :1], np.nan)[:, 0]
    t, tl = time_axis(len(pts), float(sk["fps"]))
    rows = snapshot_rows(len(pts), params["snapshots"])
    frames = read_frames(_video(inputs), sk["frame"][rows])
    fig = plt.figure(figsize=(13, 9), constrained_layout=True)
    grid = fig.add_gridspec(3, 2)
    panel_snapshots(fig.add_subplot(grid[0, :]), [frames[int(f)] for f in sk["frame"][rows]],
                    _results_at(sk, rows), title="snapshots with skeletons")
    ax = fig.add_subplot(grid[1, 0])
    panel_lines(ax, t, np.where(fr["status"] == "ok", fr["length_px"], np.nan)[: len(t)], tl, "length (px)",
                "body length (ok frames)")
    tips = np.where(sk["ok"][:, :1], sk["tips"][:, 0], np.nan)
    panel_lines(fig.add_subplot(grid[1, 1]), t, tips - np.nanmean(tips, axis=0), tl, "tip - mean tip (px)",
                "tip position", labels=["x", "y"])
    stride = max(pts.shape[1] // 50, 1)
    panel_map(fig.add_subplot(grid[2, :]), curvature(pts[:, ::stride]), t, tl, "curvature (1/px)",
              "curvature kymograph", cmap="RdBu_r", ylabel=f"point index i / {stride}")
    fig.suptitle(f"{case}: body dynamics")
    return fig


def fig3(inputs, params, case, steps=60):
    """Fig. 3: tangent angle along the arm over time, the 10 sensors and the input u (first steps)."""
    sk = _load(inputs)
    with np.load(inputs["features"]) as d:
        u, sensors, f_rows = d["u"], d["sensors"], d["frame"]
    tau = params["memory"]["tau_state"]
    n = min(len(sk["points"]), steps * tau)
    angle = np.degrees(tangent_angle(sk["points"][:n, 0]))
    t, tl = time_axis(n, float(sk["fps"]))
    fps = float(sk["fps"]) or 1.0
    keep = f_rows < n
    ts = f_rows[keep] / fps
    data = Path(inputs["source"]).parent
    if Path(inputs["source"]).name == "meta.json" and (data / "sensors.csv").exists():  # full frame rate
        full_s = pd.read_csv(data / "sensors.csv").iloc[:n]
        full_u = pd.read_csv(data / "input.csv").iloc[:n]
        f_rows, sensors, u = full_s["frame"].to_numpy(), full_s.iloc[:, 1:].to_numpy(), full_u["u"].to_numpy()
        keep, ts = np.ones(len(f_rows), bool), full_s["frame"].to_numpy() / fps
    fig, axes = plt.subplots(3, 1, figsize=(11, 9), sharex=True, constrained_layout=True,
                             gridspec_kw=dict(height_ratios=[1.2, 0.5, 1.2]))
    if sensors.shape[1]:
        panel_lines(axes[0], ts, sensors[keep], tl, "sensor (V)", "10 bend sensors x$_{sensor}$(t)",
                    labels=[f"#{j + 1}" for j in range(sensors.shape[1])])
    axes[1].step(ts, u[keep], where="post", color="k")
    axes[1].set(ylabel="u(t)", yticks=[0, 1], title=f"binary input u(t), switching every {tau} frames")
    panel_map(axes[2], angle, t, tl, "tangent angle (deg)", "tangent angle along the arm", cmap="twilight_shifted",
              ylabel="position i (basal -> tip)")
    fig.suptitle(f"{case}: skeletal dynamics, sensors and input (first {steps} steps)")
    return fig


def fig4a(inputs, params, case):
    """Fig. 4A: memory function MI_n per N_select and capacity against N_select."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
    panel_memory_function(axes[0], pd.read_csv(inputs["memory"], dtype={"n_select": str}))
    panel_capacity(axes[1], pd.read_csv(inputs["capacity"], dtype={"n_select": str}))
    fig.suptitle(f"{case}: short-term memory task")
    return fig


def fig4b(inputs, params, case):
    """Fig. 4B: sensor reconstructions and the summed NMSE against N_select."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.8), constrained_layout=True)
    panel_reconstruction(axes[0], pd.read_csv(inputs["reconstruction"]))
    panel_nmse(axes[1], pd.read_csv(inputs["nmse"], dtype={"n_select": str}))
    fig.suptitle(f"{case}: reconstruction of the bend sensors (ridge regression)")
    return fig


def fig_3d(inputs, params, case):
    """Two-camera arm: 3D skeletons at a few instants, tip coordinates over time, error per frame."""
    with np.load(inputs["stereo"]) as d:
        pts, ok, frame, fps = d["points"], d["ok"], d["frame"], float(d["fps"])
    with np.load(inputs["truth"]) as d:
        truth = d["points"]
    err = pd.read_csv(inputs["error"])
    good = np.flatnonzero(ok)
    rows = good[snapshot_rows(len(good), params["snapshots"])] if len(good) else []
    t, tl = time_axis(len(pts), fps)
    fig = plt.figure(figsize=(13, 4.5), constrained_layout=True)
    ax = fig.add_subplot(1, 3, 1, projection="3d")
    panel_3d(ax, pts[rows], truth[frame[rows]][:, :: max(truth.shape[1] // 200, 1)],
             labels=[f"{v:.1f} s" if fps else f"frame {f}" for v, f in zip(t[rows], frame[rows])])
    tip = np.where(ok[:, None], pts[:, -1], np.nan)
    panel_lines(fig.add_subplot(1, 3, 2), t, tip, tl, "tip coordinate (px)", "tip over time (dashed: truth)",
                labels=["x", "y", "z"])
    ax = fig.axes[-1]
    ax.set_prop_cycle(None)
    for c in range(3):
        ax.plot(t, truth[frame, -1, c], ls="--", lw=0.6)
    cols = [c for c in ("mean_error_px", "curve_distance_px") if c in err]
    panel_lines(fig.add_subplot(1, 3, 3), t, err[cols].to_numpy(), tl, "3D error (px)",
                f"error against truth (mean {err['mean_error_px'].mean():.2f} px)",
                labels=["point to point", "to the truth curve"][: len(cols)])
    fig.suptitle(f"{case}: 3D skeleton from front and side views")
    return fig


def generic(inputs, params, case):
    """Any video: x and y of every point over time, curvature kymograph, quality per frame."""
    sk = _load(inputs)
    fr = pd.read_csv(inputs["frames"])
    pts = np.where(sk["ok"][:, :, None, None], sk["points"], np.nan)
    arms, n = pts.shape[1], pts.shape[2]
    t, tl = time_axis(len(pts), float(sk["fps"]))
    step = max(n // 200, 1)
    flat = pts[:, :, ::step].reshape(len(pts), -1, 2)           # arms one after another
    bounds = [a * flat.shape[1] // arms for a in range(1, arms)]
    fig, axes = plt.subplots(2, 2, figsize=(13, 8), constrained_layout=True)
    panel_map(axes[0, 0], flat[..., 0], t, tl, "x (px)", "x coordinate of each point", bounds=bounds,
              ylabel=f"point index i / {step}" + (" (arms stacked)" if arms > 1 else ""))
    panel_map(axes[0, 1], flat[..., 1], t, tl, "y (px)", "y coordinate of each point", bounds=bounds,
              ylabel=f"point index i / {step}")
    kappa = curvature(pts[:, :, :: max(n // 50, 1)]).reshape(len(pts), -1)   # ~50 points per arm
    panel_map(axes[1, 0], kappa, t, tl, "curvature (1/px)", "curvature kymograph", cmap="RdBu_r",
              ylabel=f"point index i / {max(n // 50, 1)}", bounds=[a * kappa.shape[1] // arms for a in range(1, arms)])
    panel_quality(axes[1, 1], fr, float(sk["fps"]))
    fig.suptitle(f"{case}: skeleton overview ({len(pts)} frames, {arms} arm(s), N = {n})")
    return fig


FIGURES = {"fig1": fig1, "fig2a": fig2a, "fig2b": fig2b, "body": body, "fig3": fig3, "fig4a": fig4a,
           "fig4b": fig4b, "3d": fig_3d, "generic": generic}

__all__ = ["FIGURES", "save", "tangent_angle", "curvature"] + [k for k in dir() if k.startswith("panel_")]
