"""A round floor's wall as a circle: the robust circle fit of its edge points, how much of the circle
they show, and the floor less what bulges beyond it (:mod:`sss.segment.arena_regions`)."""
from __future__ import annotations

import cv2
import numpy as np

# A dish is round: when its wall's circle (the robust fit) passes within the edge's own noise along
# this share of its circumference in the frame, what of the floor bulges beyond it is a lit patch of
# the outside that touches the dish (a box's wall under a lamp), not floor. No other floor puts half
# its edge on one circle (a rectangle's fit touches its sides at four points).
WALL_SEEN = 0.5


def fit_circle(p: np.ndarray, rounds: int = 1):
    """((cx, cy, r), bool [n] the points on it, how far off it they may lie): the least-squares (Kasa)
    circle through points [n, 2], refitted without the points far off it (beyond 3 robust sigmas,
    and at least 1: an animal or a shadow against the rim, a notch, a lit patch of the outside)
    ``rounds`` times or until those stay the same."""
    def kasa(q):
        q0 = q.mean(axis=0)  # centred, for a well-conditioned 3 x 3 system of normal equations
        d = q - q0
        A = np.column_stack([2 * d, np.ones(len(d))])
        try:
            s = np.linalg.solve(A.T @ A, A.T @ (d ** 2).sum(1))
        except np.linalg.LinAlgError:  # points on a line (a floor cut straight across): no circle
            s = np.linalg.lstsq(A, (d ** 2).sum(1), rcond=None)[0]  # fits them, badly: judged as such
        return q0[0] + s[0], q0[1] + s[1], float(np.sqrt(max(s[2] + s[0] ** 2 + s[1] ** 2, 0.0)))
    keep, tolerance = np.ones(len(p), bool), 1.0
    for _ in range(rounds):
        cx, cy, r = kasa(p[keep])
        res = np.hypot(p[:, 0] - cx, p[:, 1] - cy) - r
        sigma = 1.4826 * np.median(np.abs(res[keep] - np.median(res[keep])))
        tolerance = max(3 * sigma, 1.0)
        near = np.abs(res) <= tolerance
        if near.sum() < 8 or (near == keep).all():
            break
        keep = near
    cx, cy, r = kasa(p[keep])
    return (float(cx), float(cy), float(r)), keep, tolerance


def seen_share(p, keep, circle, shape) -> float:
    """The share of the ``circle``'s circumference inside the frame of ``shape`` (H, W) along which
    points ``p`` [n, 2] flagged ``keep`` lie (in 4-degree sectors)."""
    cx, cy, r = circle
    sectors = np.arange(90)
    around = 2 * np.pi * (sectors + 0.5) / 90 - np.pi
    in_frame = sectors[(np.abs(cx + r * np.cos(around) - (shape[1] - 1) / 2) <= shape[1] / 2)
                       & (np.abs(cy + r * np.sin(around) - (shape[0] - 1) / 2) <= shape[0] / 2)]
    angle = np.arctan2(p[keep, 1] - cy, p[keep, 0] - cx)
    seen = np.unique(np.minimum(((angle + np.pi) / (2 * np.pi) * 90).astype(int), 89))
    return np.isin(in_frame, seen).mean() if in_frame.size else 0.0


def without_bulges(comp, disc, grown) -> np.ndarray:
    """0/1 ``comp`` without the parts of it outside the 0/1 ``disc`` that reach beyond ``grown`` (0/1:
    the disc grown by its edge's noise)."""
    outside = comp & (1 - disc)
    _, parts = cv2.connectedComponents(outside, connectivity=8)
    bulging = np.unique(parts[(outside > 0) & (grown == 0)])
    return np.where(np.isin(parts, bulging[bulging > 0]), 0, comp).astype(np.uint8)
