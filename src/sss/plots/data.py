"""What the figures compute from a skeleton before drawing: tangent angle and curvature, the time
axis, snapshot rows, frames of the video, and the flagged stretches of a per-frame flag."""
from __future__ import annotations

import numpy as np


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


def stretches(flagged):
    """[(first, last + 1)] of the runs of True in ``flagged`` [T]."""
    f = np.r_[False, np.asarray(flagged, bool), False].astype(np.int8)
    d = np.diff(f)
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1)))


def cell_edges(times):
    """Edges [T + 1] of the time cells of samples ``times`` [T] (midway between samples)."""
    t = np.asarray(times, float)
    if len(t) < 2:
        return np.array([t[0] - 0.5, t[0] + 0.5]) if len(t) else np.array([0.0, 1.0])
    mid = 0.5 * (t[1:] + t[:-1])
    return np.r_[t[0] - (mid[0] - t[0]), mid, t[-1] + (t[-1] - mid[-1])]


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


def _results_at(sk, rows):
    from .overlay import frame_result

    return [frame_result(sk, k) for k in rows]
