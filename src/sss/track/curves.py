"""From a travel time to a curve: the backtracked path of one end (Algorithm 1, the end refined
onto the body's extreme point) and the smoothed, resampled curve (eq. 5)."""
from __future__ import annotations

import numpy as np

from .. import backtrack as bt
from ..curve import curve_length, moving_average, resample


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
