"""From the raw backtracked points P to the skeletal curve R: smoothing (eq. 5) and resampling.

The cubic curve is a natural cubic spline through the smoothed points, parametrised by chord
length; its tridiagonal system is solved by a compiled Thomas algorithm (a few microseconds for
hundreds of points, where building a SciPy spline object costs half a millisecond per arm).
"""
from __future__ import annotations

import math

import numba
import numpy as np


def moving_average(points: np.ndarray, K: int, ends: str = "reflect") -> np.ndarray:
    """Eq. 5: q_i = (1 / (2K + 1)) sum_{j=-K..K} p_(i+j), a moving average over 2K + 1 points.

    ``ends`` says what p_(i+j) is beyond the ends: "clamp" repeats the end point (eq. 5 as the
    paper writes it, which pulls each end of the curve inwards by about K/4 point spacings, more
    where the last step is longer), "reflect" mirrors the points through the end point
    (p_(-j) = 2 p_0 - p_j), which keeps both end points where they are and a straight line straight.

    points : float [n, 2]. Returns float64 [n, 2].
    """
    points = np.asarray(points, float)
    n = len(points)
    K = min(K, n - 1)
    if K <= 0:
        return points
    if ends == "clamp":
        head, tail = np.repeat(points[:1], K, 0), np.repeat(points[-1:], K, 0)
    elif ends == "reflect":
        head, tail = 2 * points[0] - points[K:0:-1], 2 * points[-1] - points[-2:-K - 2:-1]
    else:
        raise ValueError(f"ends must be 'reflect' or 'clamp', got {ends!r}")
    padded = np.concatenate((head, points, tail))
    csum = np.concatenate((np.zeros((1, 2)), np.cumsum(padded, axis=0)))
    return (csum[2 * K + 1:] - csum[: n]) / (2 * K + 1)


def arc_length(points: np.ndarray) -> np.ndarray:
    """Cumulative arc length [n] of a polyline [n, 2]."""
    return np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))))


@numba.njit(cache=True, nogil=True)
def _natural_second_derivatives(s, y):
    """Second derivatives [n, d] of the natural cubic spline through (s [n], y [n, d])."""
    n, d = y.shape
    m = np.zeros((n, d))
    if n < 3:
        return m
    c = np.zeros(n)       # super-diagonal after elimination
    r = np.zeros((n, d))  # right-hand side after elimination
    for i in range(1, n - 1):
        h0, h1 = s[i] - s[i - 1], s[i + 1] - s[i]
        diag = 2.0 * (h0 + h1) - h0 * c[i - 1]
        c[i] = h1 / diag
        for k in range(d):
            rhs = 6.0 * ((y[i + 1, k] - y[i, k]) / h1 - (y[i, k] - y[i - 1, k]) / h0)
            r[i, k] = (rhs - h0 * r[i - 1, k]) / diag
    for i in range(n - 2, 0, -1):
        for k in range(d):
            m[i, k] = r[i, k] - c[i] * m[i + 1, k]
    return m


def cubic(s: np.ndarray, y: np.ndarray, m: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The natural cubic spline (knots ``s`` [n], values ``y`` [n, d], second derivatives ``m``) at ``t``."""
    i = np.clip(np.searchsorted(s, t) - 1, 0, len(s) - 2)
    h = (s[i + 1] - s[i])[:, None]
    a = ((s[i + 1] - t) / h[:, 0])[:, None]
    b = 1.0 - a
    return a * y[i] + b * y[i + 1] + ((a ** 3 - a) * m[i] + (b ** 3 - b) * m[i + 1]) * h ** 2 / 6.0


def resample(points: np.ndarray, n_points: int) -> np.ndarray:
    """Cubic curve through ``points`` [n, 2], sampled at ``n_points`` points equally spaced by arc length.

    The spline is parametrised by the polyline's chord length; its own arc length is then measured
    on a grid four times finer than the knots and inverted, so the output spacing is uniform along
    the cubic curve itself. Compiled (:func:`_resample_compiled`); :func:`resample_numpy` is the
    same computation with NumPy, kept as the reference the tests compare with.
    """
    points = np.ascontiguousarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 2 or n_points < 1 or not np.isfinite(points).all():
        return resample_numpy(points, n_points)
    return _resample_compiled(points, int(n_points))


def resample_numpy(points: np.ndarray, n_points: int) -> np.ndarray:
    """:func:`resample` with NumPy operations (the reference; about 1.5 ms per 1000-point curve)."""
    s = arc_length(points)
    keep = np.concatenate(([True], np.diff(s) > 1e-9))
    points, s = np.asarray(points, float)[keep], s[keep]
    if len(points) < 2:
        return np.full((n_points, 2), np.nan)
    m = _natural_second_derivatives(s, points)
    fine = np.linspace(0, s[-1], max(4 * len(points), 2 * n_points))
    fine_arc = arc_length(cubic(s, points, m, fine))
    return cubic(s, points, m, np.interp(np.linspace(0, fine_arc[-1], n_points), fine_arc, fine))


# -- the compiled curve stage: the same operations as resample_numpy, in the same order, so that
# -- the result agrees to the last bits (NumPy's linspace, searchsorted, interp and power rules)

@numba.njit(cache=True, nogil=True)
def _linspace(stop, num):
    """np.linspace(0, stop, num): i * (stop / (num - 1)), the last value exactly ``stop``."""
    out = np.empty(num)
    if num == 1:
        out[0] = 0.0
        return out
    step = stop / (num - 1)
    for i in range(num):
        out[i] = i * step if step != 0.0 else (i / (num - 1)) * stop
    out[num - 1] = stop
    return out


@numba.njit(cache=True, nogil=True)
def _cubic_into(s, y, m, t, out):
    """:func:`cubic` at ``t`` (sorted) into ``out`` [len(t), 2]."""
    n = s.shape[0]
    j = 0  # searchsorted(s, t, "left") - 1, clipped to [0, n - 2]; t is sorted, so walk forwards
    for k in range(t.shape[0]):
        tk = t[k]
        while j < n and s[j] < tk:
            j += 1
        i = min(max(j - 1, 0), n - 2)
        h = s[i + 1] - s[i]
        a = (s[i + 1] - tk) / h
        b = 1.0 - a
        a3 = math.pow(a, 3.0) - a
        b3 = math.pow(b, 3.0) - b
        hh = h * h
        for d in range(2):
            out[k, d] = a * y[i, d] + b * y[i + 1, d] + ((a3 * m[i, d] + b3 * m[i + 1, d]) * hh) / 6.0


@numba.njit(cache=True, nogil=True)
def _arc_into(points, out):
    out[0] = 0.0
    acc = 0.0
    for i in range(1, points.shape[0]):
        acc += math.hypot(points[i, 0] - points[i - 1, 0], points[i, 1] - points[i - 1, 1])
        out[i] = acc


@numba.njit(cache=True, nogil=True)
def _interp(x, xp, fp):
    """np.interp(x, xp, fp) for sorted ``x`` (NumPy's rules: the last index <= x, exact knots kept)."""
    n = xp.shape[0]
    out = np.empty(x.shape[0])
    for k in range(x.shape[0]):
        v = x[k]
        if np.isnan(v):
            out[k] = v
            continue
        lo, hi = 0, n
        while lo < hi:  # the last j with xp[j] <= v
            mid = lo + ((hi - lo) >> 1)
            if v >= xp[mid]:
                lo = mid + 1
            else:
                hi = mid
        j = lo - 1
        if j == -1:
            out[k] = fp[0]
        elif j >= n - 1:
            out[k] = fp[n - 1]
        elif xp[j] == v:
            out[k] = fp[j]
        else:
            slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
            r = slope * (v - xp[j]) + fp[j]
            if np.isnan(r):
                r = slope * (v - xp[j + 1]) + fp[j + 1]
                if np.isnan(r) and fp[j] == fp[j + 1]:
                    r = fp[j]
            out[k] = r
    return out


@numba.njit(cache=True, nogil=True)
def _resample_compiled(points, n_points):
    n = points.shape[0]
    s_all = np.empty(max(n, 1))
    if n > 0:
        _arc_into(points, s_all)
    keep = np.zeros(n, np.bool_)
    count = 0
    for i in range(n):
        if i == 0 or s_all[i] - s_all[i - 1] > 1e-9:
            keep[i] = True
            count += 1
    if count < 2:
        return np.full((n_points, 2), np.nan)
    p = np.empty((count, 2))
    s = np.empty(count)
    c = 0
    for i in range(n):
        if keep[i]:
            p[c, 0], p[c, 1], s[c] = points[i, 0], points[i, 1], s_all[i]
            c += 1
    m = _natural_second_derivatives(s, p)
    fine = _linspace(s[count - 1], max(4 * count, 2 * n_points))
    fine_xy = np.empty((fine.shape[0], 2))
    _cubic_into(s, p, m, fine, fine_xy)
    fine_arc = np.empty(fine.shape[0])
    _arc_into(fine_xy, fine_arc)
    t = _interp(_linspace(fine_arc[fine.shape[0] - 1], n_points), fine_arc, fine)
    out = np.empty((n_points, 2))
    _cubic_into(s, p, m, t, out)
    return out


def curve_length(points: np.ndarray) -> float:
    """Length of a polyline [n, 2] in pixels."""
    return float(arc_length(points)[-1]) if len(points) > 1 else 0.0


@numba.njit(cache=True, nogil=True)
def count_near(probe, curve, tol):
    """How many points of ``probe`` [k, 2] lie closer than ``tol`` to a point of the polyline's
    vertices ``curve`` [n, 2] (Euclidean distance sqrt(dx^2 + dy^2) < tol, as a k-d tree's nearest
    distance with that upper bound). Exact, and fast on a dense curve: from a vertex at distance d
    the next vertices within reach lie at least (d - tol) / (the longest step) steps further on."""
    n = curve.shape[0]
    step = 0.0
    for j in range(n - 1):
        step = max(step, math.sqrt((curve[j + 1, 0] - curve[j, 0]) ** 2 + (curve[j + 1, 1] - curve[j, 1]) ** 2))
    step = step * (1.0 + 1e-9) + 1e-12  # never skip a vertex that rounding could bring within reach
    hits = 0
    for i in range(probe.shape[0]):
        px, py = probe[i, 0], probe[i, 1]
        j = 0
        while j < n:
            dx, dy = px - curve[j, 0], py - curve[j, 1]
            d = math.sqrt(dx * dx + dy * dy)
            if d < tol:
                hits += 1
                break
            j += max(1, int((d - tol) / step))
    return hits


def of_length(curve, length: float, from_start: bool) -> np.ndarray:
    """``curve`` [N, 2] cut (or continued straight on) to ``length`` px along it, kept ``from_start``
    (its first point stays) or from its end, resampled to N equally spaced points."""
    curve = np.asarray(curve, float) if from_start else np.asarray(curve, float)[::-1]
    s = arc_length(curve)
    t = np.linspace(0.0, length, len(curve))
    out = np.column_stack([np.interp(t, s, curve[:, 0]), np.interp(t, s, curve[:, 1])])
    beyond = t > s[-1]
    if beyond.any():  # straight on along the last few px
        heading = curve[-1] - curve[max(len(curve) - 6, 0)]
        out[beyond] = curve[-1] + (t[beyond] - s[-1])[:, None] * heading / max(float(np.hypot(*heading)), 1e-9)
    return out if from_start else out[::-1]
