"""Sensor placement figure (issue 13): capacity against the number of sensors per placement method,
and the chosen positions drawn on a frame of the arm.

Input is the table of :func:`sss.analysis.placement.placement_table` (placement.csv). Coordinates are
pixels (x right, y down); positions are arc-length fractions (0 basal point, 1 tip).
"""
from __future__ import annotations

import numpy as np

from ..analysis.placement import parse_positions
from .layout import finish, new_figure
from .panels import panel_image

#: colour, marker and label of each method
STYLES = {
    "greedy": dict(color="C3", marker="o", label="greedy + swaps"),
    "even": dict(color="C0", marker="s", label="evenly spaced"),
    "random": dict(color="0.45", marker=".", label="random (mean, band: min-max, bars: std)"),
    "sensor_positions": dict(color="C2", marker="D", label="skeleton at the sensor positions"),
    "sensors": dict(color="k", marker="*", label="the bend sensors' own signals"),
}


def points_at(curve, positions):
    """Image points [p, 2] at arc-length fractions ``positions`` [p] along ``curve`` [N, 2] (px)."""
    curve = np.asarray(curve, float)
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(curve, axis=0), axis=1))]
    s /= s[-1] if s[-1] > 0 else 1.0
    return np.stack([np.interp(positions, s, curve[:, j]) for j in range(2)], axis=-1)


def panel_capacity_vs_k(ax, table, column="capacity_corrected", ylabel="capacity $\\sum_n$ MI$_n$ (bits)",
                        title="memory capacity (evaluation part)", std_bars=True):
    """``column`` against k for each method; random: mean, min-max band (and std error bars)."""
    for method in ("greedy", "even"):
        rows = table[table["method"] == method].sort_values("k")
        if len(rows):
            st = STYLES[method]
            ax.plot(rows["k"], rows[column], color=st["color"], marker=st["marker"], ms=4, label=st["label"])
    rnd = table[table["method"] == "random"].groupby("k")[column].agg(["mean", "std", "min", "max"])
    if len(rnd):
        st = STYLES["random"]
        ax.fill_between(rnd.index, rnd["min"], rnd["max"], color=st["color"], alpha=0.2, lw=0)
        ax.errorbar(rnd.index, rnd["mean"], yerr=rnd["std"].fillna(0) if std_bars else None, color=st["color"],
                    marker=st["marker"], capsize=2, label=st["label"])
    for method in ("sensor_positions", "sensors"):
        rows = table[(table["method"] == method) & table[column].notna()]
        if len(rows):
            st = STYLES[method]
            ax.plot(rows["k"], rows[column], ls="none", color=st["color"], marker=st["marker"], ms=9,
                    label=st["label"])
            if method == "sensors":
                ax.axhline(float(rows[column].iloc[0]), color=st["color"], ls=":", lw=0.8)
    ax.set(xlabel="k (sensors placed)", ylabel=ylabel, title=title)
    ax.legend(fontsize=7)


def panel_positions(ax, gray, curve, table, k, sensor_positions=None):
    """The frame with the skeleton and the greedy and evenly spaced positions for k sensors."""
    panel_image(ax, gray, f"k = {k}")
    ax.plot(curve[:, 0], curve[:, 1], color="w", lw=1.0, alpha=0.8)
    if sensor_positions is not None and len(sensor_positions):
        p = points_at(curve, sensor_positions)
        ax.plot(p[:, 0], p[:, 1], ls="none", marker="D", ms=9, mfc="none", mec=STYLES["sensor_positions"]["color"],
                mew=1.2, label="bend sensors")
    for method, style in (("even", dict(ms=8, mfc="none", mew=1.5)), ("greedy", dict(ms=6))):
        rows = table[(table["method"] == method) & (table["k"] == k)]
        if len(rows):
            p = points_at(curve, parse_positions(rows["positions"].iloc[0]))
            ax.plot(p[:, 0], p[:, 1], ls="none", marker=STYLES[method]["marker"],
                    color=STYLES[method]["color"], label=STYLES[method]["label"], **style)
    ax.set(xlim=(0, gray.shape[1] - 1), ylim=(gray.shape[0] - 1, 0))
    ax.legend(fontsize=6, loc="lower left")


def placement_figure(table, gray, curve, case, ks=(3, 5, 10), sensor_positions=None):
    """Capacity (and summed NMSE, where sensors exist) against k; positions on a frame for ``ks``.

    Parameters
    ----------
    table : DataFrame
        placement.csv.
    gray : ndarray [H, W]
        A frame of the video.
    curve : ndarray [N, 2]
        The skeleton in that frame (x, y px, basal to tip).
    sensor_positions : array_like or None
        Arc-length fractions of the actual sensors (drawn as open diamonds).
    """
    has_nmse = table["nmse"].notna().any()
    fig, grid = new_figure(12, [3.6, 4.5], len(ks))
    top = grid[0, :] if not has_nmse else grid[0, : max(1, len(ks) - 1)]
    panel_capacity_vs_k(fig.add_subplot(top), table)
    if has_nmse:
        ax = fig.add_subplot(grid[0, -1])
        panel_capacity_vs_k(ax, table[table["method"] != "sensors"], "nmse", "$\\sum_i$ NMSE$(y_i, z_i)$",
                            "sensor reconstruction error (random: mean, min-max)", std_bars=False)
        ax.set_yscale("log")
        ax.get_legend().remove()
    for j, k in enumerate(ks):
        panel_positions(fig.add_subplot(grid[1, j]), gray, curve, table, k, sensor_positions)
    return finish(fig, grid, f"{case}: where to put k sensors (bias-corrected capacity, held-out evaluation part)")
