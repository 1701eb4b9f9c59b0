"""A crawling worm that turns into itself: omega turns, delta turns and coils, with ground truth
(issue 29's bodies that touch).

The worm (ends alike: the robustness grid's ``worm`` body, uniform width, both ends rounded, one
uniform dark grey on a lighter floor with camera noise) crawls in its own track: its head moves along
a path at a constant speed and every body point follows the same path, so the body wave the path
carries runs from head to tail as the worm moves forward. The path is integrated from its curvature
(:func:`track_curvature`): a body wave (a sine of the path's arc length, with a gentle drift) on the
crawling stretches and, at each turn, arcs of known angle and radius in place of the wave:

- ``omega``: the head bends back round a tight loop, its side touching the mid-body at the loop's
  neck, and the worm crawls off the way it came (a reversal of about 150 degrees);
- ``delta``: a deeper bend, the head swinging over the body and crossing it, crawling off at right
  angles to where it came from;
- ``coil``: the body winds one and a half times round a spiral, the inner lap lying along the outer
  one, then crawls out over it.

A turn's path is a loop shorter than the body, so while the body runs through the loop it touches or
crosses itself: :func:`self_contact` finds it from the truth alone (two body points farther apart along
the body than :data:`CONTACT_SEPARATION` widths that lie closer in the image than the sum of their
half-widths plus :data:`CONTACT_MARGIN`).

:func:`truth` gives per frame the true centreline (head first, :data:`M` points, px), the half-width,
``contact`` and the turn under way, in the dict :func:`sss.synth.variations.scoring.score_run` scores
against; :func:`frame` renders one frame with the grid's silhouette (:func:`~.variations.clip.body_alpha`),
floor and noise (:func:`~.variations.clip.recorded_frame`); :func:`write_clip` writes the clip as an
image folder ``sss skeletonize`` reads. Everything is deterministic given the worm's seed.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from ..curve import arc_length
from .render import _static_layers, curve_from_angles
from .variations.clip import body_alpha, recorded_frame, style_of
from .variations.recording import HEAD, INK, M, Pose, Recording, radius_profile, resample

#: body points farther apart along the body than this many body widths that are close in the image touch
CONTACT_SEPARATION = 3.0
#: how close two such points may come beyond touching (the sum of their half-widths) to count, px
CONTACT_MARGIN = 1.5
#: the path's sampling step, px
STEP = 0.25
#: the smallest frame, (H, W) px (the robustness grid's arenas')
MIN_FRAME = (240, 320)
#: each turn as arcs (turn angle degrees, positive clockwise on screen, y down; radius as a fraction of the
#: body length; 0 for a straight stretch whose length is then the second number)
TURNS = {
    "omega": ((230.0, 0.09), (0.0, 0.15), (-80.0, 0.09)),
    "delta": ((285.0, 0.075), (0.0, 0.25)),
    "coil": ((180.0, 0.115), (180.0, 0.095), (180.0, 0.075), (-70.0, 0.10), (0.0, 0.30)),
}
TURN_KINDS = tuple(TURNS)


@dataclass(frozen=True)
class CoilingWorm:
    """One generated clip of a crawling worm and its turns.

    Attributes
    ----------
    turns : the turns it makes, in order, each one of :data:`TURN_KINDS` (empty: a plain crawl).
    frames : frames of the clip.
    length : body length, px.
    width : factor on the grid worm's half-width (0.038 of the length in the middle).
    speed : px per frame the head moves along its path.
    wavelength : the body wave's wavelength along the path, a fraction of the length.
    amplitude : the body wave's tangent-angle amplitude, radians.
    drift : the path's mean curvature on the crawling stretches, 1/px (a gentle arc).
    lead : path the head crawls before the first turn, and between the tail leaving one turn's loop
        and the next turn, a fraction of the length.
    noise, blur, gradient : the camera's noise (grey levels), blur (px) and the light's gradient, as in
        the robustness grid's :class:`~.variations.recording.Recording`.
    seed : seeds the starting heading, the wave's phase, the floor's texture and the noise.
    """

    turns: tuple = ("omega",)
    frames: int = 200
    length: float = 100.0
    width: float = 1.0
    speed: float = 1.5
    wavelength: float = 0.65
    amplitude: float = 0.55
    drift: float = 0.002
    lead: float = 0.6
    noise: float = 3.0
    blur: float = 0.8
    gradient: float = 0.1
    seed: int = 0

    def __post_init__(self):
        unknown = [turn for turn in self.turns if turn not in TURNS]
        if unknown or self.frames < 1 or self.length <= 0 or self.speed < 0:
            raise ValueError(f"CoilingWorm: turns among {TURN_KINDS} (got {unknown}), frames >= 1, length > 0, "
                             "speed >= 0")

    @property
    def look(self) -> Recording:
        """The robustness grid's recording whose body profile, floor, ink and noise the clip takes."""
        return Recording(base="worm", length=self.length, width=self.width, faint=1.0, noise=self.noise,
                         blur=self.blur, gradient=self.gradient, seed=self.seed)


# ------------------------------------------------------------------------------------------ the path


def turn_curvature(kind: str, length: float) -> tuple[np.ndarray, float]:
    """The curvature [n] (1/px, one value per :data:`STEP` of path) of a turn's arcs, and their total
    turn angle, radians."""
    pieces = []
    for angle, size in TURNS[kind]:
        if angle == 0.0:
            pieces.append(np.zeros(int(round(size * length / STEP))))
        else:
            radius = size * length
            steps = int(round(abs(math.radians(angle)) * radius / STEP))
            pieces.append(np.full(steps, math.copysign(1 / radius, angle)))
    curvature = np.concatenate(pieces)
    return curvature, float(np.sum(curvature) * STEP)


def track_curvature(worm: CoilingWorm) -> tuple[np.ndarray, list[tuple[str, float, float]]]:
    """The path's curvature [n] (1/px, every :data:`STEP` px from the tail's start) and the turns on it,
    (kind, first, last) in px of path.

    Crawling stretches carry the body wave ``amplitude * 2 pi / wavelength * sin(2 pi s / wavelength +
    phase)`` plus the drift, faded out over a fifth of a wavelength at each turn (the turn's own arcs
    replace it). A stretch that leads into a turn has its wave's phase 0 where the turn starts, so a
    turn's shape (where the head meets the body) is the same whatever the seed; the phase of the plain
    crawl's and the last stretch's wave comes from the seed. The curvature is smoothed over 2 px so the
    path bends without kinks."""
    L = worm.length
    k = 2 * np.pi / (worm.wavelength * L)
    seeded = np.random.default_rng([worm.seed, 4]).uniform(0, 2 * np.pi)
    lead = int(round(worm.lead * L / STEP))
    stretches = [int(round((L + 4) / STEP)) + lead] + [int(round(L / STEP)) + lead] * len(worm.turns)
    needed = int(math.ceil((L + 4 + worm.speed * worm.frames + L) / STEP))  # the body's reach on the last frame
    turn, crawling, wave, turns, n = [], [], [], [], 0
    for i, size in enumerate(stretches):
        arcs = turn_curvature(worm.turns[i], L)[0] if i < len(worm.turns) else np.zeros(0)
        if i == len(stretches) - 1:
            size = max(size, needed - n)
        s = np.arange(size) * STEP
        wave.append(np.sin(k * (s - s[-1] - STEP)) if len(arcs) else np.sin(k * s + seeded))
        turn += [np.zeros(size), arcs]
        crawling += [np.ones(size), np.zeros(len(arcs))]
        wave.append(np.zeros(len(arcs)))
        if len(arcs):
            turns.append((worm.turns[i], (n + size) * STEP, (n + size + len(arcs)) * STEP))
        n += size + len(arcs)
    fade = _smooth(np.concatenate(crawling), 0.1 * worm.wavelength * L)
    curvature = fade * (worm.amplitude * k * np.concatenate(wave) + worm.drift) + np.concatenate(turn)
    return _smooth(curvature, 2.0), turns


def _smooth(values: np.ndarray, sigma_px: float) -> np.ndarray:
    """values [n] (one per :data:`STEP`) smoothed by a Gaussian of ``sigma_px`` px (ends repeated)."""
    sigma = sigma_px / STEP
    radius = int(4 * sigma) + 1
    kernel = np.exp(-0.5 * (np.arange(-radius, radius + 1) / sigma) ** 2)
    return np.convolve(np.pad(values, radius, mode="edge"), kernel / kernel.sum(), mode="valid")


@functools.lru_cache(maxsize=8)
def _layout(worm: CoilingWorm) -> tuple[np.ndarray, tuple, tuple[int, int]]:
    """The path placed in the frame, its turns and the frame's (H, W): :func:`track`, :func:`frame_shape`."""
    curvature, turns = track_curvature(worm)
    heading = np.random.default_rng([worm.seed, 5]).uniform(0, 2 * np.pi)
    theta = heading + np.concatenate([[0.0], np.cumsum(0.5 * (curvature[1:] + curvature[:-1]) * STEP)])
    path = curve_from_angles(np.zeros(2), theta, STEP)
    used = path[: int(math.ceil((2 * worm.length + 4 + worm.speed * worm.frames) / STEP)) + 1]
    low, extent = used.min(axis=0), np.ptp(used, axis=0)
    W, H = np.maximum(extent + 2 * (0.1 * worm.length + 15.0), MIN_FRAME[::-1])
    W, H = 2 * int(math.ceil(W / 2)), 2 * int(math.ceil(H / 2))
    path = path - low + (np.array([W, H]) - extent) / 2
    path.setflags(write=False)
    return path, tuple(turns), (H, W)


def track(worm: CoilingWorm) -> tuple[np.ndarray, tuple]:
    """The path [n, 2] (px, one point per :data:`STEP`, starting where the tail starts) placed in the
    middle of the frame (:func:`frame_shape`), and its turns (kind, first, last px of path)."""
    path, turns, _ = _layout(worm)
    return path, turns


def frame_shape(worm: CoilingWorm) -> tuple[int, int]:
    """(H, W) of the frame: the bounding box of the body's reach over the clip with a margin of a tenth
    of the length plus 15 px round it, at least :data:`MIN_FRAME`, even sizes."""
    return _layout(worm)[2]


# ------------------------------------------------------------------------------------------ the truth


def centreline(worm: CoilingWorm, k: int) -> np.ndarray:
    """The true centreline [M, 2] (px, head first, equally spaced) on frame ``k``."""
    path, _ = track(worm)
    head = worm.length + 4.0 + worm.speed * k
    s = np.linspace(head, head - worm.length, 4 * M)
    along = np.arange(len(path)) * STEP
    return resample(np.column_stack([np.interp(s, along, path[:, 0]), np.interp(s, along, path[:, 1])]))


def half_width(worm: CoilingWorm) -> np.ndarray:
    """The half-width [M] px along the body (the grid worm's: uniform, both ends rounded alike)."""
    return radius_profile(worm.look, np.linspace(0.0, 1.0, M))


def self_contact(centre: np.ndarray, radius: np.ndarray, margin: float = CONTACT_MARGIN,
                 separation: float = CONTACT_SEPARATION) -> tuple[bool, float]:
    """Whether a body touches or crosses itself, and the smallest gap between its far-apart parts.

    Parameters
    ----------
    centre : [M, 2] centreline, px;  radius : [M] half-width, px.
    margin : px beyond touching that still counts;  separation : body widths (twice the greatest
        half-width) two points must lie apart along the body to count as different parts.

    Returns
    -------
    (contact, gap): ``gap`` is the smallest ``|p_i - p_j| - r_i - r_j`` px over the pairs farther apart
    along the body than ``separation`` widths (negative: the parts overlap; inf without such pairs);
    ``contact`` is ``gap < margin``.
    """
    s = arc_length(centre)
    far = np.abs(s[:, None] - s[None, :]) > separation * 2 * radius.max()
    if not far.any():
        return False, float("inf")
    gaps = np.hypot(*(centre[:, None, :] - centre[None, :, :]).transpose(2, 0, 1)) - radius[:, None] - radius[None, :]
    gap = float(gaps[far].min())
    return gap < margin, gap


def turn_under_way(worm: CoilingWorm, k: int) -> str:
    """The turn whose loop some of the body is in on frame ``k`` ("" for none)."""
    _, turns = track(worm)
    head = worm.length + 4.0 + worm.speed * k
    for kind, first, last in turns:
        if head >= first and head - worm.length <= last:
            return kind
    return ""


def truth(worm: CoilingWorm) -> dict:
    """The clip's ground truth, per frame, as :func:`sss.synth.variations.scoring.truth` gives it.

    Returns
    -------
    dict with ``centrelines`` float [F, M, 2] (px, head first), ``radius`` float [F, M] px, ``in_view``
    bool [F] (always true: the frame holds the whole path), ``length`` float [F] px, ``shape`` (H, W),
    ``ends_alike`` (True), ``contact`` bool [F] (:func:`self_contact`), ``gap`` float [F] px (its
    smallest gap) and ``turn`` [F] (:func:`turn_under_way`).
    """
    F = worm.frames
    radius = half_width(worm)
    centrelines = np.stack([centreline(worm, k) for k in range(F)])
    contact, gap = zip(*(self_contact(c, radius) for c in centrelines))
    return {"centrelines": centrelines, "radius": np.tile(radius, (F, 1)), "in_view": np.ones(F, bool),
            "length": np.array([arc_length(c)[-1] for c in centrelines]), "shape": frame_shape(worm),
            "ends_alike": True, "contact": np.array(contact, bool), "gap": np.array(gap),
            "turn": np.array([turn_under_way(worm, k) for k in range(F)])}


# ------------------------------------------------------------------------------------------ the frames


def clean_frame(worm: CoilingWorm, k: int) -> np.ndarray:
    """The noiseless frame ``k``, float32 [H, W] grey levels: ``light * (floor * (1 - a) + ink * a)``
    blurred, ``a`` the grid's silhouette (:func:`~.variations.clip.body_alpha`) at the head's contrast
    all along the body."""
    shape = frame_shape(worm)
    style = style_of(worm.look)
    illumination, floor = _static_layers(shape, style)
    body = Pose(centreline(worm, k), half_width(worm), np.full(M, HEAD))
    a = body_alpha(body, shape)
    image = illumination * (floor * (1 - a) + INK * a)
    return cv2.GaussianBlur(image, (0, 0), worm.blur) if worm.blur > 0 else image


def frame(worm: CoilingWorm, k: int) -> np.ndarray:
    """uint8 [H, W] frame ``k`` as the camera gives it (the grid's noise, seeded per frame)."""
    return recorded_frame(worm.look, clean_frame(worm, k), k)


def write_clip(worm: CoilingWorm, folder) -> Path:
    """Write the clip as an image folder (``folder/frames/0000.png`` ..., as the grid's
    :func:`~.variations.clip.write_recording` writes a ``png`` recording); returns the image folder,
    what to give ``sss skeletonize``."""
    images = Path(folder) / "frames"
    images.mkdir(parents=True, exist_ok=True)
    for k in range(worm.frames):
        if not cv2.imwrite(str(images / f"{k:04d}.png"), frame(worm, k)):
            raise OSError(f"cannot write frame {k} into {images}")
    return images


def through_turns(turns: tuple = ("omega",), **fields) -> CoilingWorm:
    """A worm (``fields`` as :class:`CoilingWorm` takes them) whose clip lasts until its tail has crawled
    ``lead`` lengths past its last turn's loop (a plain crawl: as long as one turn's clip would be)."""
    worm = CoilingWorm(turns=tuple(turns), **{key: value for key, value in fields.items() if key != "frames"})
    L = worm.length
    arcs = sum(len(turn_curvature(kind, L)[0]) * STEP for kind in (worm.turns or ("omega",)))
    reach = worm.lead * L + max(len(worm.turns), 1) * ((1 + worm.lead) * L) + arcs
    return CoilingWorm(turns=tuple(turns), frames=int(math.ceil(reach / max(worm.speed, 1e-6))),
                       **{key: value for key, value in fields.items() if key != "frames"})
