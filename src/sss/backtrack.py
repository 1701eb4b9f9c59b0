"""Backtracking along the travel-time field (Algorithm 1) and tip refinement along the ridge of D.

The hot loops are compiled with numba: a frame needs a few hundred RK2 steps per arm, and a Python
loop over them would cost more than the fast-marching solve itself.
"""
from __future__ import annotations

import numba
import numpy as np

from .fields import BOUNDARY_D

#: status codes returned by :func:`descend`
REACHED, STALLED, STEP_CAP = 0, 1, 2


@numba.njit(cache=True, nogil=True)
def _bilinear(field, x, y):
    h, w = field.shape
    x = min(max(x, 0.0), w - 1.000001)
    y = min(max(y, 0.0), h - 1.000001)
    c, r = int(x), int(y)
    fx, fy = x - c, y - r
    return ((1 - fy) * ((1 - fx) * field[r, c] + fx * field[r, c + 1])
            + fy * ((1 - fx) * field[r + 1, c] + fx * field[r + 1, c + 1]))


@numba.njit(cache=True, nogil=True)
def _unit_descent(T, x, y):
    """Unit vector along -grad T at (x, y): bilinear interpolation of central differences."""
    h, w = T.shape
    x = min(max(x, 1.0), w - 2.000001)
    y = min(max(y, 1.0), h - 2.000001)
    c, r = int(x), int(y)
    fx, fy = x - c, y - r
    gx = 0.0
    gy = 0.0
    for dr in range(2):
        for dc in range(2):
            weight = (fy if dr else 1.0 - fy) * (fx if dc else 1.0 - fx)
            rr, cc = r + dr, c + dc
            gx += weight * 0.5 * (T[rr, min(cc + 1, w - 1)] - T[rr, cc - 1])
            gy += weight * 0.5 * (T[min(rr + 1, h - 1), cc] - T[rr - 1, cc])
    norm = np.sqrt(gx * gx + gy * gy)
    if norm == 0.0:
        return 0.0, 0.0
    return -gx / norm, -gy / norm


#: where the descent stalls (at a neck of the body one pixel wide, where the bilinear gradient mixes
#: the pixels on both sides of the link), it steps down the grid, up to this many pixels, ...
GRID_PIXELS = 3
#: ... at most this many times in one descent before it is called stalled
GRID_ESCAPES = 4


@numba.njit(cache=True, nogil=True)
def descend(T, start_x, start_y, goal_x, goal_y, delta, stop_distance, max_steps, patience):
    """RK2 (midpoint) descent of T from ``start`` until within ``stop_distance`` of ``goal``.

    ``T`` is the travel time extended outside the body (:func:`sss.fields.extend_outside`).
    Each step has length ``delta`` along -grad T (bilinear gradient). Where T has not reached a new
    minimum for ``patience`` steps (the path circles near the source, where the gradient is
    ill-defined, is stuck on a flat patch, or runs into a neck of the body one pixel wide) or the
    gradient vanishes, the walk goes back to its lowest point and steps down the grid from there
    (:func:`_down_the_grid`, the fast march's own stencil, which passes any link of 4-connected
    pixels), then descends on; it stops with STALLED within 3 ``stop_distance`` of the goal (where
    the caller takes the path as it is), when that gains nothing or after GRID_ESCAPES times, and
    with STEP_CAP after ``max_steps`` points.

    Returns
    -------
    path : float64 [n, 2], (x, y) from the start towards the goal (the goal itself not included).
    status : REACHED, STALLED or STEP_CAP.
    """
    path = np.empty((max_steps + 1, 2))
    x, y = start_x, start_y
    best = np.inf
    since_best, lowest, escapes = 0, 0, 0
    n = 0
    while n <= max_steps:
        path[n, 0], path[n, 1] = x, y
        if np.hypot(x - goal_x, y - goal_y) <= stop_distance:
            return path[:n + 1], REACHED
        t = _bilinear(T, x, y)
        if t < best:
            best, since_best, lowest = t, 0, n
        else:
            since_best += 1
        stalled = since_best > patience
        if not stalled:
            k1x, k1y = _unit_descent(T, x, y)
            k2x, k2y = _unit_descent(T, x + 0.5 * delta * k1x, y + 0.5 * delta * k1y)
            stalled = k2x == 0.0 and k2y == 0.0
        if stalled:  # near the goal the path is used as it is
            if escapes == GRID_ESCAPES or np.hypot(x - goal_x, y - goal_y) <= 3 * stop_distance:
                return path[:n + 1], STALLED
            escapes += 1
            down = _down_the_grid(T, path, lowest, max_steps)
            if down == lowest:  # no lower pixel: a true minimum
                return path[:n + 1], STALLED
            n, x, y, best, since_best = down, path[down, 0], path[down, 1], np.inf, 0
            continue
        x, y = x + delta * k2x, y + delta * k2y
        n += 1
    return path, STEP_CAP


@numba.njit(cache=True, nogil=True)
def _down_the_grid(T, path, n, max_steps):
    """From ``path[n]``'s nearest pixel, up to GRID_PIXELS steps each to the lowest of its four
    neighbours that is lower, written into ``path`` after ``n``; the index of the last point written
    (``n`` when none is lower). Every body pixel but the source has such a neighbour in a travel time
    (its front came from there); outside the body T rises away from it (:func:`sss.fields.extend_outside`),
    and the box's edge, where that extension may hold OpenCV's border value, is never stepped on."""
    h, w = T.shape
    c = min(max(int(np.floor(path[n, 0] + 0.5)), 1), w - 2)
    r = min(max(int(np.floor(path[n, 1] + 0.5)), 1), h - 2)
    here = T[r, c]
    for _ in range(GRID_PIXELS):
        if n == max_steps:
            break
        br, bc = r, c
        for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1)):
            rr, cc = r + dr, c + dc
            if 0 < rr < h - 1 and 0 < cc < w - 1 and T[rr, cc] < here:
                here, br, bc = T[rr, cc], rr, cc
        if br == r and bc == c:
            break
        r, c = br, bc
        n += 1
        path[n, 0], path[n, 1] = c, r
    return n


@numba.njit(cache=True, nogil=True)
def ridge_to_boundary(D, start_x, start_y, dir_x, dir_y, delta, max_steps):
    """Walk from ``start`` along the ridge of D in direction ``dir`` until D falls to the boundary.

    Each step moves ``delta`` forward, then nudges the point across the walking direction towards
    the maximum of D (a parabola through samples at -1, 0, +1 px across; the nudge is capped at a
    fifth of a step so that the flat top of a discrete D cannot steer the walk). On a round end cap the
    ridge ends at the cap's centre; past it D falls at a slope near one and the walk goes straight
    on (no nudging), so it leaves the body at
    the extreme point of the cap rather than anywhere on its rim, where the raw maximum of the
    travel time can sit.

    Returns float64 [n, 2] points (x, y), the last one on the boundary (D = BOUNDARY_D), or an
    empty array when the boundary was not reached within ``max_steps``.
    """
    out = np.empty((max_steps + 1, 2))
    norm = np.hypot(dir_x, dir_y)
    tx, ty = dir_x / norm, dir_y / norm
    x, y = start_x, start_y
    out[0, 0], out[0, 1] = x, y
    d_prev = _bilinear(D, x, y)
    for i in range(1, max_steps + 1):
        nx, ny = x + delta * tx, y + delta * ty
        d_here = _bilinear(D, nx, ny)
        if d_here <= BOUNDARY_D:
            # boundary crossed within this step: linear interpolation of D for the exit point
            f = (d_prev - BOUNDARY_D) / max(d_prev - d_here, 1e-12)
            out[i, 0], out[i, 1] = x + f * delta * tx, y + f * delta * ty
            return out[:i + 1]
        if d_prev - d_here > 0.5 * delta:
            # D falls faster than any taper: past the ridge's end, inside the end cap; go straight on
            x, y, d_prev = nx, ny, d_here
            out[i, 0], out[i, 1] = x, y
            continue
        # nudge across the walking direction towards the ridge
        px, py = -ty, tx
        dm = _bilinear(D, nx - px, ny - py)
        dp = _bilinear(D, nx + px, ny + py)
        denom = dm - 2.0 * d_here + dp
        if denom < 0.0:
            cap = 0.2 * delta
            s = min(max(0.5 * (dm - dp) / denom, -cap), cap)
            nx, ny = nx + s * px, ny + s * py
        sx, sy = nx - x, ny - y
        sn = np.hypot(sx, sy)
        # keep the direction smooth: blend the new heading in
        tx, ty = 0.7 * tx + 0.3 * sx / sn, 0.7 * ty + 0.3 * sy / sn
        tn = np.hypot(tx, ty)
        tx, ty = tx / tn, ty / tn
        x, y = nx, ny
        d_prev = _bilinear(D, x, y)
        out[i, 0], out[i, 1] = x, y
    return out[:0]


@numba.njit(cache=True, nogil=True)
def _ridge_join(D, path):
    """Index and arc length of the first path point whose arc length from the start exceeds
    twice its distance to the boundary plus one pixel (-1 if none)."""
    arc = 0.0
    for i in range(1, path.shape[0]):
        arc += np.hypot(path[i, 0] - path[i - 1, 0], path[i, 1] - path[i - 1, 1])
        if arc >= 2.0 * _bilinear(D, path[i, 0], path[i, 1]) + 1.0:
            return i, arc
    return -1, arc


def refine_end(path: np.ndarray, D: np.ndarray, delta: float, from_start: bool = False) -> np.ndarray:
    """Replace the first part of ``path`` (its end cap) by a walk along the ridge of D to the boundary.

    ``path`` runs from the end to be refined towards the body ([n, 2], x, y). The walk starts where
    the backtracked path has joined the ridge (see :func:`_ridge_join`), heading back towards the
    end along the direction of the ridge there. With ``from_start`` the walk starts at the first
    point itself (already on the ridge, e.g. the source of the travel time) and extends the path.
    Returns the new path, starting on the boundary.
    """
    if len(path) < 3:
        return path
    j, arc = (0, 0.0) if from_start else _ridge_join(D, path)
    if j < 0 or (j == 0 and not from_start):
        return path
    # heading: the chord of the ridge just beyond the join, about one body radius long
    radius = _bilinear(D, path[j, 0], path[j, 1])
    ahead = min(len(path) - 1, j + max(2, int(round(radius / delta))))
    heading = path[j] - path[ahead]
    if not np.any(heading):  # the path circled there (a descent that stalled at its goal): the chord
        away = np.flatnonzero(np.hypot(*(path[j:] - path[j]).T) >= max(radius, 1.0))  # to where it left
        if not len(away):
            return path
        heading = path[j] - path[j + away[0]]
    walk = ridge_to_boundary(D, path[j, 0], path[j, 1], heading[0], heading[1], delta,
                             int(2 * (arc + 2 * D.max() + 4) / delta) + 10)
    if len(walk) == 0:
        return path
    return np.concatenate((walk[::-1], path[j + 1:]))

