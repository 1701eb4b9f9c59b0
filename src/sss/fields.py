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

#: the value of D on the body boundary (half a pixel beyond the last body pixel centre)
BOUNDARY_D = 0.5


def distance_field(mask: np.ndarray) -> np.ndarray:
    """Euclidean distance D [h, w] float32 from each body pixel to the background (0 outside)."""
    return cv2.distanceTransform(mask.view(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)


def travel_time(mask: np.ndarray, D: np.ndarray, source_xy, alpha: float, order: int = 2) -> np.ndarray:
    """Travel time T [h, w] float64 of a front leaving ``source_xy`` with speed exp(alpha D).

    The source is a disc of one pixel radius around the sub-pixel point ``source_xy`` (x, y in the
    coordinates of ``mask``). Outside the body T is NaN.
    """
    h, w = mask.shape
    sx, sy = source_xy
    yy, xx = np.ogrid[:h, :w]
    phi = np.hypot(xx - sx, yy - sy) - 1.0
    speed = np.exp(alpha * D.astype(np.float64))
    T = skfmm.travel_time(np.ma.MaskedArray(phi, ~mask), speed, order=order)
    return np.ma.filled(T.astype(np.float64), np.nan)


def descent_field(T: np.ndarray, mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Gradient (gx, gy) of T, float64 [h, w], with T extended outside the body.

    Outside the body T takes the value of the nearest body pixel plus the distance to it, so the
    gradient near the boundary points into the body and the descent never leaves it.
    """
    filled = np.where(mask, T, 0.0)
    outside = ~mask
    if outside.any():
        dist, labels = cv2.distanceTransformWithLabels(outside.view(np.uint8), cv2.DIST_L2,
                                                       cv2.DIST_MASK_5, labelType=cv2.DIST_LABEL_PIXEL)
        # labels number the zero pixels of ``outside`` (the body) in row-major order from 1;
        # a unit slope outside is the slowness of the body's rim (F ~ 1 where D ~ 0)
        filled[outside] = T[mask][labels[outside] - 1] + dist[outside]
    filled = np.nan_to_num(filled, nan=np.nanmax(filled) if np.isfinite(filled).any() else 0.0)
    gy, gx = np.gradient(filled)
    return np.ascontiguousarray(gx), np.ascontiguousarray(gy)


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
