"""The paper's figures, one function per figure (:data:`FIGURES`), assembled from the panels of
:mod:`sss.plots.panels` on the grid of :mod:`sss.plots.layout`.

Figure functions take the input files of the workflow's ``figure`` rule (a dict of paths), its
params and the case name, and return a Figure; :func:`save` writes it in every format.
Coordinates are pixels (x right, y down), time in seconds when the video has a frame rate, else in
frames. Flagged frames are blank and hatched in kymographs and time series (legend: how many).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from .data import (  # noqa: F401
    _load,
    _results_at,
    _video,
    curvature,
    read_frames,
    snapshot_rows,
    tangent_angle,
    time_axis,
)
from .layout import finish, new_figure, plt, save  # noqa: F401
from .palette import ARM_COLOURS  # noqa: F401
from .panels import (  # noqa: F401
    panel_3d,
    panel_capacity,
    panel_correlation,
    panel_curve_overlay,
    panel_curves,
    panel_image,
    panel_leading,
    panel_lines,
    panel_map,
    panel_memory_function,
    panel_nmse,
    panel_points,
    panel_quality,
    panel_reconstruction,
    panel_snapshots,
)


def _snapshot_title(t, rows, tl):
    return f"snapshots at {', '.join(f'{v:.1f}' for v in t[rows])} {tl.split('(')[1][:-1]}"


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
    fig, grid = new_figure(13, [3.8, 3.8], 3)
    axes = np.array([[fig.add_subplot(grid[r, c]) for c in range(3)] for r in range(2)])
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
    return finish(fig, grid, f"{case}: the algorithm on frame {first}")


def fig2a(inputs, params, case):
    """Fig. 2A: x and y of every skeleton point over time (colour maps) plus snapshots."""
    sk = _load(inputs)
    pts = np.where(sk["ok"][:, :1, None, None], sk["points"][:, :1], np.nan)[:, 0]
    flagged = ~sk["ok"][:, 0]
    t, tl = time_axis(len(pts), float(sk["fps"]))
    rows = snapshot_rows(len(pts), params["snapshots"])
    used = sk["params"]  # a video case's skeleton is in ROI coordinates
    frames = read_frames(_video(inputs), sk["frame"][rows], used.get("roi"), used.get("channel", "gray"))
    fig, grid = new_figure(13, [3.8, 3.8], 3)
    panel_map(fig.add_subplot(grid[0, 0]), pts[..., 0], t, tl, "x (px)", "x coordinate of each point",
              flagged=flagged)
    panel_map(fig.add_subplot(grid[0, 1]), pts[..., 1], t, tl, "y (px)", "y coordinate of each point",
              flagged=flagged)
    panel_curve_overlay(fig.add_subplot(grid[0, 2]), pts[::2], t[::2], tl, next(iter(frames.values())).shape)
    panel_snapshots(fig.add_subplot(grid[1, :]), [frames[int(f)] for f in sk["frame"][rows]],
                    _results_at(sk, rows), title=_snapshot_title(t, rows, tl))
    return finish(fig, grid, f"{case}: spine dynamics")


def fig2b(inputs, params, case):
    """Fig. 2B: relative coordinates per arm, speed correlations between arms, leading arm."""
    sk = _load(inputs)
    pts = np.where(sk["ok"][:, :, None, None], sk["points"], np.nan)
    rel = pts - sk["basal"][:, None, None, :]
    arms = pts.shape[1]
    t, tl = time_axis(len(pts), float(sk["fps"]))
    fig, grid = new_figure(3.2 * arms, [3.4, 3.4, 3.6], arms)
    for a in range(arms):
        for r, (c, name) in enumerate(((0, "x"), (1, "y"))):
            ax = fig.add_subplot(grid[r, a])
            panel_map(ax, rel[:, a, :, c], t, tl, f"{name} - s$_{name}$ (px)", f"arm #{a + 1}: {name} relative",
                      cmap="coolwarm", ylabel="point index i" if a == 0 else "", flagged=~sk["ok"][:, a])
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
    return finish(fig, grid, f"{case}: relative coordinates, speed correlations, leading arm")


def body(inputs, params, case):
    """A single-arm body: snapshots with skeletons, length, tip position, curvature kymograph."""
    sk = _load(inputs)
    fr = pd.read_csv(inputs["frames"])
    pts = np.where(sk["ok"][:, :1, None, None], sk["points"][:, :1], np.nan)[:, 0]
    flagged = ~sk["ok"][:, 0]
    t, tl = time_axis(len(pts), float(sk["fps"]))
    rows = snapshot_rows(len(pts), params["snapshots"])
    frames = read_frames(_video(inputs), sk["frame"][rows])
    fig, grid = new_figure(13, [3.0, 2.6, 2.6], 2)
    panel_snapshots(fig.add_subplot(grid[0, :]), [frames[int(f)] for f in sk["frame"][rows]],
                    _results_at(sk, rows), title="snapshots with skeletons")
    ax = fig.add_subplot(grid[1, 0])
    panel_lines(ax, t, np.where(fr["status"] == "ok", fr["length_px"], np.nan)[: len(t)], tl, "length (px)",
                "body length (ok frames)", flagged=flagged)
    tips = np.where(sk["ok"][:, :1], sk["tips"][:, 0], np.nan)
    panel_lines(fig.add_subplot(grid[1, 1]), t, tips - np.nanmean(tips, axis=0), tl, "tip - mean tip (px)",
                "tip position", labels=["x", "y"], flagged=flagged)
    stride = max(pts.shape[1] // 50, 1)
    panel_map(fig.add_subplot(grid[2, :]), curvature(pts[:, ::stride]), t, tl, "curvature (1/px)",
              "curvature kymograph", cmap="RdBu_r", ylabel=f"point index i / {stride}", flagged=flagged)
    return finish(fig, grid, f"{case}: body dynamics")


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
    fig, grid = new_figure(11, [3.0, 1.2, 3.0])
    axes = [fig.add_subplot(grid[0])]
    axes += [fig.add_subplot(grid[k], sharex=axes[0]) for k in (1, 2)]
    if sensors.shape[1]:
        panel_lines(axes[0], ts, sensors[keep], tl, "sensor (V)", "10 bend sensors x$_{sensor}$(t)",
                    labels=[f"#{j + 1}" for j in range(sensors.shape[1])])
    axes[1].step(ts, u[keep], where="post", color="k")
    axes[1].set(ylabel="u(t)", yticks=[0, 1], title=f"binary input u(t), switching every {tau} frames")
    panel_map(axes[2], angle, t, tl, "tangent angle (deg)", "tangent angle along the arm", cmap="twilight_shifted",
              ylabel="position i (basal -> tip)", flagged=~sk["ok"][:n, 0])
    for ax in axes[:2]:
        ax.tick_params(labelbottom=False)
        ax.set_xlabel("")
    return finish(fig, grid, f"{case}: skeletal dynamics, sensors and input (first {steps} steps)")


def fig4a(inputs, params, case):
    """Fig. 4A: memory function MI_n per N_select and capacity against N_select (error bars: one
    standard deviation over the random subsets)."""
    fig, grid = new_figure(11, [3.8], 2)
    panel_memory_function(fig.add_subplot(grid[0, 0]), pd.read_csv(inputs["memory"], dtype={"n_select": str}))
    panel_capacity(fig.add_subplot(grid[0, 1]), pd.read_csv(inputs["capacity"], dtype={"n_select": str}))
    return finish(fig, grid, f"{case}: short-term memory task")


def fig4b(inputs, params, case):
    """Fig. 4B: sensor reconstructions and the summed NMSE against N_select (log-log; markers: the
    mean over the random subsets, band: their 10th-90th percentile)."""
    fig, grid = new_figure(11, [4.3], 2)
    panel_reconstruction(fig.add_subplot(grid[0, 0]), pd.read_csv(inputs["reconstruction"]))
    panel_nmse(fig.add_subplot(grid[0, 1]), pd.read_csv(inputs["nmse"], dtype={"n_select": str}))
    return finish(fig, grid, f"{case}: reconstruction of the bend sensors (ridge regression)")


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
    fig, grid = new_figure(13, [4.0], 3)
    ax = fig.add_subplot(grid[0, 0], projection="3d")
    panel_3d(ax, pts[rows], truth[frame[rows]][:, :: max(truth.shape[1] // 200, 1)],
             labels=[f"{v:.1f} s" if fps else f"frame {f}" for v, f in zip(t[rows], frame[rows])])
    tip = np.where(ok[:, None], pts[:, -1], np.nan)
    ax = fig.add_subplot(grid[0, 1])
    for c in range(3):
        ax.plot(t, truth[frame, -1, c], ls="--", lw=0.6, color=ARM_COLOURS[c])
    panel_lines(ax, t, tip, tl, "tip coordinate (px)", "tip over time (dashed: truth)", labels=["x", "y", "z"],
                flagged=~ok)
    cols = [c for c in ("mean_error_px", "curve_distance_px") if c in err]
    panel_lines(fig.add_subplot(grid[0, 2]), t, err[cols].to_numpy(), tl, "3D error (px)",
                f"error against truth (mean {err['mean_error_px'].mean():.2f} px)",
                labels=["point to point", "to the truth curve"][: len(cols)], flagged=~ok)
    return finish(fig, grid, f"{case}: 3D skeleton from front and side views")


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
    flagged = ~sk["ok"]
    fig, grid = new_figure(13, [3.6, 3.6], 2)
    axes = np.array([[fig.add_subplot(grid[r, c]) for c in range(2)] for r in range(2)])
    panel_map(axes[0, 0], flat[..., 0], t, tl, "x (px)", "x coordinate of each point", bounds=bounds,
              ylabel=f"point index i / {step}" + (" (arms stacked)" if arms > 1 else ""), flagged=flagged)
    panel_map(axes[0, 1], flat[..., 1], t, tl, "y (px)", "y coordinate of each point", bounds=bounds,
              ylabel=f"point index i / {step}", flagged=flagged)
    kappa = curvature(pts[:, :, :: max(n // 50, 1)]).reshape(len(pts), -1)   # ~50 points per arm
    panel_map(axes[1, 0], kappa, t, tl, "curvature (1/px)", "curvature kymograph", cmap="RdBu_r",
              ylabel=f"point index i / {max(n // 50, 1)}", bounds=[a * kappa.shape[1] // arms for a in range(1, arms)],
              flagged=flagged)
    panel_quality(axes[1, 1], fr, float(sk["fps"]))
    return finish(fig, grid, f"{case}: skeleton overview ({len(pts)} frames, {arms} arm(s), N = {n})")


FIGURES = {"fig1": fig1, "fig2a": fig2a, "fig2b": fig2b, "body": body, "fig3": fig3, "fig4a": fig4a,
           "fig4b": fig4b, "3d": fig_3d, "generic": generic}

__all__ = ["FIGURES", "save", "tangent_angle", "curvature"] + [k for k in dir() if k.startswith("panel_")]
