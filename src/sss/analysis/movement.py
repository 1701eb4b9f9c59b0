"""Movement analysis of multi-arm bodies: relative coordinates, speeds, arm correlations, leading arm.

Arrays follow ``skeleton.npz``: ``points`` [frames, arms, N, 2] basal to tip and ``basal`` [frames, 2],
(x, y) pixels; NaN marks frames/arms that were not skeletonized (such frames are dropped from
correlations and give no leading arm).
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import uniform_filter1d


def relative_coordinates(points, basal):
    """Coordinates relative to the basal point, r_i^n(t) - s(t).

    Parameters
    ----------
    points : ndarray [frames, arms, N, 2]
    basal : ndarray [frames, 2]

    Returns
    -------
    ndarray [frames, arms, N, 2]
    """
    points, basal = np.asarray(points, float), np.asarray(basal, float)
    if points.ndim != 4 or points.shape[-1] != 2 or basal.shape != (len(points), 2):
        raise ValueError(f"need points [frames, arms, N, 2] and basal [frames, 2], got "
                         f"{points.shape} and {basal.shape}")
    return points - basal[:, None, None, :]


def speed(points):
    """Speed of every point, |r(t + 1) - r(t)| (pixels per frame).

    Parameters
    ----------
    points : ndarray [frames, ..., 2]

    Returns
    -------
    ndarray [frames - 1, ...]
    """
    return np.linalg.norm(np.diff(np.asarray(points, float), axis=0), axis=-1)


def _correlation(columns):
    """Pearson correlation of the columns of [samples, m] over the samples without NaN."""
    columns = columns[np.all(np.isfinite(columns), axis=1)]
    if len(columns) < 3:
        raise ValueError("fewer than 3 frames without NaN; cannot correlate speeds")
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.corrcoef(columns, rowvar=False)


def point_correlation_blocks(points, basal, n_points=20):
    """Correlation matrix of the point speeds |delta r_i^n(t)| of all arms (Fig. 2B, right).

    Parameters
    ----------
    points : ndarray [frames, arms, N, 2]
    basal : ndarray [frames, 2]
    n_points : int
        N', points kept per arm, evenly spaced from just after the basal point to the tip (the
        basal point itself never moves in relative coordinates).

    Returns
    -------
    ndarray [arms * n_points, arms * n_points]
        Arm-major order: block (n, m) holds the correlations between the points of arm n and arm m.
        NaN for a point whose speed is constant.
    """
    rel = relative_coordinates(points, basal)
    n = rel.shape[2]
    idx = np.unique(np.round(np.linspace(0, n - 1, n_points + 1)[1:]).astype(int))
    sp = speed(rel[:, :, idx])
    return _correlation(sp.reshape(len(sp), -1))


def arm_speed(points, basal):
    """Speed of each arm: mean over its points of |delta (r_i^n(t) - s(t))|.

    Returns
    -------
    ndarray [frames - 1, arms]
    """
    return speed(relative_coordinates(points, basal)).mean(axis=2)


def arm_speed_correlation(points, basal):
    """Correlation matrix between the arm speeds of :func:`arm_speed` over frames.

    Parameters
    ----------
    points : ndarray [frames, arms, N, 2]
    basal : ndarray [frames, 2]

    Returns
    -------
    ndarray [arms, arms]
        Pearson correlation (frames with NaN in any arm dropped).
    """
    return _correlation(arm_speed(points, basal))


def leading_arm(points, basal, window=15, min_speed=0.1):
    """The arm pointing in the direction of travel, frame by frame.

    The velocity of the basal point is the central difference of s(t) smoothed by a centred moving
    average of ``window`` frames; each arm's direction is the vector from the basal point to its tip;
    the leading arm maximises the cosine between the two.

    Parameters
    ----------
    points : ndarray [frames, arms, N, 2]
    basal : ndarray [frames, 2]
    window : int
        Moving-average length (frames).
    min_speed : float
        Smoothed basal speed (pixels per frame) below which the body counts as not moving.

    Returns
    -------
    ndarray [frames] of int
        Arm index, or -1 where the body is not moving or no arm is available.
    """
    rel = relative_coordinates(points, basal)
    s = uniform_filter1d(np.asarray(basal, float), size=max(int(window), 1), axis=0, mode="nearest")
    v = np.gradient(s, axis=0) if len(s) > 1 else np.zeros_like(s)
    tip = rel[:, :, -1]                                            # [frames, arms, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        cos = (tip @ v[:, :, None])[..., 0] / np.linalg.norm(tip, axis=-1)
    cos = np.where(np.isfinite(cos), cos, -np.inf)
    lead = np.argmax(cos, axis=1)
    moving = np.linalg.norm(v, axis=1) >= min_speed                # False for NaN as well
    return np.where(moving & np.isfinite(cos).any(axis=1), lead, -1)
