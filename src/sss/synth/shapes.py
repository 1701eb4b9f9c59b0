"""Tapered tubes along known curves: the skeletonizer's accuracy targets (issue 2).

Each shape is a list of arms, every arm a dense centreline [M, 2] (x, y px, basal to tip) with a
half-width profile [M] (px). ``phase`` moves the shape smoothly so the same functions give moving
sequences. The star's arms start at the disc centre; the single-arm shapes start at their thick end.
"""
from __future__ import annotations

import numpy as np

from .render import Style, body_coverage, compose_frame

M = 1000
SIZE = (480, 640)  # (H, W)


def _taper(s, thick=10.0, thin=2.0):
    return thick + (thin - thick) * s


def straight(phase=0.0):
    s = np.linspace(0, 1, M)
    angle = np.deg2rad(17 + 10 * np.sin(phase))
    start = np.array([150.0 + 20 * np.sin(phase), 300.0])
    xy = start + 380 * s[:, None] * np.array([np.cos(angle), -np.sin(angle)])
    return [(xy, _taper(s))]


def arc(phase=0.0):
    s = np.linspace(0, 1, M)
    theta = np.pi * (0.15 + 0.9 * s) + 0.2 * np.sin(phase)
    xy = np.column_stack([320 + 180 * np.cos(theta), 330 - 180 * np.sin(theta)])
    return [(xy, _taper(s))]


def s_shape(phase=0.0):
    s = np.linspace(0, 1, M)
    xy = np.column_stack([110 + 420 * s, 240 + 70 * np.sin(2 * np.pi * s + phase)])
    return [(xy, _taper(s))]


def spiral(phase=0.0, turns=1.5):
    """An Archimedean spiral of ``turns`` turns from the outside in; 40 px between turns, no contact."""
    s = np.linspace(0, 1, M)
    theta = 2 * np.pi * turns * s + 0.3 * np.sin(phase)
    radius = 200 - (40 / (2 * np.pi)) * 2 * np.pi * turns * s
    xy = np.column_stack([320 + radius * np.cos(theta), 240 + radius * np.sin(theta)])
    return [(xy, _taper(s, 9.0, 2.0))]


def star(phase=0.0, arms=5):
    """A disc with ``arms`` tapering, gently curved arms; arm 1 points up, numbered clockwise."""
    centre = np.array([320.0, 240.0]) + 15 * np.array([np.sin(0.5 * phase), np.cos(0.7 * phase)])
    s = np.linspace(0, 1, M)
    out = []
    for k in range(arms):
        base = -np.pi / 2 + 2 * np.pi * k / arms + 0.15 * np.sin(phase + k)
        heading = base + 0.5 * s * np.sin(phase + 1.3 * k)
        step = np.column_stack([np.cos(heading), np.sin(heading)]) * (170 / (M - 1))
        xy = centre + np.concatenate(([[0, 0]], np.cumsum(step[1:], axis=0)))
        out.append((xy, np.where(s < 0.12, 22 - 80 * s, 0) + (s >= 0.12) * _taper(s, 12.4, 2.0)))
    return out


SHAPES = {"straight": straight, "arc": arc, "s_shape": s_shape, "spiral": spiral, "star": star}

#: a realistic but clean look: anti-aliased, noise, uneven light, blur
STYLE = Style(background=200, body=60, gradient=0.2, texture=4, noise_sigma=3, blur_sigma=0.8)


def render(arms, rng, style=STYLE, shape=SIZE):
    """uint8 [H, W] frame of the given arms [(centreline, radius), ...]."""
    coverage = body_coverage([a[0] for a in arms], [a[1] for a in arms], shape)
    return compose_frame(coverage, style, rng)


def extreme_point(centreline, radius):
    """Where the tube's round tip cap ends: the last point plus the tip radius along the tangent."""
    tangent = centreline[-1] - centreline[-2]
    return centreline[-1] + radius[-1] * tangent / np.linalg.norm(tangent)


def curve_errors(curve, centreline, radius, exclude_start=0.0):
    """Distance (px) of each curve point to the true centreline, for the points farther than one
    tip radius from the tip (and farther than ``exclude_start`` px from the start)."""
    from scipy.spatial import cKDTree

    dense = _densify(centreline, 0.05)
    tip = extreme_point(centreline, radius)
    keep = (np.hypot(*(curve - tip).T) > 2 * radius[-1]) & \
        (np.hypot(*(curve - centreline[0]).T) > exclude_start)
    distance, _ = cKDTree(dense).query(curve[keep])
    return distance


def _densify(xy, step):
    seg = np.hypot(*np.diff(xy, axis=0).T)
    s = np.concatenate(([0], np.cumsum(seg)))
    t = np.arange(0, s[-1], step)
    return np.column_stack([np.interp(t, s, xy[:, 0]), np.interp(t, s, xy[:, 1])])
