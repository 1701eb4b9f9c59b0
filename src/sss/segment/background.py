"""Background models: the body is where a frame differs from a background image (a median of frames,
a user's image, the floor seen through resting animals) or from OpenCV's adaptive mixture model (MOG2).

The difference images of :class:`MedianBackground` and :class:`TemporalBackground` can be offset
(``offset`` grey levels, the body above it): the floor's residual noise then lies on both sides of
its level, as in a grey frame, so the thresholds that measure the noise (hysteresis, adaptive) read
it right. Clipped at 0, half of the floor would be 0 and its spread would read as none, which makes
the noise itself body.
"""
from __future__ import annotations

import copy

import cv2
import numpy as np

from ..errors import InputError
from .levels import robust_stats


class MedianBackground:
    """A background image (the median of frames spread over the video, or a user's image file); the
    body is where a frame differs from it.

    The difference is signed by the body's polarity: a dark body is where the frame is darker than
    the background. So the ghost that a median leaves where the body often sat (the frame brighter
    than the background there) is not taken for the body. Calling gives uint8 with the body bright.
    """

    offset = 0

    def __init__(self, frames: list[np.ndarray], presmooth: float = 0.0, offset: int = 0):
        _check(frames, "median")
        self.raw = np.round(np.median(np.stack(frames), axis=0)).astype(np.int16)
        self.presmooth, self.image, self.offset = presmooth, smoothed(self.raw, presmooth), int(offset)

    def for_presmooth(self, presmooth: float) -> "MedianBackground":
        """This background for frames blurred by ``presmooth`` px (its image blurred so: a Gaussian blur
        of the static floor is the floor of the blurred frames)."""
        if presmooth == self.presmooth:
            return self
        other = copy.copy(self)
        other.presmooth, other.image = presmooth, smoothed(self.raw, presmooth)
        return other

    @classmethod
    def from_file(cls, path, shape, **kwargs) -> "MedianBackground":
        """The background image in file ``path`` (grey, or converted to grey), of frame ``shape`` (H, W)."""
        image = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
        if image is None:
            raise InputError(f"cannot read the background image {path} (a png, tif, jpg or bmp file)")
        if image.shape != tuple(shape):
            raise InputError(f"the background image {path} is {image.shape[1]}x{image.shape[0]} px but the frames "
                             f"(after the ROI) are {shape[1]}x{shape[0]}; crop it the same way")
        return cls([image], **kwargs)

    def polarity(self, gray: np.ndarray) -> str:
        """"dark" when the frame's strong differences from the background are mostly darker, else "bright"."""
        difference = gray.astype(np.int16) - self.image
        level = max(cv2.threshold(np.abs(difference).astype(np.uint8), 0, 255,
                                  cv2.THRESH_BINARY | cv2.THRESH_OTSU)[0], 1.0)
        return "dark" if np.count_nonzero(difference < -level) > np.count_nonzero(difference > level) else "bright"

    def __call__(self, gray: np.ndarray, polarity: str = "auto") -> np.ndarray:
        if gray.shape != self.image.shape:
            raise InputError(f"a frame of {gray.shape[1]}x{gray.shape[0]} px does not match the background "
                             f"({self.image.shape[1]}x{self.image.shape[0]}); all frames must have one size")
        difference = gray.astype(np.int16) - self.image
        if polarity == "dark":
            difference = -difference
        elif polarity != "bright":
            return np.clip(np.abs(difference), 0, 255).astype(np.uint8)
        return np.clip(difference + self.offset, 0, 255).astype(np.uint8)


class TemporalBackground(MedianBackground):
    """The floor seen through animals that rest: per pixel, a percentile over time of frames spread
    over the video, on the floor's side of the body's polarity (for a dark body on a bright floor the
    FLOOR_PERCENTILE-th percentile of brightness, so a pixel is floor when an animal leaves it for a
    tenth of the video; a median needs half, and the dish's larvae rest for two thirds of it). The
    floor's static structure (a dish's grain, scratches, uneven light) is then subtracted, and what
    remains is the body and the camera's noise.

    Each frame is shifted to the sample's median level first (the lamp's flicker moves the whole
    frame); the percentile is taken a band of rows at a time (float copies of a band, not of the
    whole sample) on the frames as read, then blurred by ``presmooth`` as the run blurs its frames (a
    blur of the static floor is the floor of the blurred frames; :meth:`for_presmooth` gives the
    same background for another blur). The difference is offset by OFFSET grey levels (the module)."""

    def __init__(self, frames: list[np.ndarray], polarity: str, presmooth: float = 0.0, offset: int | None = None):
        _check(frames, "temporal")
        if polarity not in ("dark", "bright"):
            raise InputError(f"a temporal background needs the body's polarity (dark or bright), got {polarity!r}")
        levels = [float(np.median(f[::4, ::4])) for f in frames]
        target = float(np.median(levels))
        stack = np.stack([np.clip(f.astype(np.int16) + int(round(target - level)), 0, 255).astype(np.uint8)
                          for f, level in zip(frames, levels)])
        q = FLOOR_PERCENTILE if polarity == "dark" else 100 - FLOOR_PERCENTILE
        self.raw = np.empty(stack.shape[1:], np.int16)
        for r in range(0, stack.shape[1], 64):
            self.raw[r:r + 64] = np.round(percentile(stack[:, r:r + 64], q))
        self.fixed_polarity, self.presmooth = polarity, presmooth
        self.image = smoothed(self.raw, presmooth)
        self.offset = OFFSET if offset is None else int(offset)

    def polarity(self, gray: np.ndarray) -> str:
        return self.fixed_polarity

    def __call__(self, gray: np.ndarray, polarity: str = "auto") -> np.ndarray:
        """The offset difference, saturated SATURATE robust standard deviations of the frame's
        residual noise above the floor: beyond that a pixel is body for every threshold, and how much
        darker a larva's eyes are than its tail must not set the level the tail has to pass (the
        hysteresis's faint level is a fraction of the core's contrast)."""
        out = super().__call__(gray, polarity)
        if polarity not in ("dark", "bright"):
            return out
        level, spread = robust_stats(out[::2, ::2])
        return np.minimum(out, np.uint8(min(level + SATURATE * spread, 255)))


class LightBackground(MedianBackground):
    """The floor's light without the floor's detail: the median of frames spread over the video
    (moving animals out), then a spatial median LIGHT_WIDTH of the frame's short side wide (the
    animals that rest, and whatever else is narrower than half of it, out), so that what is left is
    the light falling unevenly on the floor (a lamp to one side, vignetting). The frame less it is the
    body on an even floor, whether the body moves or rests.

    The outside of the arena (:func:`sss.segment.arena.find_arena_in`: a dark rim, the walls, the
    plastic between wells) is filled from the floor's edge before the spatial median, so that it does
    not darken the light near the rim. The median is taken at a quarter of the resolution (the light
    varies slowly). The difference is offset by ``offset`` grey levels, as a median's."""

    def __init__(self, frames: list[np.ndarray], presmooth: float = 0.0, offset: int = 0):
        from .arena import find_arena_in  # (the arena module imports nothing of this one)

        super().__init__(frames, presmooth, offset)  # the median (self.raw)
        median = self.raw.astype(np.uint8)
        arena = find_arena_in([median])
        self.raw = smooth_light(median, None if arena.kind == "frame" else arena.mask())
        self.image = smoothed(self.raw, presmooth)


def smooth_light(image: np.ndarray, inside: np.ndarray | None = None) -> np.ndarray:
    """int16 [H, W]: the spatial median of the uint8 ``image`` over a square LIGHT_WIDTH of its short
    side wide, taken at a quarter of the resolution, the pixels outside bool ``inside`` (None: none)
    first filled from the inside (OpenCV's inpainting)."""
    H, W = image.shape
    small_size = (max(1, W // 4), max(1, H // 4))
    small = cv2.resize(image, small_size, interpolation=cv2.INTER_AREA)
    if inside is not None and not inside.all():
        outside = cv2.resize(inside.view(np.uint8), small_size, interpolation=cv2.INTER_NEAREST) == 0
        if not outside.all():
            small = cv2.inpaint(small, outside.view(np.uint8), 3, cv2.INPAINT_TELEA)
    k = max(3, int(LIGHT_WIDTH * min(small.shape)) | 1)
    light = cv2.medianBlur(small, min(k, 255))
    return np.round(cv2.resize(light.astype(np.float32), (W, H), interpolation=cv2.INTER_LINEAR)).astype(np.int16)


class Mog2Background:
    """OpenCV's adaptive Gaussian-mixture background model (MOG2), primed on frames spread over the
    video (else its first outputs are all foreground); the body is bright in its output."""

    def __init__(self, frames: list[np.ndarray], history: int = 500):
        self.model = cv2.createBackgroundSubtractorMOG2(history=history, detectShadows=False)
        for _ in range(3):  # a few passes: a short video still gives the model its background
            for frame in frames:
                self.model.apply(frame, learningRate=-1)

    def polarity(self, gray: np.ndarray) -> str:
        return "bright"

    def __call__(self, gray: np.ndarray, polarity: str = "auto") -> np.ndarray:
        return self.model.apply(gray)


#: grey level the floor of an offset difference image lies at (the body above it, the noise around it)
OFFSET = 64
#: TemporalBackground: the percentile over time, on the floor's side, that is the floor
FLOOR_PERCENTILE = 90
#: TemporalBackground: the difference saturates this many noise sigmas above the floor (4 times the
#: default noise_sigmas: the hysteresis core needs 2 times, its faint level a quarter of the core's)
SATURATE = 12.0
#: LightBackground: the width of its spatial median, a fraction of the frame's short side: wider than
#: twice an animal's width (a 300 px larva is 40 px wide in a 480 px frame: 120 px), narrow enough
#: that the light is straight across it (its median is then the light at its centre)
LIGHT_WIDTH = 0.25


def percentile(stack: np.ndarray, q: float) -> np.ndarray:
    """``np.percentile(stack, q, axis=0)`` (linear, the same arithmetic), by a partial sort of the two
    order statistics it needs, along the contiguous last axis: faster on a stack of frames."""
    position = q / 100 * (len(stack) - 1)
    below = int(np.floor(position))
    above = min(below + 1, len(stack) - 1)
    ranked = _order_statistics(stack, below, above)
    if ranked is not None:
        a, b = (r.astype(np.float64) for r in ranked)
    else:
        ordered = np.partition(np.ascontiguousarray(np.moveaxis(stack, 0, -1)), sorted({below, above}), axis=-1)
        a, b = ordered[..., below].astype(np.float64), ordered[..., above].astype(np.float64)
    t = position - below
    return a + (b - a) * t if t < 0.5 else b - (b - a) * (1 - t)


def _order_statistics(stack: np.ndarray, below: int, above: int, most: int = 12):
    """The ``below``-th and ``above``-th smallest values along axis 0 of a uint8 ``stack`` (the same
    values a partition gives), when they are among the ``most`` largest or smallest: each frame
    passed through a sorted register of that many per-pixel extremes (elementwise max and min);
    None otherwise."""
    n = len(stack)
    if stack.dtype != np.uint8 or not n:
        return None
    top = n - below  # the below-th smallest is the top-th largest
    if top <= most:
        keep, pick, take = np.maximum, np.minimum, (top - 1, n - 1 - above)  # registers: largest first
    elif above + 1 <= most:
        keep, pick, take = np.minimum, np.maximum, (below, above)  # registers: smallest first
    else:
        return None
    size = max(take) + 1
    registers = [np.full(stack.shape[1:], 0 if keep is np.maximum else 255, np.uint8) for _ in range(size)]
    spare = np.empty(stack.shape[1:], np.uint8)
    for frame in stack:
        value = frame.copy()
        for register in registers:  # insert: the register keeps the extreme, the other goes on down
            keep(register, value, out=spare)
            pick(register, value, out=value)
            register[...] = spare
    return registers[take[0]], registers[take[1]]


def smoothed(image: np.ndarray, presmooth: float) -> np.ndarray:
    """``image`` blurred as a frame is before segmentation (rounded to int16: a background image)."""
    if presmooth:
        image = cv2.GaussianBlur(image.astype(np.float32), (0, 0), presmooth)
    return np.round(image).astype(np.int16)


def _check(frames, what):
    if not frames:
        raise InputError(f"the {what} background needs at least one frame")
    shapes = {f.shape for f in frames}
    if len(shapes) > 1:
        raise InputError(f"the {what} background needs frames of one size; the video has {sorted(shapes)}")
