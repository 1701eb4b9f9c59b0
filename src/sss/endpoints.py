"""The end points of each skeletal curve, the basal point s(t) and the tips d^n(t): the paper's
epsilon-neighbourhood rules, arm identity, and automatic start."""
from __future__ import annotations

import numba
import numpy as np

from .fields import subpixel_peak


def disc(shape, centre_xy, radius: float) -> np.ndarray:
    """Bool [h, w]: pixels whose centre lies within ``radius`` of ``centre_xy`` (x, y)."""
    h, w = shape
    yy, xx = np.ogrid[:h, :w]
    return (xx - centre_xy[0]) ** 2 + (yy - centre_xy[1]) ** 2 < radius ** 2


def argmax_in(field: np.ndarray, region: np.ndarray):
    """Sub-pixel (x, y) of the maximum of ``field`` over a bool ``region`` (None if empty)."""
    if not region.any():
        return None
    masked = np.where(region, field, -np.inf)
    row, col = np.unravel_index(int(np.argmax(masked)), field.shape)
    return np.array(subpixel_peak(np.where(region, field, np.nan), row, col))


def argmax_in_disc(field: np.ndarray, mask: np.ndarray, centre_xy, radius: float):
    """:func:`argmax_in` over the body pixels within ``radius`` of ``centre_xy``, computed on the
    disc's bounding square only (the search neighbourhood is small next to the body)."""
    h, w = field.shape
    x0, y0 = max(int(np.floor(centre_xy[0] - radius)), 0), max(int(np.floor(centre_xy[1] - radius)), 0)
    x1, y1 = min(int(np.ceil(centre_xy[0] + radius)) + 1, w), min(int(np.ceil(centre_xy[1] + radius)) + 1, h)
    if x1 <= x0 or y1 <= y0:
        return None
    if field.dtype == np.float64 and mask.dtype == np.bool_ and mask.shape == field.shape:
        found, x, y = _argmax_in_disc64(field, mask, float(centre_xy[0]), float(centre_xy[1]), float(radius),
                                        x0, y0, x1, y1)
        return np.array([x, y]) if found else None
    region = mask[y0:y1, x0:x1] & disc((y1 - y0, x1 - x0), (centre_xy[0] - x0, centre_xy[1] - y0), radius)
    point = argmax_in(field[y0:y1, x0:x1], region)
    return None if point is None else point + (x0, y0)


@numba.njit(cache=True, nogil=True)
def _argmax_in_disc64(field, mask, cx, cy, radius, x0, y0, x1, y1):
    """:func:`argmax_in_disc` of a float64 ``field``, compiled, the same numbers: (found, x, y).
    NumPy's rules kept: the first maximum in raster order, the first NaN before any number, the
    square's first pixel when every value is -inf; the parabola of :func:`subpixel_peak`, with the
    pixels outside the region NaN."""
    w, h = x1 - x0, y1 - y0
    ccx, ccy = cx - x0, cy - y0
    r2 = radius ** 2
    any_in = False
    best, bi = -np.inf, 0
    for lr in range(h):
        for lc in range(w):
            if mask[y0 + lr, x0 + lc] and (lc - ccx) ** 2 + (lr - ccy) ** 2 < r2:
                v = field[y0 + lr, x0 + lc]
                if not any_in:
                    any_in = True
                if np.isnan(v):
                    if not np.isnan(best):
                        best, bi = v, lr * w + lc
                elif v > best:
                    best, bi = v, lr * w + lc
    if not any_in:
        return False, 0.0, 0.0
    row, col = bi // w, bi % w
    centre = _in_disc(field, mask, x0, y0, row, col, ccx, ccy, r2)
    dx = dy = 0.0
    if 0 < col < w - 1:
        dx = _offset(_in_disc(field, mask, x0, y0, row, col - 1, ccx, ccy, r2), centre,
                     _in_disc(field, mask, x0, y0, row, col + 1, ccx, ccy, r2))
    if 0 < row < h - 1:
        dy = _offset(_in_disc(field, mask, x0, y0, row - 1, col, ccx, ccy, r2), centre,
                     _in_disc(field, mask, x0, y0, row + 1, col, ccx, ccy, r2))
    return True, (col + dx) + x0, (row + dy) + y0


@numba.njit(cache=True, nogil=True, inline="always")
def _in_disc(field, mask, x0, y0, lr, lc, ccx, ccy, r2):
    """The field at square pixel (lr, lc) when it is in the region, else NaN."""
    if mask[y0 + lr, x0 + lc] and (lc - ccx) ** 2 + (lr - ccy) ** 2 < r2:
        return field[y0 + lr, x0 + lc]
    return np.nan


@numba.njit(cache=True, nogil=True, inline="always")
def _offset(minus, centre, plus):
    """:func:`sss.fields.subpixel_peak`'s parabola offset along one axis, in float64."""
    if not (np.isfinite(minus) and np.isfinite(plus)):
        return 0.0
    denom = minus - 2 * centre + plus
    if denom < 0:
        return min(max(0.5 * (minus - plus) / denom, -0.5), 0.5)
    return 0.0


def basal_max_distance(D, mask, previous_xy, epsilon):
    """Eq. A1-A2: the maximum of D within ``epsilon`` of the previous basal point."""
    return argmax_in_disc(D, mask, previous_xy, epsilon)


def basal_on_line(D, mask, previous_xy, epsilon, axis: str):
    """Eq. A3-A4: the maximum of D on the fixed row (axis="row") or column through ``previous_xy``."""
    line = np.zeros_like(mask)
    if axis == "row":
        y0 = int(round(previous_xy[1]))
        if not 0 <= y0 < D.shape[0]:
            return None
        line[y0, :] = True
    else:
        x0 = int(round(previous_xy[0]))
        if not 0 <= x0 < D.shape[1]:
            return None
        line[:, x0] = True
    point = argmax_in(D, mask & line & disc(D.shape, previous_xy, epsilon))
    if point is not None:  # keep the fixed coordinate exact
        point[1 if axis == "row" else 0] = previous_xy[1 if axis == "row" else 0]
    return point


def snap_inside(D, point_xy, radius: float):
    """The point itself if it lies on the body, else the deepest body pixel within ``radius``."""
    x, y = int(round(point_xy[0])), int(round(point_xy[1]))
    h, w = D.shape
    if 0 <= x < w and 0 <= y < h and D[y, x] >= 1.0:
        return np.asarray(point_xy, float)
    return argmax_in_disc(D, D >= 1.0, point_xy, radius)


def local_maxima(field: np.ndarray, mask: np.ndarray, size: int = 5):
    """(rows, cols) of the local maxima of ``field`` on the body (NaN outside)."""
    from scipy.ndimage import maximum_filter  # here, not at import: the start-up of a run

    filled = np.where(mask, field, -np.inf)
    peaks = (filled == maximum_filter(filled, size=size, mode="constant", cval=-np.inf)) & mask
    return np.nonzero(peaks)


def track_tips(T, mask, previous_tips, epsilon):
    """Tip points: the maximum of T within ``epsilon`` (px; one radius, or one per tip) of each
    previous tip, arm identity kept.

    Each arm takes the maximum of its own neighbourhood. When two arms would share a point (their
    neighbourhoods overlap), the candidates become the local maxima of T plus each neighbourhood's
    maximum, and a linear assignment picks one per arm, highest travel time first, so two arms
    never take the same tip.

    Returns float [arms, 2] (x, y), NaN for an arm with no candidate.
    """
    previous_tips = np.asarray(previous_tips, float)
    arms = len(previous_tips)
    radii = np.broadcast_to(np.asarray(epsilon, float), (arms,))
    found = [argmax_in_disc(T, mask, p, r) for p, r in zip(previous_tips, radii)]
    tips = np.array([np.full(2, np.nan) if t is None else t for t in found])
    if arms > 1 and _any_shared(tips):
        tips = _assign_tips(T, mask, previous_tips, radii)
    return tips


def _any_shared(tips, distance: float = 2.0) -> bool:
    """Two arms took (nearly) the same point, or an arm found nothing."""
    if np.isnan(tips).any():
        return True
    gaps = np.hypot(*(tips[:, None] - tips[None]).transpose(2, 0, 1))
    return bool((gaps[np.triu_indices(len(tips), 1)] < distance).any())


def _assign_tips(T, mask, previous_tips, radii):
    """One candidate per arm (local maxima of T and each neighbourhood's maximum, ``radii`` [arms]
    px), by assignment."""
    arms = len(previous_tips)
    rows, cols = local_maxima(T, mask)
    candidates = {(r, c) for r, c in zip(rows, cols)}
    for p, r in zip(previous_tips, radii):
        best = argmax_in_disc(T, mask, p, r)
        if best is not None:
            candidates.add((int(round(best[1])), int(round(best[0]))))
    tips = np.full((arms, 2), np.nan)
    if not candidates:
        return tips
    candidates = np.array(sorted(candidates))
    xy = candidates[:, ::-1].astype(float)
    dist = np.hypot(*(xy[None] - previous_tips[:, None]).transpose(2, 0, 1))
    value = T[candidates[:, 0], candidates[:, 1]]
    scale = np.nanmax(value) if np.nanmax(value) > 0 else 1.0
    cost = np.where(dist < radii[:, None], -value / scale + 1e-3 * dist / radii[:, None], 1e6)
    cost = np.where(np.isfinite(cost), cost, 1e6)  # a candidate where T is undefined (NaN) is no tip
    from scipy.optimize import linear_sum_assignment  # rare (arms sharing a tip): not at start-up

    arm_idx, cand_idx = linear_sum_assignment(cost)
    for a, c in zip(arm_idx, cand_idx):
        if cost[a, c] < 1e6:
            tips[a] = subpixel_peak(T, int(candidates[c, 0]), int(candidates[c, 1]))
    return tips


def farthest_tips(T, mask, arms: int, min_separation: float, source_xy):
    """Automatic start for a many-armed body: the ``arms`` highest well-separated maxima of T.

    Returns float [arms, 2] (x, y), ordered clockwise starting from the arm nearest to "up"
    (the paper numbers the brittle star's arms clockwise from the upper one), or None if fewer
    than ``arms`` separated maxima exist.
    """
    rows, cols = local_maxima(T, mask, size=3)
    order = np.argsort(-T[rows, cols])
    chosen = []
    for i in order:
        xy = np.array([cols[i], rows[i]], float)
        if all(np.hypot(*(xy - c)) >= min_separation for c in chosen):
            chosen.append(xy)
            if len(chosen) == arms:
                break
    if len(chosen) < arms:
        return None
    chosen = np.array([subpixel_peak(np.where(mask, T, np.nan), int(y), int(x)) for x, y in chosen])
    return order_clockwise(chosen, source_xy)


def order_clockwise(tips, centre_xy):
    """Order points clockwise (image y points down) starting with the one nearest to straight up."""
    d = np.asarray(tips) - np.asarray(centre_xy)
    angle = np.mod(np.arctan2(d[:, 0], -d[:, 1]), 2 * np.pi)  # 0 = up, increasing clockwise
    first = int(np.argmin(np.minimum(angle, 2 * np.pi - angle)))
    order = np.argsort(np.mod(angle - angle[first], 2 * np.pi))
    return np.asarray(tips)[order]
