"""From a travel time to a curve: the backtracked path of one end (Algorithm 1, the end refined
onto the body's extreme point) and the smoothed, resampled curve (eq. 5)."""
from __future__ import annotations

import numpy as np

from .. import backtrack as bt
from ..curve import curve_length, moving_average, resample
from ..fields import BOUNDARY_D, travel_time


def travel_time_from(mask, D, source, params):
    """T from ``source`` (box coordinates), or None when no front can start there."""
    try:
        T = travel_time(mask, D, source, params.alpha, params.fmm_order)
    except ValueError:  # the source is not on the body, or scikit-fmm found no front inside it
        return None
    return T if np.isfinite(T).any() else None


def backtracked_path(D, T, start, source, params):
    """(path [n, 2] from ``start`` (a tip) to ``source``, backtracked and end-refined, None),
    or (None, reason) when the descent failed."""
    p = params
    h, w = D.shape
    path, status = bt.descend(T, start[0], start[1], source[0], source[1], p.delta, p.stop_distance,
                              int(4 * (h + w) / p.delta), int(np.ceil(10.0 / p.delta)))
    if status != bt.REACHED and np.hypot(*(path[-1] - source)) > 3 * p.stop_distance:
        return None, "backtrack_stalled" if status == bt.STALLED else "backtrack_step_cap"
    path = np.vstack((path, source))
    if not p.refine_ends:
        return path, None
    refined = bt.refine_end(path, D, p.delta)
    if refined is path and len(path) > 2 * bt._bilinear(D, path[0, 0], path[0, 1]) / p.delta + 4:
        # a long path whose end cap could not be walked: the end is the raw maximum of T, which
        # can sit anywhere on a round cap's rim
        return None, "end_unrefined"
    return refined, None


def smooth_curve(path_from_basal, offset, params):
    """(curve [N, 2] in frame pixels, its length): eq. 5 smoothing, then the cubic curve through
    about one smoothed point per pixel, resampled to ``n_points`` equally spaced points."""
    smoothed = moving_average(path_from_basal, params.smooth, params.smooth_ends)
    step = max(1, int(round(1.0 / params.delta)))
    if step > 1 and len(smoothed) > 2 * step:
        smoothed = np.vstack((smoothed[:-1:step], smoothed[-1:]))
    curve = resample(smoothed, params.n_points) + offset
    return curve, curve_length(curve)


def end_on_axis(path, D, near: float = 0.2, far: float = 0.5):
    """``path`` [n, 2] (from a thick end, e.g. a fish's head, towards the body's middle) with its end
    moved onto the body's axis where the end splits into two lobes (a larva's eyes) and the path ran
    into one of them: the end is then the point between the lobes on the axis.

    The axis is the line through the path's points at ``far`` and ``near`` of its arc length (the
    trunk behind the head); along it from the ``near`` point, the last point inside the body
    (D > BOUNDARY_D). It is a notch between two lobes when, within a body half-width beyond it, there
    is body on both sides of the axis; then the stretch from the path's end to the ``near`` point is
    replaced by the straight run along the axis. Any other end is returned as it is.
    """
    steps = np.hypot(*np.diff(path, axis=0).T)
    arc = np.concatenate(([0.0], np.cumsum(steps)))
    if arc[-1] < 8.0:
        return path
    i_near, i_far = (int(np.searchsorted(arc, f * arc[-1])) for f in (near, far))
    start, axis = path[i_near], path[i_near] - path[i_far]
    if np.hypot(*axis) < 1e-6:
        return path
    axis = axis / np.hypot(*axis)
    half_width = max(float(bt._bilinear(D, start[0], start[1])), 1.0)
    # the run along the axis: start, then steps of 0.5 px (summed one after another) while inside
    n_steps = max(int(np.ceil(4 * arc[-1])) - 1, 0)
    run = np.cumsum(np.vstack((start, np.tile(0.5 * axis, (n_steps, 1)))), axis=0)
    outside = np.flatnonzero(~_inside(D, run[1:]))
    run = run[:1 + (outside[0] if len(outside) else n_steps)]
    if not _lobes_beyond(run[-1], axis, half_width, D):
        return path
    return np.vstack((run[::-1], path[i_near + 1:]))


def bilinear(image: np.ndarray, points: np.ndarray) -> np.ndarray:
    """``image`` at the points [..., 2] (x, y), bilinear (as :func:`sss.backtrack._bilinear`); NaN
    outside the image."""
    h, w = image.shape
    x, y = points[..., 0], points[..., 1]
    within = (x >= 0) & (x < w - 1) & (y >= 0) & (y < h - 1)
    xc, yc = np.clip(x, 0.0, w - 1.000001), np.clip(y, 0.0, h - 1.000001)
    c, r = xc.astype(int), yc.astype(int)
    fx, fy = xc - c, yc - r
    r1, c1 = np.minimum(r + 1, h - 1), np.minimum(c + 1, w - 1)
    value = ((1 - fy) * ((1 - fx) * image[r, c] + fx * image[r, c1])
             + fy * ((1 - fx) * image[r1, c] + fx * image[r1, c1]))
    return np.where(within, value, np.nan)


def _inside(D, points) -> np.ndarray:
    """bool [n]: the points [n, 2] (x, y) lie inside the box and on the body (bilinear D > BOUNDARY_D)."""
    return bilinear(D, points) > BOUNDARY_D


def _lobes_beyond(notch, axis, half_width: float, D) -> bool:
    """Body on both sides of the axis within a half-width ahead of ``notch``: two lobes round a gap."""
    normal = np.array([-axis[1], axis[0]])
    ahead = np.arange(1.0, half_width + 1.0, 1.0)
    across = np.arange(1.0, 2 * half_width + 1.0, 1.0)
    return all(_inside(D, (notch + ahead[:, None, None] * axis + side * across[None, :, None] * normal)
                       .reshape(-1, 2)).any() for side in (-1, 1))
