"""A compiled fast-marching travel time that repeats scikit-fmm's arithmetic on the body pixels only.

scikit-fmm (``skfmm.travel_time`` on a masked array, second order) spends much of a frame on the
pixels of the body's bounding box that are not body (a thin curved body fills a tenth of its box):
it allocates, initialises and scans them. :func:`travel_time_fmm` does the same march as its
``travelTimeMarcher`` (initial frozen points from the sign changes of phi, second-order updates with
the same fall-back to one dimension on a negative discriminant, every point of equal value frozen
together, then their neighbours updated) with the same floating-point operations in the same order,
so the travel times agree with scikit-fmm's bit for bit; it only visits the source's neighbourhood
and the pixels the front reaches. Where scikit-fmm's arithmetic would go wrong (a NaN or infinite
update, which it does not guard either) it returns None and the caller falls back to scikit-fmm.
"""
from __future__ import annotations

import math

import numba
import numpy as np

_FAR, _NARROW, _FROZEN, _MASK = 0, 1, 2, 3
_AA = 9.0 / 4.0
_ONE_THIRD = 1.0 / 3.0
_MAX = np.finfo(np.float64).max
_EPS = np.finfo(np.float64).eps


@numba.njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _near(i, r, c, dim, step, h, w, flag, exclude):
    """scikit-fmm's _getN for the point at flat index ``i`` = r * w + c: the flat index ``step``
    pixels along ``dim`` (0 rows, 1 columns), -1 when outside the array or flagged ``exclude``."""
    if dim == 0:
        rr = r + step
        if rr < 0 or rr >= h:
            return -1
        n = i + step * w
    else:
        cc = c + step
        if cc < 0 or cc >= w:
            return -1
        n = i + step
    if flag[n] == exclude:
        return -1
    return n


@numba.njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _phi(patch, pr, pc, r, c):
    """phi at (r, c): the patch's value inside it (rows pr.., columns pc..), 1 elsewhere."""
    rr, cc = r - pr, c - pc
    if 0 <= rr < patch.shape[0] and 0 <= cc < patch.shape[1]:
        return patch[rr, cc]
    return 1.0


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _update(i, patch, pr, pc, speed, dist, flag, h, w, use0, use1):
    """travelTimeMarcher::updatePointOrderTwo(i, avoid_dim) with the dimensions ``use0``/``use1``;
    returns (value, ok) where ok is False where scikit-fmm would throw (negative discriminant)."""
    r = i // w
    col = i - r * w
    a = 0.0
    b = 0.0
    c = 0.0
    for dim in range(2):
        if (dim == 0 and not use0) or (dim == 1 and not use1):
            continue
        value1 = _MAX
        value2 = _MAX
        for j in (-1, 1):
            n = _near(i, r, col, dim, j, h, w, flag, _MASK)
            if n != -1 and flag[n] == _FROZEN:
                if abs(dist[n]) < abs(value1):
                    value1 = dist[n]
                    n2 = _near(i, r, col, dim, 2 * j, h, w, flag, _MASK)
                    if n2 != -1 and flag[n2] == _FROZEN and \
                            ((dist[n2] <= value1 and value1 >= 0) or (dist[n2] >= value1 and value1 <= 0)):
                        value2 = dist[n2]
                        # phi is 1 (positive) outside the patch: only near it can the sign change
                        if pr - 2 <= r < pr + patch.shape[0] + 2 and pc - 2 <= col < pc + patch.shape[1] + 2:
                            r1, c1 = (r + j, col) if dim == 0 else (r, col + j)
                            r2, c2 = (r + 2 * j, col) if dim == 0 else (r, col + 2 * j)
                            p2 = _phi(patch, pr, pc, r2, c2)
                            if p2 * _phi(patch, pr, pc, r1, c1) < 0 or p2 * _phi(patch, pr, pc, r, col) < 0:
                                value2 *= -1
        if value2 < _MAX:
            tp = _ONE_THIRD * (4 * value1 - value2)
            a += 1.0 * _AA
            b -= 1.0 * 2 * _AA * tp
            c += 1.0 * _AA * (tp * tp)
        elif value1 < _MAX:
            a += 1.0
            b -= 1.0 * 2 * value1
            c += 1.0 * (value1 * value1)
    c -= speed[i]  # 1 / (s * s) of the point's speed s, computed once per point
    det = b * b - 4 * a * c
    if det >= 0:
        return (-b + math.sqrt(det)) / 2.0 / a, True
    return 0.0, False


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _update_point(i, patch, pr, pc, speed, dist, flag, h, w):
    """The point's update with scikit-fmm's recursion over the dimensions left out."""
    v, ok = _update(i, patch, pr, pc, speed, dist, flag, h, w, True, True)
    if ok:
        return v
    # leave out one dimension (then, inside, both); the smaller by std::min_element's rule
    best = 0.0
    for k in range(2):
        v, ok = _update(i, patch, pr, pc, speed, dist, flag, h, w, k != 0, k != 1)
        if not ok:
            v, ok = _update(i, patch, pr, pc, speed, dist, flag, h, w, False, False)
            if not ok:
                v = np.inf
        if k == 0 or v < best:
            best = v
    return best


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _push(heap_val, heap_idx, pos, size, idx, value):
    k = size
    heap_val[k] = value
    heap_idx[k] = idx
    pos[idx] = k
    _sift_up(heap_val, heap_idx, pos, k)
    return size + 1


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _sift_up(heap_val, heap_idx, pos, k):
    while k > 0:
        parent = (k - 1) >> 1
        if heap_val[parent] <= heap_val[k]:
            break
        _swap(heap_val, heap_idx, pos, k, parent)
        k = parent


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _sift_down(heap_val, heap_idx, pos, size, k):
    while True:
        left = 2 * k + 1
        if left >= size:
            break
        small = left
        if left + 1 < size and heap_val[left + 1] < heap_val[left]:
            small = left + 1
        if heap_val[k] <= heap_val[small]:
            break
        _swap(heap_val, heap_idx, pos, k, small)
        k = small


@numba.njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _swap(heap_val, heap_idx, pos, a, b):
    heap_val[a], heap_val[b] = heap_val[b], heap_val[a]
    heap_idx[a], heap_idx[b] = heap_idx[b], heap_idx[a]
    pos[heap_idx[a]] = a
    pos[heap_idx[b]] = b


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _pop(heap_val, heap_idx, pos, size):
    idx, value = heap_idx[0], heap_val[0]
    size -= 1
    if size > 0:
        heap_val[0] = heap_val[size]
        heap_idx[0] = heap_idx[size]
        pos[heap_idx[0]] = 0
        _sift_down(heap_val, heap_idx, pos, size, 0)
    return idx, value, size


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _set(heap_val, heap_idx, pos, size, k, value):
    old = heap_val[k]
    heap_val[k] = value
    if value < old:
        _sift_up(heap_val, heap_idx, pos, k)
    else:
        _sift_down(heap_val, heap_idx, pos, size, k)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _march(D, body2, alpha, cap, patch, pr, pc, flag, speed, pos, heap_val, heap_idx, to_freeze):
    # flag, speed, pos, heap_val, heap_idx, to_freeze: work arrays of h * w entries whatever their
    # contents (each element is written before it is read: speed and pos only where read)
    h, w = D.shape
    body = body2.reshape(h * w)
    Df = D.reshape(h * w)
    out = np.full((h, w), np.nan)
    dist = out.reshape(h * w)  # a view: the tentative and final times; read only where frozen
    n_body = 0
    for i in range(h * w):
        if body[i]:
            flag[i] = _FAR
            n_body += 1
            # exp(min(alpha D, cap)): the product and the minimum in float32 as NumPy does them
            s = math.exp(np.float64(min(alpha * Df[i], cap)))
            speed[i] = 1 / (s * s)
        else:
            flag[i] = _MASK
    # distanceMarcher::initalizeFrozen: phi is 1 outside the patch, so only the patch and its rim
    # can hold a zero or a sign change
    R0, R1 = max(pr - 1, 0), min(pr + patch.shape[0] + 1, h)
    C0, C1 = max(pc - 1, 0), min(pc + patch.shape[1] + 1, w)
    frozen = np.empty((R1 - R0) * (C1 - C0), np.int64)
    n_frozen = 0
    for r in range(R0, R1):
        for c in range(C0, C1):
            i = r * w + c
            if flag[i] != _MASK and _phi(patch, pr, pc, r, c) == 0.0:
                flag[i] = _FROZEN
                dist[i] = 0.0
                frozen[n_frozen] = i
                n_frozen += 1
    for r in range(R0, R1):
        for c in range(C0, C1):
            i = r * w + c
            if flag[i] != _FAR:
                continue
            p_i = _phi(patch, pr, pc, r, c)
            ld0 = 0.0
            ld1 = 0.0
            borders = False
            for dim in range(2):
                ld = 0.0
                for j in (-1, 1):
                    n = _near(i, r, c, dim, j, h, w, flag, _MASK)
                    if n == -1:
                        continue
                    p_n = _phi(patch, pr, pc, r + j, c) if dim == 0 else _phi(patch, pr, pc, r, c + j)
                    if p_i * p_n < 0:
                        borders = True
                        d = 1.0 * p_i / (p_i - p_n)
                        if ld == 0 or ld > d:
                            ld = d
                if dim == 0:
                    ld0 = ld
                else:
                    ld1 = ld
            if borders:
                dsum = 0.0
                if ld0 > 0:
                    dsum += 1 / ld0 / ld0
                if ld1 > 0:
                    dsum += 1 / ld1 / ld1
                dist[i] = -math.sqrt(1 / dsum) if p_i < 0 else math.sqrt(1 / dsum)
                flag[i] = _FROZEN
                frozen[n_frozen] = i
                n_frozen += 1
    if n_frozen == 0:
        return out, 2
    for k in range(n_frozen):  # travelTimeMarcher::initalizeFrozen: distance to time
        i = frozen[k]
        dist[i] = abs(dist[i] / math.exp(np.float64(min(alpha * Df[i], cap))))
    size = 0  # pos: the heap position of each narrow point (read only there)
    # initalizeNarrow: far points next to a frozen one (the values do not depend on the order)
    for k in range(n_frozen):
        f = frozen[k]
        fr = f // w
        fc = f - fr * w
        for dim in range(2):
            for j in (-1, 1):
                i = _near(f, fr, fc, dim, j, h, w, flag, _MASK)
                if i == -1 or flag[i] != _FAR:
                    continue
                d = _update_point(i, patch, pr, pc, speed, dist, flag, h, w)
                if not np.isfinite(d):
                    return out, 1
                flag[i] = _NARROW
                dist[i] = d
                size = _push(heap_val, heap_idx, pos, size, i, abs(d))
    while size > 0:
        addr, value, size = _pop(heap_val, heap_idx, pos, size)
        flag[addr] = _FROZEN
        n_tf = 1
        to_freeze[0] = addr
        while size > 0 and heap_val[0] == value:
            a2, v2, size = _pop(heap_val, heap_idx, pos, size)
            flag[a2] = _FROZEN
            to_freeze[n_tf] = a2
            n_tf += 1
        for k in range(n_tf):
            addr = to_freeze[k]
            ar = addr // w
            ac = addr - ar * w
            for dim in range(2):
                for j in (-1, 1):
                    n = _near(addr, ar, ac, dim, j, h, w, flag, _MASK)
                    if n == -1:
                        continue
                    fn = flag[n]
                    if fn != _FROZEN:
                        if fn == _NARROW:
                            d = _update_point(n, patch, pr, pc, speed, dist, flag, h, w)
                            if not np.isfinite(d):
                                return out, 1
                            if d != 0.0:
                                _set(heap_val, heap_idx, pos, size, pos[n], abs(d))
                                dist[n] = d
                        elif fn == _FAR:
                            d = _update_point(n, patch, pr, pc, speed, dist, flag, h, w)
                            if not np.isfinite(d):
                                return out, 1
                            if d != 0.0:
                                dist[n] = d
                                flag[n] = _NARROW
                                size = _push(heap_val, heap_idx, pos, size, n, abs(d))
                    # the far point of the second-order stencil, over a frozen point
                    else:
                        n2 = _near(addr, ar, ac, dim, 2 * j, h, w, flag, _FROZEN)
                        if n2 != -1 and flag[n2] == _NARROW:
                            d = _update_point(n2, patch, pr, pc, speed, dist, flag, h, w)
                            if not np.isfinite(d):
                                return out, 1
                            if d != 0.0:
                                _set(heap_val, heap_idx, pos, size, pos[n2], abs(d))
                                dist[n2] = d
    return out, 0


def travel_time_fmm(D, body, alpha, cap, patch, corner, work=None):
    """Second-order travel time (scikit-fmm's, bit for bit) over the bool ``body`` [h, w] at the speed
    exp(min(alpha D, cap)) (``D`` float32 [h, w]) from the zero contour of phi, which is ``patch``
    (float64, its corner at (row, column) ``corner``) there and 1 elsewhere. NaN off the body and
    where the front never comes. Returns None where scikit-fmm's own arithmetic breaks down (the
    caller asks scikit-fmm); raises ValueError when phi has no zero contour on the body, as
    scikit-fmm does. ``work``: a function (name, n, dtype) -> a reusable array (sss.fields.scratch).
    """
    n = D.size
    work = work or (lambda name, size, dtype: np.empty(size, dtype))
    T, status = _march(D, body, np.float32(alpha), np.float32(cap), patch, int(corner[0]), int(corner[1]),
                       work("fmm_flag", n, np.int8), work("fmm_speed", n, np.float64), work("fmm_pos", n, np.int32),
                       work("fmm_heap_val", n, np.float64), work("fmm_heap_idx", n, np.int64),
                       work("fmm_to_freeze", n, np.int64))
    if status == 2:
        raise ValueError("the array phi contains no zero contour (no zero level set)")
    return T if status == 0 else None
