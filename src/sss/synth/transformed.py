"""Real recordings seen another way, with a known answer: the same frames scaled, rotated, inverted in
grey level, padded or made noisier, and the map that carries a curve of the original into the pixels
of the transformed frames.

A generator's ground truth tells how the method does on drawn bodies; a real recording has no truth
but its own run, and how a body is found must not depend on the frame's orientation, the body's
polarity, a border round the scene or, within reason, its size in pixels. The original run's curves,
mapped, are then the answer a transformed run must give (`benchmarks/bench_metamorphic.py`, and
`tests/test_metamorphic.py` on what already holds).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import cv2
import numpy as np
from scipy.spatial import cKDTree

#: grey levels of the Gaussian noise the ``noisier`` transform adds (seeded by the frame's index: the
#: same frames every run)
NOISE = 4.0
#: px of the border the ``pad`` transform adds on every side (the frame's edge pixels repeated)
PAD = 60


@dataclass(frozen=True)
class Transform:
    """``frame(image, index) -> image`` (``index``: the frame's, which seeds its noise) and
    ``points(xy [..., 2], (h, w) of the original) -> xy`` (pixel centres at integers); ``scale``: px of
    the transformed frame per px of the original."""

    name: str
    frame: Callable
    points: Callable
    scale: float = 1.0


def _resized(factor: float):
    def frame(image, index):
        h, w = image.shape[:2]
        size = (int(round(w * factor)), int(round(h * factor)))
        return cv2.resize(image, size, interpolation=cv2.INTER_AREA if factor < 1 else cv2.INTER_CUBIC)

    return frame


def _noisy(image, index):
    noise = np.random.default_rng(index).normal(0.0, NOISE, image.shape)
    return np.clip(image + noise, 0, 255).astype(np.uint8)


TRANSFORMS = {t.name: t for t in [
    Transform("original", lambda f, i: f, lambda p, shape: p),
    Transform("half", _resized(0.5), lambda p, shape: (p + 0.5) * 0.5 - 0.5, 0.5),
    Transform("double", _resized(2.0), lambda p, shape: (p + 0.5) * 2.0 - 0.5, 2.0),
    Transform("inverted", lambda f, i: 255 - f, lambda p, shape: p),
    Transform("rotated", lambda f, i: np.ascontiguousarray(np.rot90(f)),
              lambda p, shape: np.stack([p[..., 1], shape[1] - 1 - p[..., 0]], axis=-1)),
    Transform("noisier", _noisy, lambda p, shape: p),
    Transform("padded", lambda f, i: cv2.copyMakeBorder(f, PAD, PAD, PAD, PAD, cv2.BORDER_REPLICATE),
              lambda p, shape: p + PAD),
]}


def write_transformed(frames, transform: Transform, folder: Path) -> Path:
    """The grey ``frames`` transformed, written as PNG files 0000.png, 0001.png, ... in ``folder``
    (made); returns it."""
    folder.mkdir(parents=True, exist_ok=True)
    for i, frame in enumerate(frames):
        cv2.imwrite(str(folder / f"{i:04d}.png"), transform.frame(frame, i))
    return folder


def curve_distance(a: np.ndarray, b: np.ndarray) -> float:
    """The symmetric mean distance between two curves [N, 2] (px): each one's points to the nearest
    point of the other, averaged, and the two means averaged."""
    return 0.5 * float(cKDTree(b).query(a)[0].mean() + cKDTree(a).query(b)[0].mean())


def compare(original: dict, transformed: dict, transform: Transform, shape, far: float = 2.0) -> dict:
    """How a one-body run of the transformed frames agrees with the original run (each a dict of
    skeleton.npz's ``points`` [F, 1, N, 2] and ``ok`` [F, 1]; ``shape``: (h, w) of the original
    frames): ``ok`` and ``ok_original`` (fractions), ``both`` (frames ok in both), ``median`` (the
    median :func:`curve_distance` on those, in px of the original), ``far`` (those frames whose
    curves lie more than ``far`` original px apart: one of the two runs is wrong there),
    ``only_here`` / ``only_original`` (frames ok in one run only)."""
    ok, ok0 = np.asarray(transformed["ok"])[:, 0], np.asarray(original["ok"])[:, 0]
    n = min(len(ok), len(ok0))
    ok, ok0 = ok[:n], ok0[:n]
    both = np.flatnonzero(ok & ok0)
    mapped = transform.points(np.asarray(original["points"], float)[both, 0], shape)
    distances = np.array([curve_distance(m, np.asarray(transformed["points"], float)[k, 0]) / transform.scale
                          for m, k in zip(mapped, both)])
    return {"ok": float(ok.mean()) if n else np.nan, "ok_original": float(ok0.mean()) if n else np.nan,
            "both": len(both), "median": float(np.median(distances)) if len(both) else np.nan,
            "far": [int(k) for k in both[distances > far]],
            "only_here": [int(k) for k in np.flatnonzero(ok & ~ok0)],
            "only_original": [int(k) for k in np.flatnonzero(ok0 & ~ok)]}
