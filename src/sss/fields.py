"""Fields on the body: the distance field D, the speed F = exp(alpha D) and the travel time T.

D is the exact Euclidean distance from each body pixel centre to the nearest background pixel centre
(OpenCV's ``DIST_MASK_PRECISE``), which is more accurate than the first-order fast marching distance
the paper mentions; the body boundary then sits where D = 0.5. T solves the eikonal equation
|grad T| F = 1 (eq. 2) from the source s(t) with scikit-fmm, only inside the body mask.
"""
from __future__ import annotations

import threading

import cv2
import numba
import numpy as np
import skfmm

from .fmm import travel_time_fmm

#: solve the travel time with :mod:`sss.fmm` (False: scikit-fmm for every frame; the same numbers)
USE_COMPILED_FMM = True

_scratch = threading.local()


def scratch(name: str, n: int, dtype) -> np.ndarray:
    """A work array of ``n`` elements kept from call to call (per thread), so that the compiled
    per-frame functions do not pay the page faults of fresh large arrays on every frame. Its
    contents are whatever the last user left."""
    buf = getattr(_scratch, name, None)
    if buf is None or buf.size < n or buf.dtype != dtype:
        buf = np.empty(max(n, 1), dtype)
        setattr(_scratch, name, buf)
    return buf[:n]


#: the largest exponent alpha D of the speed exp(alpha D) (float64 overflows past about 709)
MAX_EXPONENT = 250.0

#: the value of D on the body boundary (half a pixel beyond the last body pixel centre)
BOUNDARY_D = 0.5


def distance_field(mask: np.ndarray) -> np.ndarray:
    """Euclidean distance D [h, w] float32 from each body pixel to the background (0 outside).

    OpenCV's exact transform returns values that differ by up to 1e-6 px from one call to the next
    on the same mask (OpenCV 5.1), which can flip a tie downstream; the squared distance between pixel
    centres is an integer, so rounding it makes D the same on every run."""
    m = mask.view(np.uint8) if mask.dtype in (np.bool_, np.uint8) else np.asarray(mask != 0).view(np.uint8)
    if m.ndim == 2 and m.size:
        h, w = m.shape
        D = _squared_edt(np.ascontiguousarray(m), scratch("edt_g", h * w, np.int32),
                         scratch("edt_v", w + 1, np.int64), scratch("edt_z", w + 2, np.float64))
        if D is not None:
            return np.sqrt(D, out=D)
    D = cv2.distanceTransform(m, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    return np.sqrt(np.rint(D * D, out=D), out=D)


@numba.njit(cache=True, nogil=True)
def _squared_edt(mask, g, v, z):
    """The squared Euclidean distance (float32 [h, w], an integer: what OpenCV's exact transform
    gives, rounded) from each non-zero pixel of ``mask`` to the nearest zero pixel, 0 on the zero
    pixels; None when a non-zero pixel has no zero pixel to go to (OpenCV then decides).

    Felzenszwalb and Huttenlocher's two passes in integers: per column the distance to the nearest
    zero pixel (``g``, a work array of h * w), then the lower envelope of the parabolas along each
    run of non-zero pixels of a row, over the run and the zero pixel at each of its ends (nearer
    than any beyond them): work in proportion to the body, not to its box (``v``, ``z``: work arrays
    of w + 1 and w + 2 entries).
    """
    h, w = mask.shape
    INF = 1 << 20  # more than any distance in the array: "no zero pixel in this column"
    out = np.zeros((h, w), np.float32)
    for c in range(w):  # the columns' passes, row by row (the array's order)
        g[c] = INF if mask[0, c] else 0
    for r in range(1, h):
        for c in range(w):
            g[r * w + c] = min(g[(r - 1) * w + c] + 1, INF) if mask[r, c] else 0
    for r in range(h - 2, -1, -1):
        for c in range(w):
            g[r * w + c] = min(g[r * w + c], g[(r + 1) * w + c] + 1)
    for r in range(h):
        row = r * w
        c = 0
        while c < w:
            if mask[r, c] == 0:
                c += 1
                continue
            a = c  # a run of non-zero pixels a..b
            while c < w and mask[r, c] != 0:
                c += 1
            b = c - 1
            q0, q1 = max(a - 1, 0), min(b + 1, w - 1)
            k = 0
            v[0] = q0
            z[0] = -np.inf
            z[1] = np.inf
            for q in range(q0 + 1, q1 + 1):
                gq = np.int64(g[row + q])
                fq = gq * gq + q * q
                while True:  # z[0] = -inf ends the loop at k = 0
                    p = v[k]
                    gp = np.int64(g[row + p])
                    s = (fq - (gp * gp + p * p)) / (2.0 * (q - p))
                    if s > z[k]:
                        break
                    k -= 1
                k += 1
                v[k] = q
                z[k] = s
                z[k + 1] = np.inf
            j = 0
            for x in range(a, b + 1):
                while z[j + 1] < x:
                    j += 1
                p = v[j]
                gp = np.int64(g[row + p])
                if gp >= INF:
                    return None
                out[r, x] = np.float32((x - p) * (x - p) + gp * gp)
    return out


def travel_time(mask: np.ndarray, D: np.ndarray, source_xy, alpha: float, order: int = 2) -> np.ndarray:
    """Travel time T [h, w] float64 of a front leaving ``source_xy`` with speed exp(alpha D).

    The source is a disc of one pixel radius around the sub-pixel point ``source_xy`` (x, y in the
    coordinates of ``mask``). Outside the body T is NaN.

    The numbers are scikit-fmm's (``skfmm.travel_time`` on a masked array), bit for bit: the second
    order is solved by :func:`sss.fmm.travel_time_fmm`, which repeats scikit-fmm's march visiting
    only the pixels the front reaches (not the whole bounding box); otherwise, or where that march
    gives up, scikit-fmm's solver is called with the arrays its ``travel_time`` would build,
    without its masked-array copies.
    """
    h, w = mask.shape
    sx, sy = source_xy
    # the body pixel nearest to the source is inside the front, even on a body one pixel wide
    row, col = _nearest_body_pixel(mask, sx, sy)  # ValueError when the source is off the body
    # phi: the signed distance to the source disc, needed exactly only near its zero contour; it is
    # 1 outside a small patch around the source
    r0, r1 = max(int(sy) - 3, 0), min(int(sy) + 5, h)
    c0, c1 = max(int(sx) - 3, 0), min(int(sx) + 5, w)
    pr0, pr1, pc0, pc1 = min(r0, row), max(r1, row + 1), min(c0, col), max(c1, col + 1)
    patch = np.ones((pr1 - pr0, pc1 - pc0))
    yy, xx = np.ogrid[r0:r1, c0:c1]
    patch[r0 - pr0:r1 - pr0, c0 - pc0:c1 - pc0] = np.hypot(xx - sx, yy - sy) - 1.0
    patch[row - pr0, col - pc0] = min(patch[row - pr0, col - pc0], -0.25)
    body = mask.view(np.bool_) if mask.dtype == np.uint8 else np.asarray(mask, bool)
    if order == 2 and USE_COMPILED_FMM and D.dtype == np.float32 and D.shape == body.shape and \
            np.minimum(alpha * D[:1, :1], MAX_EXPONENT).dtype == np.float32:
        # the compiled march (sss.fmm): scikit-fmm's numbers, only the pixels the front reaches visited
        T = travel_time_fmm(np.ascontiguousarray(D), np.ascontiguousarray(body), alpha, MAX_EXPONENT,
                            patch, (pr0, pc0), scratch)
        if T is not None:
            return T
    phi = np.ones((h, w))
    phi[pr0:pr1, pc0:pc1] = patch
    # capped exponent: beyond e^250 the speed's differences are lost to float64 precision anyway;
    # outside the body the solver never reads the speed (1 there)
    speed = np.ones((h, w))
    np.exp(np.minimum(alpha * D, MAX_EXPONENT), out=speed, where=body, dtype=np.float64)
    return _solve(phi, speed, body, order)


def _solve(phi, speed, body, order):
    """scikit-fmm's travel time of ``phi``'s zero contour at ``speed`` on the ``body`` pixels; NaN elsewhere
    and where the front never arrives."""
    if _cFastMarcher is not None:
        flag = np.zeros(phi.shape, np.longlong)
        flag[~body] = _MASK_FLAG
        try:
            T = _cFastMarcher(phi, _DX2, flag, speed, np.zeros(phi.shape, np.longlong), 0, _TRAVEL_TIME,
                              order, 0.0, 0)
        except TypeError:  # another scikit-fmm's entry point: its public function below
            pass
        else:
            T[T == _FAR] = np.nan
            return T
    T = skfmm.travel_time(np.ma.MaskedArray(phi, ~body), speed, order=order)
    return np.ma.filled(T, np.nan)


try:  # scikit-fmm's compiled entry point, with the arguments skfmm.travel_time passes it
    from skfmm.pfmm import MASK as _MASK_FLAG, TRAVEL_TIME as _TRAVEL_TIME, cFastMarcher as _cFastMarcher
except ImportError:  # pragma: no cover - another layout of scikit-fmm
    _cFastMarcher = None
_DX2 = np.array([1.0, 1.0])
_FAR = np.finfo(np.float64).max  # what the solver leaves where the front never came


def _nearest_body_pixel(mask, x, y):
    h, w = mask.shape
    best, best_d = None, np.inf
    for row in range(int(np.floor(y)) - 1, int(np.floor(y)) + 3):
        for col in range(int(np.floor(x)) - 1, int(np.floor(x)) + 3):
            if 0 <= row < h and 0 <= col < w and mask[row, col] and (col - x) ** 2 + (row - y) ** 2 < best_d:
                best, best_d = (row, col), (col - x) ** 2 + (row - y) ** 2
    if best is None:
        raise ValueError(f"source ({x:.1f}, {y:.1f}) is not on the body")
    return best


def extend_outside(T: np.ndarray, mask: np.ndarray, band: int = 2) -> np.ndarray:
    """T with a band of ``band`` pixels around the body filled in, rising outwards.

    Each outside pixel of the band takes the largest neighbouring value plus one (the slowness of
    the body's rim, where F ~ 1), so the descent direction near the boundary points into the body.
    Farther out the value is the band's maximum. Returns float64 [h, w] without NaN.

    Compiled (:func:`_extend_compiled`, one pass per ring over the pixels next to the last ring);
    a body pixel without a travel time (NaN, a pixel the front never reached) falls back to
    :func:`extend_outside_numpy`, whose treatment of NaN follows OpenCV's dilation.
    """
    T = np.asarray(T)
    mask = np.asarray(mask)
    if T.ndim == 2 and T.shape == mask.shape and T.dtype == np.float64 and T.size and band >= 0:
        n = T.size
        out = _extend_compiled(np.ascontiguousarray(T), np.ascontiguousarray(mask).view(np.uint8)
                               if mask.dtype == bool else np.ascontiguousarray(mask != 0).view(np.uint8), int(band),
                               scratch("ring_a", n, np.int64), scratch("ring_b", n, np.int64),
                               scratch("ring_v", n, np.float64))
        if out is not None:
            return out
    return extend_outside_numpy(T, mask, band)


def extend_outside_numpy(T: np.ndarray, mask: np.ndarray, band: int = 2) -> np.ndarray:
    """:func:`extend_outside` with OpenCV and NumPy (the reference)."""
    filled = np.where(mask, T, -np.inf)
    kernel = np.ones((3, 3), np.uint8)
    for _ in range(band):
        grown = cv2.dilate(filled, kernel) + 1.0
        filled = np.where(np.isneginf(filled), grown, filled)
    top = filled[np.isfinite(filled)].max() if np.isfinite(filled).any() else 0.0
    filled[~np.isfinite(filled)] = top + 1.0
    return filled


#: what cv2.dilate takes beyond the array's border for float64 (its default border value)
_DILATE_BORDER = -np.finfo(np.float64).max


@numba.njit(cache=True, nogil=True)
def _extend_compiled(T, mask, band, last, new_idx, new_val):
    """:func:`extend_outside_numpy` compiled, visiting only the pixels next to the last ring;
    None when a body pixel is not finite.

    Exactly as the reference, including OpenCV's border: cv2.dilate reads -DBL_MAX beyond the
    array's edge, so an outside pixel on the edge that no ring reaches first takes -DBL_MAX (plus
    one, the same number) and passes it on inwards one pixel per ring, instead of the fill value.
    """
    h, w = T.shape
    out = np.empty((h, w))
    # last: flat indices of the pixels set by the last ring (at first: the body); new_idx, new_val:
    # the ring being found (work arrays of h * w entries, reused from call to call, see scratch)
    n_last = 0
    top = -np.inf
    for r in range(h):
        for c in range(w):
            if mask[r, c]:
                v = T[r, c]
                if not np.isfinite(v):
                    return None
                out[r, c] = v
                top = max(top, v)
                last[n_last] = r * w + c
                n_last += 1
            else:
                out[r, c] = -np.inf
    if band > 0:  # the array's edge: its outside pixels take part in the first ring
        for r in range(h):
            for c in range(w):
                if (r == 0 or c == 0 or r == h - 1 or c == w - 1) and not mask[r, c]:
                    last[n_last] = r * w + c
                    n_last += 1
    # each ring: the outside pixels still -inf next to a pixel set by the last ring take the largest
    # of their 8 neighbours (cv2.dilate, 3x3) plus one, all read before any of the ring is written
    seen = np.zeros((h, w), np.bool_)
    for k in range(band):
        n_new = 0
        for q in range(n_last):
            r0, c0 = last[q] // w, last[q] % w
            for dr0 in range(-1, 2):
                r = r0 + dr0
                if r < 0 or r >= h:
                    continue
                for dc0 in range(-1, 2):
                    c = c0 + dc0
                    if c < 0 or c >= w or seen[r, c] or out[r, c] != -np.inf:
                        continue
                    best = -np.inf
                    if r == 0 or c == 0 or r == h - 1 or c == w - 1:
                        best = _DILATE_BORDER
                    for dr in range(-1, 2):
                        rr = r + dr
                        if rr < 0 or rr >= h:
                            continue
                        for dc in range(-1, 2):
                            cc = c + dc
                            if 0 <= cc < w and out[rr, cc] > best:
                                best = out[rr, cc]
                    if best != -np.inf:
                        seen[r, c] = True
                        new_idx[n_new] = r * w + c
                        new_val[n_new] = best + 1.0
                        n_new += 1
        if n_new == 0:
            break
        for i in range(n_new):
            out[new_idx[i] // w, new_idx[i] % w] = new_val[i]
            top = max(top, new_val[i])
        last, new_idx = new_idx, last
        n_last = n_new
    fill = (top if top != -np.inf else 0.0) + 1.0
    for r in range(h):
        for c in range(w):
            if out[r, c] == -np.inf:
                out[r, c] = fill
    return out


def subpixel_peak(field: np.ndarray, row: int, col: int) -> tuple[float, float]:
    """Sub-pixel (x, y) of a local maximum at (row, col) by a parabola through 3 samples per axis."""
    h, w = field.shape

    def offset(minus, centre, plus):
        if not (np.isfinite(minus) and np.isfinite(plus)):
            return 0.0
        denom = minus - 2 * centre + plus
        return float(np.clip(0.5 * (minus - plus) / denom, -0.5, 0.5)) if denom < 0 else 0.0

    dx = offset(field[row, col - 1], field[row, col], field[row, col + 1]) if 0 < col < w - 1 else 0.0
    dy = offset(field[row - 1, col], field[row, col], field[row + 1, col]) if 0 < row < h - 1 else 0.0
    return col + dx, row + dy
