"""From the raw backtracked points P to the skeletal curve R: smoothing (eq. 5) and resampling."""
from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline


def moving_average(points: np.ndarray, K: int) -> np.ndarray:
    """Eq. 5: q_i = (1 / (2K + 1)) sum_{j=-K..K} p_clamp(i+j), indices clamped to the ends.

    points : float [n, 2]. Returns float64 [n, 2].
    """
    n = len(points)
    if K <= 0 or n < 2:
        return np.asarray(points, float)
    padded = np.concatenate((np.repeat(points[:1], K, 0), points, np.repeat(points[-1:], K, 0)))
    csum = np.concatenate((np.zeros((1, 2)), np.cumsum(padded, axis=0)))
    return (csum[2 * K + 1:] - csum[: n]) / (2 * K + 1)


def arc_length(points: np.ndarray) -> np.ndarray:
    """Cumulative arc length [n] of a polyline [n, 2]."""
    return np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))))


def resample(points: np.ndarray, n_points: int) -> np.ndarray:
    """Cubic curve through ``points`` [n, 2], sampled at ``n_points`` points equally spaced by arc length.

    The spline is parametrised by the polyline's chord length; its own arc length is then measured
    on a fine grid and inverted, so the output spacing is uniform along the cubic curve itself.
    """
    s = arc_length(points)
    keep = np.concatenate(([True], np.diff(s) > 1e-9))
    points, s = points[keep], s[keep]
    if len(points) < 2:
        return np.full((n_points, 2), np.nan)
    if len(points) < 4:
        dense_s = np.linspace(0, s[-1], n_points)
        return np.column_stack([np.interp(dense_s, s, points[:, k]) for k in range(2)])
    spline = CubicSpline(s, points, bc_type="natural")
    fine = np.linspace(0, s[-1], max(4 * len(points), 2 * n_points))
    fine_xy = spline(fine)
    fine_arc = arc_length(fine_xy)
    targets = np.linspace(0, fine_arc[-1], n_points)
    return spline(np.interp(targets, fine_arc, fine))


def curve_length(points: np.ndarray) -> float:
    """Length of a polyline [n, 2] in pixels."""
    return float(arc_length(points)[-1]) if len(points) > 1 else 0.0
