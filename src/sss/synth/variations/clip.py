"""A recording's frames, rendered one at a time: the body's silhouette, the floors and backgrounds, the
light, the clean and the recorded frames; and the clip written as a user would have it, and read back."""
from __future__ import annotations

import functools
from pathlib import Path
from typing import Iterator

import cv2
import numpy as np
from scipy.spatial import cKDTree

from ..files import VideoWriter
from ..render import Style, _static_layers, body_coverage, curve_from_angles, smoothstep
from .recording import (BRIGHT_FLOOR, BRIGHT_INK, EDGE_SHADE, FLOOR, FPS, GREY_GREEN, INK, ORANGE, Pose,
                        Recording, arena_size, dish_radius, frame_layout, pose, wall_width)

# ------------------------------------------------------------------------------------------ frames


def body_alpha(body: Pose | None, shape: tuple[int, int]) -> np.ndarray:
    """float32 [H, W] in [0, 1]: how much of the ink each pixel shows. The anti-aliased silhouette of
    the tube times the contrast of its nearest centreline point, lighter towards the edges by up to
    :data:`EDGE_SHADE` (a round body), and the eyes at full ink."""
    alpha = np.zeros(shape, np.float32)
    if body is None:
        return alpha
    cover = body_coverage([body.centreline], [body.radius], shape)
    rows, cols = np.nonzero(cover)
    distance, nearest = cKDTree(body.centreline).query(np.column_stack([cols, rows]))
    depth = np.sqrt(np.clip(1.0 - (distance / body.radius[nearest]) ** 2, 0.0, 1.0))
    alpha[rows, cols] = cover[rows, cols] * body.contrast[nearest] * (1.0 - EDGE_SHADE + EDGE_SHADE * depth)
    if body.eyes:
        eyes = body_coverage([c[None] for c, _ in body.eyes], [r for _, r in body.eyes], shape)
        alpha = np.maximum(alpha, eyes)
    return alpha


def style_of(rec: Recording) -> Style:
    """The renderer's Style for the recording's floor: its grey level, the ink, the gradient, a smooth
    texture (2 grey levels), noise and blur."""
    bright = rec.polarity == "bright"
    return Style(background=BRIGHT_FLOOR if bright else FLOOR, body=BRIGHT_INK if bright else INK,
                 gradient=rec.gradient, texture=2.0, noise_sigma=rec.noise, blur_sigma=rec.blur,
                 texture_seed=rec.seed)


def _blurred_noise(rng: np.random.Generator, shape, sigma: float) -> np.ndarray:
    """Static white noise [H, W] blurred by ``sigma`` px, scaled to unit standard deviation."""
    grain = cv2.GaussianBlur(rng.standard_normal(shape).astype(np.float32), (0, 0), sigma)
    return grain / max(float(grain.std()), 1e-6)


def _agar_tracks(rng: np.random.Generator, shape) -> np.ndarray:
    """[H, W]: old worm tracks in agar, grooves a little darker or lighter than the floor (grey levels)."""
    H, W = shape
    tracks = np.zeros(shape, np.float32)
    for _ in range(int(30 * H * W / (320 * 240))):
        heading = np.cumsum(rng.normal(0, 0.12, 120)) + rng.uniform(0, 2 * np.pi)
        points = curve_from_angles(rng.uniform([0, 0], [W, H]), heading, 2.5)
        cv2.polylines(tracks, [np.round(points * 16).astype(np.int32)], False, float(rng.choice([-1, 1]) *
                      rng.uniform(5, 12)), int(rng.integers(2, 6)), cv2.LINE_AA, 4)
    return cv2.GaussianBlur(tracks, (0, 0), 1.2) + 2.0 * _blurred_noise(rng, shape, 0.8)


def _clutter(rng: np.random.Generator, shape, channels: int) -> np.ndarray:
    """[H, W, channels]: a cluttered plate, blobs and streaks of other shades (grey levels, +-30)."""
    H, W = shape
    out = np.zeros((H, W, channels), np.float32)
    for _ in range(int(60 * H * W / (320 * 240))):
        centre = tuple(int(v) for v in rng.uniform([0, 0], [W, H]))
        axes = tuple(int(v) for v in rng.uniform(3, 18, 2))
        shade = rng.uniform(-30, 30) + rng.uniform(-8, 8, channels)
        cv2.ellipse(out, centre, axes, float(rng.uniform(0, 180)), 0, 360, tuple(float(v) for v in shade), -1,
                    cv2.LINE_AA)
    return cv2.GaussianBlur(out, (0, 0), 1.5).reshape(H, W, channels)


@functools.lru_cache(maxsize=4)
def floor_layers(rec: Recording) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(illumination [H, W] (mean 1), floor [H, W, C] grey levels, ink [C] grey levels) of the
    recording's static scene, C = 3 (B, G, R) for colour, else 1 (cached: do not write into them)."""
    shape, offset = frame_layout(rec)
    style = style_of(rec)
    illumination, floor = _static_layers(shape, style)
    rng = np.random.default_rng([rec.seed, 2])
    if rec.colour:
        texture = (floor - style.background) / style.texture
        floor = np.array(GREY_GREEN, np.float32) + 6.0 * texture[..., None] + _clutter(rng, shape, 3)
        return _read_only(illumination, floor, np.array(ORANGE, np.float32))
    floor = np.array(floor, np.float32)
    H, W = shape
    aw, ah = arena_size(rec)
    dark = 35.0 if rec.polarity == "dark" else 5.0
    if rec.background == "grainy":
        floor = floor + 8.0 * _blurred_noise(rng, shape, 1.0)
    elif rec.background == "agar":
        floor = floor + _agar_tracks(rng, shape)
    elif rec.background == "clutter":
        floor = floor + _clutter(rng, shape, 1)[..., 0]
    elif rec.background == "chambers":  # thin dark lines: the arena and the chambers round it
        lines = np.zeros(shape, np.float32)
        x0, y0 = offset
        for x in (x0 - 1.5, x0 + aw + 0.5):
            cv2.line(lines, (int(x * 16), 0), (int(x * 16), H * 16), 1.0, 2, cv2.LINE_AA, 4)
        for y in (y0 - 1.5, y0 + ah + 0.5):
            cv2.line(lines, (0, int(y * 16)), (W * 16, int(y * 16)), 1.0, 2, cv2.LINE_AA, 4)
        floor = floor * (1 - lines) + 70.0 * lines
    elif rec.background == "walls":  # dark side walls with a soft inner edge
        x = np.arange(W, dtype=np.float32)
        inside = smoothstep((np.minimum(x, W - 1 - x) - wall_width(rec) + 3) / 6.0).astype(np.float32)
        floor = floor * inside[None, :] + dark * (1 - inside[None, :])
    elif rec.background == "rim":  # a dish: the dark plate outside, a bright meniscus just inside the rim
        y, x = np.mgrid[0:H, 0:W].astype(np.float32)
        r = np.hypot(x - (offset[0] + aw / 2), y - (offset[1] + ah / 2))
        radius = dish_radius(rec)
        inside = smoothstep((radius - r) / 3.0).astype(np.float32)
        meniscus = 25.0 * np.exp(-0.5 * ((r - radius + 4) / 2.0) ** 2)
        floor = (floor + meniscus) * inside + dark * (1 - inside)
    return _read_only(illumination, floor[..., None], np.array([style.body], np.float32))


def _read_only(*arrays: np.ndarray) -> tuple:
    for array in arrays:
        array.setflags(write=False)
    return arrays


def light_of(rec: Recording, frame: float, shape) -> np.ndarray | float:
    """The frame's light on top of the static illumination: its flicker gain and, for ``projected``,
    a grating (period 48 px, +-15 %) moving 1.6 px a frame; a scalar or [H, W]."""
    gain = 1.0
    if rec.flicker:
        gain += rec.flicker * (2 * np.random.default_rng([rec.seed, 3, int(frame)]).random() - 1)
    if rec.background == "projected":
        H, W = shape
        x = np.arange(W, dtype=np.float32)[None, :] * 0.94 + np.arange(H, dtype=np.float32)[:, None] * 0.34
        gain = gain * (1.0 + 0.15 * np.sin(2 * np.pi * (x - 1.6 * frame) / 48.0)).astype(np.float32)
    return gain


def clean_frame(rec: Recording, frame: int, with_body: bool = True) -> np.ndarray:
    """The noiseless frame ``frame`` of the clip, float32 [H, W] (or [H, W, 3] BGR for colour), grey
    levels: ``light * (floor * (1 - a) + ink * a)``, blurred (sigma 6 px on a blurred opening);
    interlaced from two fields. ``with_body=False``: the same frame without the body."""
    shape, _ = frame_layout(rec)
    illumination, floor, ink = floor_layers(rec)
    opening = rec.empty_start <= frame < rec.empty_start + rec.blurred_opening
    blur = 6.0 if opening else rec.blur

    def field_at(time: float) -> np.ndarray:
        a = body_alpha(pose(rec, time) if with_body else None, shape)[..., None]
        image = (illumination * light_of(rec, time, shape))[..., None] * (floor * (1 - a) + ink * a)
        if blur > 0:
            image = cv2.GaussianBlur(image, (0, 0), blur).reshape(image.shape)
        return image

    image = field_at(float(frame))
    if rec.interlace:
        image[1::2] = field_at(frame + 0.5)[1::2]
    return image if rec.colour else image[..., 0]


#: a 4 x 4 ordered-dither (Bayer) matrix, thresholds in (0, 1)
BAYER = (np.array([[0, 8, 2, 10], [12, 4, 14, 6], [3, 11, 1, 9], [15, 7, 13, 5]], np.float32) + 0.5) / 16


def recorded_frame(rec: Recording, clean: np.ndarray, frame: int) -> np.ndarray:
    """uint8 frame as the camera gives it: ``clean`` plus sensor noise (seeded per frame), rounded,
    or quantised to 16 grey levels with the ordered dither."""
    rng = np.random.default_rng([rec.seed, 1, frame])
    image = clean + rec.noise * rng.standard_normal(clean.shape, dtype=np.float32)
    if rec.dither:
        step = 17.0
        H, W = image.shape[:2]
        threshold = np.tile(BAYER, (H // 4 + 1, W // 4 + 1))[:H, :W].reshape((H, W) + (1,) * (image.ndim - 2))
        image = np.floor(image / step + threshold) * step
    return np.clip(np.rint(image), 0, 255).astype(np.uint8)


def frames(rec: Recording) -> Iterator[np.ndarray]:
    """The clip's frames, uint8 [H, W] (or [H, W, 3] BGR), one at a time."""
    for k in range(rec.clip_frames):
        yield recorded_frame(rec, clean_frame(rec, k), k)


# ------------------------------------------------------------------------------------------- files


def write_recording(rec: Recording, folder) -> Path:
    """Write the clip as a user would have it; returns what to give ``sss skeletonize``: an image
    folder (``png``, ``jpg`` at ``quality``) or a video file (``mp4v`` MPEG-4; ``mjpg`` MJPEG AVI at
    ``quality``). Frames are rendered and written one at a time."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    quality = int(rec.quality or 95)
    if rec.container in ("png", "jpg"):
        images = folder / "frames"
        images.mkdir(exist_ok=True)
        options = [cv2.IMWRITE_JPEG_QUALITY, quality] if rec.container == "jpg" else []
        for k, image in enumerate(frames(rec)):
            if not cv2.imwrite(str(images / f"{k:04d}.{rec.container}"), image, options):
                raise OSError(f"cannot write frame {k} into {images}")
        return images
    (H, W), _ = frame_layout(rec)
    if rec.container == "mp4v":
        with VideoWriter(folder / "video.mp4", FPS, (W, H)) as writer:
            for image in frames(rec):
                writer.write(image)
        return writer.path
    path = folder / "video.avi"
    writer = cv2.VideoWriter(str(path), cv2.CAP_OPENCV_MJPEG, cv2.VideoWriter_fourcc(*"MJPG"), FPS, (W, H), True)
    if not writer.isOpened():
        raise OSError(f"OpenCV cannot write an MJPEG AVI at {path}")
    writer.set(cv2.VIDEOWRITER_PROP_QUALITY, quality)
    try:
        for image in frames(rec):
            writer.write(image if image.ndim == 3 else cv2.cvtColor(image, cv2.COLOR_GRAY2BGR))
    finally:
        writer.release()
    return path


def read_back(path) -> Iterator[np.ndarray]:
    """The frames of a written clip as the file holds them, uint8 [H, W, 3] BGR (an image folder's in
    name order, a video's through OpenCV)."""
    path = Path(path)
    if path.is_dir():
        for file in sorted(path.iterdir()):
            image = cv2.imread(str(file), cv2.IMREAD_COLOR)
            if image is not None:
                yield image
        return
    capture = cv2.VideoCapture(str(path), cv2.CAP_FFMPEG)
    try:
        while True:
            ok, image = capture.read()
            if not ok:
                return
            yield image
    finally:
        capture.release()
