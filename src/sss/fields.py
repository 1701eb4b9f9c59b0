"""Fields on the body: the distance field D, the speed F = exp(alpha D) and the travel time T.

D is the exact Euclidean distance from each body pixel centre to the nearest background pixel centre
(OpenCV's ``DIST_MASK_PRECISE``), which is more accurate than the first-order fast marching distance
the paper mentions; the body boundary then sits where D = 0.5. T solves the eikonal equation
|grad T| F = 1 (eq. 2) from the source s(t) with scikit-fmm, only inside the body mask.
"""
from __future__ import annotations

import cv2
import numpy as np
import skfmm

#: the largest exponent alpha D of the speed exp(alpha D) (float64 overflows past about 709)
MAX_EXPONENT = 250.0

#: the value of D on the body boundary (half a pixel beyond the last body pixel centre)
BOUNDARY_D = 0.5


def distance_field(mask: np.ndarray) -> np.ndarray:
    """Euclidean distance D [h, w] float32 from each body pixel to the background (0 outside).

    OpenCV's exact transform returns values that differ by up to 1e-6 px from one call to the next
    on the same mask (OpenCV 5.1), which can flip a tie downstream; the squared distance between pixel
    centres is an integer, so rounding it makes D the same on every run."""
    D = cv2.distanceTransform(mask.view(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    return np.sqrt(np.rint(D * D, out=D), out=D)


def travel_time(mask: np.ndarray, D: np.ndarray, source_xy, alpha: float, order: int = 2) -> np.ndarray:
    """Travel time T [h, w] float64 of a front leaving ``source_xy`` with speed exp(alpha D).

    The source is a disc of one pixel radius around the sub-pixel point ``source_xy`` (x, y in the
    coordinates of ``mask``). Outside the body T is NaN.
    """
    h, w = mask.shape
    sx, sy = source_xy
    # the body pixel nearest to the source is inside the front, even on a body one pixel wide
    row, col = _nearest_body_pixel(mask, sx, sy)  # ValueError when the source is off the body
    # phi: the signed distance to the source disc, needed exactly only near its zero contour
    phi = np.ones((h, w))
    r0, r1 = max(int(sy) - 3, 0), min(int(sy) + 5, h)
    c0, c1 = max(int(sx) - 3, 0), min(int(sx) + 5, w)
    yy, xx = np.ogrid[r0:r1, c0:c1]
    phi[r0:r1, c0:c1] = np.hypot(xx - sx, yy - sy) - 1.0
    phi[row, col] = min(phi[row, col], -0.25)
    # capped exponent: beyond e^250 the speed's differences are lost to float64 precision anyway
    speed = np.exp(np.minimum(alpha * D, MAX_EXPONENT), dtype=np.float64)
    T = skfmm.travel_time(np.ma.MaskedArray(phi, ~mask), speed, order=order)
    return np.ma.filled(T, np.nan)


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
    """
    filled = np.where(mask, T, -np.inf)
    kernel = np.ones((3, 3), np.uint8)
    for _ in range(band):
        grown = cv2.dilate(filled, kernel) + 1.0
        filled = np.where(np.isneginf(filled), grown, filled)
    top = filled[np.isfinite(filled)].max() if np.isfinite(filled).any() else 0.0
    filled[~np.isfinite(filled)] = top + 1.0
    return filled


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
