"""Shared renderer for the synthetic case studies.

A body is a union of tapered tubes, each given by a centreline (x, y in pixels, pixel centres at integer
coordinates, the convention of ``docs/formats.md``) and a half-width profile, with round caps at both
ends. :func:`body_coverage` turns the tubes into an anti-aliased silhouette, :func:`compose_frame` puts it
on a lit, textured background with blur and sensor noise, :class:`VideoWriter` writes the frames, and
:func:`save_truth` / :func:`write_meta` write the ground truth. The geometry helpers at the end
(:func:`curve_from_angles`, :func:`smooth_noise`, :func:`smoothstep`) are shared by the case modules.
"""

from __future__ import annotations

import functools
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Sequence

import cv2
import numpy as np
from scipy.spatial import cKDTree

from .files import VideoWriter, jsonable, save_truth, write_meta

_SHIFT = 8  # fixed-point bits for OpenCV drawing
_ONE = 1 << _SHIFT


@dataclass(frozen=True)
class Style:
    """Look of a rendered frame. Grey levels are 0-255.

    Attributes
    ----------
    background : float
        Background grey level (before illumination).
    body : float
        Body grey level (for ``transparent``: the level of the thickest part).
    gradient : float
        Fractional illumination change across the frame (0.15: 15 % from one corner to the other).
    texture : float
        Standard deviation of the smooth, static background texture, grey levels.
    noise_sigma : float
        Sensor noise (Gaussian, per pixel and frame), grey levels.
    blur_sigma : float
        Optical blur (Gaussian), pixels; 0 for none.
    transparent : bool
        Hydra mode: opacity grows with body thickness, so the edges are faint and soft.
    jpeg_quality : int or None
        When set, each frame goes through JPEG at this quality (before video compression).
    gradient_angle : float
        Direction of the illumination gradient, degrees from the +x axis (y down).
    texture_seed : int
        Seed of the static background texture (the texture does not change between frames).
    """

    background: float = 200.0
    body: float = 60.0
    gradient: float = 0.15
    texture: float = 4.0
    noise_sigma: float = 3.0
    blur_sigma: float = 0.8
    transparent: bool = False
    jpeg_quality: int | None = None
    gradient_angle: float = 30.0
    texture_seed: int = 0


# ----------------------------------------------------------------------------------------------- tubes

def _decimate(points: np.ndarray, radii: np.ndarray, step: float) -> tuple[np.ndarray, np.ndarray]:
    """Keep a subset of vertices about ``step`` px apart (both ends kept). Shapes [M, 2], [M]."""
    if len(points) < 3:
        return points, radii
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))])
    keep = np.unique(np.searchsorted(s, np.arange(0.0, s[-1], step)))
    keep = np.unique(np.concatenate([keep, [len(points) - 1]]))
    return points[keep], radii[keep]


def _envelope(points: np.ndarray, radii: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """Left and right boundary of the swept discs, [M, 2] each, or None where the tube folds.

    A boundary point is ``c + r u`` with ``u . t = -dr/ds``, the envelope of the circle family.
    """
    d = np.gradient(points, axis=0)
    ds = np.hypot(d[:, 0], d[:, 1])
    if np.any(ds <= 1e-9):
        return None
    t = d / ds[:, None]
    n = np.stack([-t[:, 1], t[:, 0]], axis=1)
    dr = np.clip(np.gradient(radii) / ds, -0.999, 0.999)
    cos = np.sqrt(1.0 - dr ** 2)
    base = points - (radii * dr)[:, None] * t
    left = base + (radii * cos)[:, None] * n
    right = base - (radii * cos)[:, None] * n
    for side in (left, right):  # a fold (bend radius below the half-width) makes a side run backwards
        if np.any(np.einsum("ij,ij->i", np.diff(side, axis=0), t[1:]) <= 0):
            return None
    return left, right


def _overlaps_itself(points: np.ndarray, radii: np.ndarray) -> bool:
    """Two parts of the tube, farther apart along it than their summed half-widths plus a pixel,
    come closer than that sum in the image (a coil or a crossing): its outline is no simple polygon."""
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))])
    # only pairs closer than the largest summed half-widths plus a pixel can touch: a tree finds them
    pairs = cKDTree(points).query_pairs(2 * float(radii.max()) + 1.0, output_type="ndarray")
    if not len(pairs):
        return False
    i, j = pairs.T
    reach = radii[i] + radii[j]
    apart = np.abs(s[i] - s[j]) > 2.0 * reach + 1.0
    return bool(np.any(apart & (np.hypot(*(points[i] - points[j]).T) < reach + 1.0)))


def _fx(xy: np.ndarray) -> np.ndarray:
    return np.round(xy * _ONE).astype(np.int32)


def _draw_tube(canvas: np.ndarray, pts: np.ndarray, rad: np.ndarray, color: int) -> None:
    """Fill one tube (canvas coordinates, supersampled px) into ``canvas``."""
    for i in (0, len(pts) - 1):
        cv2.circle(canvas, tuple(int(v) for v in _fx(pts[i])), int(round(rad[i] * _ONE)), color,
                   -1, cv2.LINE_8, _SHIFT)
    if len(pts) < 2:
        return
    # an outline that crosses itself would be filled even-odd: the overlap left as a hole
    env = None if _overlaps_itself(pts, rad) else _envelope(pts, rad)
    if env is not None:  # fast path: one polygon
        cv2.fillPoly(canvas, [_fx(np.concatenate([env[0], env[1][::-1]]))], color, cv2.LINE_8, _SHIFT)
        return
    # robust path: convex hull of every pair of consecutive discs
    d = np.diff(pts, axis=0)
    ln = np.hypot(d[:, 0], d[:, 1])
    for i in range(len(d)):
        cv2.circle(canvas, tuple(int(v) for v in _fx(pts[i])), int(round(rad[i] * _ONE)), color,
                   -1, cv2.LINE_8, _SHIFT)
        if ln[i] <= abs(rad[i + 1] - rad[i]):
            continue
        t = d[i] / ln[i]
        n = np.array([-t[1], t[0]])
        a = (rad[i] - rad[i + 1]) / ln[i]
        up, um = a * t + np.sqrt(1 - a * a) * n, a * t - np.sqrt(1 - a * a) * n
        quad = np.array([pts[i] + rad[i] * up, pts[i + 1] + rad[i + 1] * up,
                         pts[i + 1] + rad[i + 1] * um, pts[i] + rad[i] * um])
        cv2.fillConvexPoly(canvas, _fx(quad), color, cv2.LINE_8, _SHIFT)


def body_coverage(centerlines: Sequence[np.ndarray], radii: Sequence[np.ndarray | float],
                  shape: tuple[int, int], supersample: int = 4, step: float = 1.0) -> np.ndarray:
    """Anti-aliased silhouette of a union of tapered tubes with round caps.

    Parameters
    ----------
    centerlines : sequence of float arrays [M, 2]
        Centrelines (x, y) in pixels, pixel ``img[r, c]`` centred at (c, r). ``M = 1`` draws a disc.
    radii : sequence of float arrays [M] (or scalars)
        Half-width along each centreline, pixels.
    shape : (H, W)
        Frame size.
    supersample : int
        Sub-pixels per pixel and axis (at most 15); coverage is quantised to ``1 / supersample**2``.
    step : float
        Vertex spacing used for drawing, pixels (dense centrelines are decimated to it).

    Returns
    -------
    float32 [H, W] in [0, 1]: fraction of each pixel inside the body.
    """
    h, w = shape
    S = int(supersample)
    if not 1 <= S <= 15:
        raise ValueError(f"supersample must be 1..15, got {supersample}")
    tubes = []
    for c, r in zip(centerlines, radii):
        c = np.asarray(c, dtype=np.float64).reshape(-1, 2)
        r = np.broadcast_to(np.asarray(r, dtype=np.float64), (len(c),))
        good = np.isfinite(c).all(axis=1) & np.isfinite(r)
        if good.any():
            tubes.append(_decimate(c[good], r[good], step))
    out = np.zeros((h, w), np.float32)
    if not tubes:
        return out
    lo = np.min([(c - r[:, None]).min(axis=0) for c, r in tubes], axis=0)
    hi = np.max([(c + r[:, None]).max(axis=0) for c, r in tubes], axis=0)
    x0, y0 = max(int(np.floor(lo[0])) - 1, 0), max(int(np.floor(lo[1])) - 1, 0)
    x1, y1 = min(int(np.ceil(hi[0])) + 2, w), min(int(np.ceil(hi[1])) + 2, h)
    if x1 <= x0 or y1 <= y0:
        return out
    canvas = np.zeros(((y1 - y0) * S, (x1 - x0) * S), np.uint8)
    origin = np.array([x0, y0], np.float64)
    for c, r in tubes:
        # original (x, y) -> supersampled canvas coordinates (sub-pixel centres at integers); OpenCV's
        # scan conversion includes pixels whose centre lies on the edge, hence the half-sub-pixel shrink.
        _draw_tube(canvas, (c - origin + 0.5) * S - 0.5, np.maximum(r * S - 0.5, 0.0), S * S)
    small = cv2.resize(canvas, (x1 - x0, y1 - y0), interpolation=cv2.INTER_AREA)
    out[y0:y1, x0:x1] = small.astype(np.float32) / (S * S)
    return out


def tube_area(radius: np.ndarray, s: np.ndarray) -> float:
    """Analytic area of a tube without folds: ``2 * int r ds`` plus the two half-disc caps, px^2.

    Parameters
    ----------
    radius : [M] half-width, px;  s : [M] arc length, px.
    """
    return float(np.trapezoid(2.0 * radius, s) + 0.5 * np.pi * (radius[0] ** 2 + radius[-1] ** 2))


# ---------------------------------------------------------------------------------------------- frames

@functools.lru_cache(maxsize=8)
def _static_layers(shape: tuple[int, int], style: Style) -> tuple[np.ndarray, np.ndarray]:
    """Illumination field [H, W] (mean 1) and background reflectance [H, W], grey levels."""
    h, w = shape
    y, x = np.mgrid[0:h, 0:w].astype(np.float32)
    a = np.deg2rad(style.gradient_angle)
    ramp = (x / max(w - 1, 1) - 0.5) * np.cos(a) + (y / max(h - 1, 1) - 0.5) * np.sin(a)
    ramp /= max(float(np.ptp(ramp)), 1e-6)
    illum = (1.0 + style.gradient * ramp).astype(np.float32)
    rng = np.random.default_rng(style.texture_seed)
    coarse = rng.standard_normal((max(h // 24, 2) + 2, max(w // 24, 2) + 2)).astype(np.float32)
    tex = cv2.resize(coarse, (w, h), interpolation=cv2.INTER_CUBIC)
    tex = (tex - tex.mean()) / max(float(tex.std()), 1e-6)
    bg = (style.background + style.texture * tex).astype(np.float32)
    illum.setflags(write=False)
    bg.setflags(write=False)
    return illum, bg


def compose_frame(coverage: np.ndarray, style: Style, rng: np.random.Generator) -> np.ndarray:
    """Render one grey frame from a body coverage map.

    ``frame = blur(illumination * (background * (1 - a) + body * a)) + noise``, where ``a`` is the
    coverage (opaque) or, with ``style.transparent``, the coverage times a thickness-like opacity
    (blurred coverage: faint at the edges, full in the thick middle).

    Parameters
    ----------
    coverage : float [H, W] in [0, 1]
    style : Style
    rng : numpy Generator; one integer per frame seeds the sensor noise (OpenCV's RNG of this thread).

    Returns
    -------
    uint8 [H, W]
    """
    cov = np.asarray(coverage, np.float32)
    illum, bg = _static_layers(cov.shape, style)
    a = cov
    if style.transparent:
        sigma = max(2.0, 2.5 * style.blur_sigma)
        a = cov * (0.2 + 0.8 * cv2.GaussianBlur(cov, (0, 0), sigma) ** 2)
    img = illum * (bg + (style.body - bg) * a)
    if style.blur_sigma > 0:
        img = cv2.GaussianBlur(img, (0, 0), style.blur_sigma)
    if style.noise_sigma > 0:  # OpenCV's generator (4x faster than NumPy's), seeded from ``rng``
        noise = np.empty(img.shape, np.float32)
        cv2.setRNGSeed(int(rng.integers(2 ** 31)))
        cv2.randn(noise, 0.0, float(style.noise_sigma))
        img = img + noise
    out = np.clip(np.rint(img), 0, 255).astype(np.uint8)
    if style.jpeg_quality is not None:
        ok, buf = cv2.imencode(".jpg", out, [cv2.IMWRITE_JPEG_QUALITY, int(style.jpeg_quality)])
        out = cv2.imdecode(buf, cv2.IMREAD_GRAYSCALE)
    return out


# ----------------------------------------------------------------------------------------------- files


def render_video(path, frames: Iterable[tuple[Sequence[np.ndarray], Sequence[np.ndarray]]],
                 shape: tuple[int, int], style: Style, fps: float, seed,
                 supersample: int = 4) -> Path:
    """Render tubes frame by frame into a video; returns the path written.

    Parameters
    ----------
    frames : iterable of (centerlines, radii), one item per frame, as :func:`body_coverage` takes them.
    shape : (H, W).
    seed : int or sequence of ints (``np.random.default_rng``), seeds the per-frame sensor noise.
    """
    rng = np.random.default_rng(seed)
    with VideoWriter(path, fps, (shape[1], shape[0])) as vw:
        for cls, rs in frames:
            vw.write(compose_frame(body_coverage(cls, rs, shape, supersample), style, rng))
    return vw.path


# -------------------------------------------------------------------------------------------- geometry

def case_setup(quick: bool, n_frames, full_frames: int, quick_frames: int, seed: int):
    """Frame size, frame count and random generator shared by the animal cases.

    Returns (width, height, n, rng): 640 x 480 (320 x 240 in quick mode), ``n_frames`` or the case's
    default for the mode, and ``np.random.default_rng(seed)``.
    """
    width, height = (320, 240) if quick else (640, 480)
    n = int(n_frames or (quick_frames if quick else full_frames))
    return width, height, n, np.random.default_rng(seed)


def curve_from_angles(origin: np.ndarray, theta: np.ndarray, ds: float) -> np.ndarray:
    """Integrate tangent angles into an inextensible curve (trapezoidal rule).

    Parameters
    ----------
    origin : [..., 2] start point (x, y), px.
    theta : [..., M] tangent angle at each of M points, radians from +x (y down, so positive turns
        clockwise on screen).
    ds : float (or array broadcastable to [..., 1, 1]), arc-length spacing, px.

    Returns
    -------
    [..., M, 2] points, ``ds`` apart along the curve.
    """
    u = np.stack([np.cos(theta), np.sin(theta)], axis=-1)
    seg = 0.5 * (u[..., 1:, :] + u[..., :-1, :]) * ds
    zero = np.zeros(seg.shape[:-2] + (1, 2))
    return np.asarray(origin)[..., None, :] + np.concatenate([zero, np.cumsum(seg, axis=-2)], axis=-2)


def smooth_noise(rng: np.random.Generator, n: int, corr: float, size: int | tuple = ()) -> np.ndarray:
    """Smooth zero-mean unit-variance random signal(s) over n samples, correlation length ``corr``.

    Returns [*size, n].
    """
    size = (size,) if isinstance(size, int) else tuple(size)
    pad = int(4 * corr) + 1
    x = rng.standard_normal(size + (n + 2 * pad,))
    k = np.exp(-0.5 * (np.arange(-pad, pad + 1) / max(corr, 1e-6)) ** 2)
    y = np.apply_along_axis(lambda v: np.convolve(v, k, mode="valid"), -1, x)
    return (y / np.sqrt(np.sum(k ** 2)))[..., :n]


def smoothstep(x: np.ndarray) -> np.ndarray:
    """C1 ramp from 0 (x <= 0) to 1 (x >= 1)."""
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def write_case(outdir, name: str, centerlines: np.ndarray, radius: np.ndarray, basal: np.ndarray,
               shape: tuple[int, int], style: Style, fps: float, seed: int, meta: dict,
               extra=None) -> dict:
    """Render a case and write ``video.mp4``, ``truth.npz``, ``meta.json`` into ``outdir``.

    Parameters
    ----------
    centerlines : [frames, arms, M, 2] ground truth, px;  radius : [frames, arms, M], px.
    basal : [frames, 2], px.
    shape : (H, W);  style : Style;  fps : float;  seed : the case's seed (recorded in the meta; the
        sensor noise uses the derived stream ``[seed, 1]``).
    meta : case-specific metadata (parameters, ``skeletonize``, ...), merged into the common fields.
    extra : optional callable ``frame -> (centerlines, radii)`` of further tubes drawn but not part of
        the truth (e.g. the brittle star's disc).

    Returns
    -------
    The metadata dict written to ``meta.json``.
    """
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)

    def frames():
        for i in range(len(centerlines)):
            cls, rs = list(centerlines[i]), list(radius[i])
            if extra is not None:
                ec, er = extra(i)
                cls, rs = cls + list(ec), rs + list(er)
            yield cls, rs

    video = render_video(out / "video.mp4", frames(), shape, style, fps, [int(seed), 1])  # own stream
    save_truth(out / "truth.npz", centerlines, radius, basal, fps)
    full = {"generator": f"sss.synth.{name}", "seed": int(seed), "fps": float(fps),
            "frame_size": [int(shape[1]), int(shape[0])], "n_frames": int(len(centerlines)),
            "arms": int(centerlines.shape[1]), "video": video.name, "style": style}
    full.update(meta)
    full = json.loads(json.dumps(full, default=jsonable))
    write_meta(out / "meta.json", full)
    return full
