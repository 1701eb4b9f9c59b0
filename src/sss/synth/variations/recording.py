"""The recordings of the grid and the body in them: :class:`Recording`, :class:`Cell`, :class:`Pose`,
the constants, the frame's layout, the paths a free body follows, its shape and its pose per frame."""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np

from ...curve import arc_length
from ..render import curve_from_angles, smoothstep

#: points of each true centreline
M = 400
#: grey levels (dark body): the floor, the darkest ink (the eyes), and the head's contrast as a fraction
#: of the ink's (the head is 0.8 * (200 - 25) = 140 grey levels darker than the floor)
FLOOR, INK, HEAD = 200.0, 25.0, 0.8
#: the same for a bright body on a dark floor
BRIGHT_FLOOR, BRIGHT_INK = 55.0, 230.0
#: how much lighter a body's edge is than its midline (a round body is thickest on its midline)
EDGE_SHADE = 0.3
#: arc-length fractions of the faint part (the tail's last stretch, short of its round tip)
FAINT_PART = (0.75, 0.95)
#: colour frames (B, G, R): an orange body on a grey-green plate of about the same grey level
ORANGE, GREY_GREEN = (40.0, 120.0, 235.0), (125.0, 150.0, 135.0)
#: frames per second written into video files
FPS = 25.0
BASES = ("larva", "worm", "eel", "arm")
BACKGROUNDS = ("plain", "grainy", "agar", "projected", "chambers", "walls", "rim", "clutter")
CONTAINERS = ("png", "jpg", "mp4v", "mjpg")
#: per base body: length px, head speed px/frame along its path, body-wave period in frames
BASE_DEFAULTS = {"larva": dict(length=100.0, speed=1.5, period=12.0),
                 "worm": dict(length=100.0, speed=1.0, period=0.0),
                 "eel": dict(length=180.0, speed=2.0, period=15.0),
                 "arm": dict(length=150.0, speed=0.0, period=30.0)}


@dataclass(frozen=True)
class Recording:
    """One generated clip: the body, its motion, the look of its frames and its file.

    Attributes
    ----------
    base : "larva", "worm", "eel" or "arm".
    frames : frames with the body (the clip has ``empty_start`` more before them).
    length : body length, px (None: the base's default, :data:`BASE_DEFAULTS`).
    width : factor on the base's half-width profile.
    faint : contrast of the faint part (the tail from 0.7 of the length on) as a fraction of the head's;
        the contrast fades from the head's over 0.35-0.7 of the length (1: no fading).
    noise : sensor noise, grey levels (Gaussian, per pixel and frame).
    blur : optical blur, px (Gaussian sigma).
    gradient : illumination change across the frame, a fraction (0.5: 50 % from one corner to the other).
    flicker : global brightness change per frame, a fraction (each frame's gain uniform in 1 +- flicker).
    background : one of :data:`BACKGROUNDS`.
    polarity : "dark" (a dark body on a bright floor) or "bright".
    colour : an orange body on a grey-green cluttered plate, BGR frames (grey levels nearly equal).
    motion : "free" (the head moves along a path) or "headfixed" (the head still, the tail beating).
    speed : px per frame the head moves along its path (None: the base's default).
    period : frames per body wave / tail beat (None: the base's default).
    empty_start : frames of the background alone before the body appears.
    leave : the body swims out of the frame (right) and comes back.
    blurred_opening : the first frames with a body that are heavily blurred (sigma 6 px).
    interlace : even rows show the body at t, odd rows at t + 0.5 (two fields).
    dither : frames quantised to 16 grey levels with an ordered (Bayer) dither.
    container : "png" or "jpg" (an image folder), "mp4v" (MPEG-4 video) or "mjpg" (MJPEG AVI).
    quality : JPEG quality of "jpg" and "mjpg" (None: 95).
    seed : seeds the noise, the textures and the flicker.
    """

    base: str = "larva"
    frames: int = 60
    length: float | None = None
    width: float = 1.0
    faint: float = 0.5
    noise: float = 3.0
    blur: float = 0.8
    gradient: float = 0.1
    flicker: float = 0.0
    background: str = "plain"
    polarity: str = "dark"
    colour: bool = False
    motion: str = "free"
    speed: float | None = None
    period: float | None = None
    empty_start: int = 0
    leave: bool = False
    blurred_opening: int = 0
    interlace: bool = False
    dither: bool = False
    container: str = "png"
    quality: int | None = None
    seed: int = 0

    def __post_init__(self):
        checks = [(self.base in BASES, f"base must be one of {BASES}"),
                  (self.background in BACKGROUNDS, f"background must be one of {BACKGROUNDS}"),
                  (self.container in CONTAINERS, f"container must be one of {CONTAINERS}"),
                  (self.polarity in ("dark", "bright"), "polarity must be dark or bright"),
                  (self.motion in ("free", "headfixed"), "motion must be free or headfixed"),
                  (self.frames >= 1 and self.empty_start >= 0, "frames >= 1, empty_start >= 0"),
                  (not (self.colour and self.container == "mp4v"), "colour clips are written as images")]
        for ok, what in checks:
            if not ok:
                raise ValueError(f"Recording: {what}")

    @property
    def body_length(self) -> float:
        return float(self.length if self.length is not None else BASE_DEFAULTS[self.base]["length"])

    @property
    def head_speed(self) -> float:
        return float(self.speed if self.speed is not None else BASE_DEFAULTS[self.base]["speed"])

    @property
    def wave_period(self) -> float:
        return float(self.period if self.period is not None else BASE_DEFAULTS[self.base]["period"])

    @property
    def clip_frames(self) -> int:
        """Frames of the clip: the empty ones, then the body's."""
        return self.empty_start + self.frames

    @property
    def ends_alike(self) -> bool:
        """Whether nothing tells the head from the tail (a worm): swaps count against the run's first
        ok frame instead of the truth's head."""
        return self.base == "worm"


@dataclass(frozen=True)
class Cell:
    """A named recording of the grid: ``axis`` is what differs from the base's default, ``value`` how."""

    name: str
    axis: str
    value: str
    recording: Recording

    @property
    def base(self) -> str:
        return self.recording.base


@dataclass
class Pose:
    """The body on one frame.

    Attributes
    ----------
    centreline : float [M, 2], (x, y) px, head (or the arm's fixed end) first, equally spaced.
    radius : float [M], half-width along it, px.
    contrast : float [M] in [0, 1], the body's darkness against the floor as a fraction of the ink's.
    eyes : list of (centre [2], radius px): discs drawn at full contrast (the larva's).
    """

    centreline: np.ndarray
    radius: np.ndarray
    contrast: np.ndarray
    eyes: list = field(default_factory=list)


# ------------------------------------------------------------------------------------------ geometry


def arena_size(rec: Recording) -> tuple[int, int]:
    """(W, H) px of the area the body moves in: at least 320 x 240, 1.6 x 1.2 body lengths (the arm
    hangs: 1.3 lengths high); even numbers."""
    length = rec.body_length
    width, height = max(320.0, 1.6 * length), max(240.0, (1.3 if rec.base == "arm" else 1.2) * length)
    return 2 * int(math.ceil(width / 2)), 2 * int(math.ceil(height / 2))


def frame_layout(rec: Recording) -> tuple[tuple[int, int], np.ndarray]:
    """((H, W) of the frame, (x, y) px of the arena's top-left corner in it).

    The frame is the arena, except around it: dark walls at the left and right (``walls``), a dish
    whose rim encloses the body's path (``rim``), or the neighbouring chambers (``chambers``, the
    arena being the middle one of a 3 x 3 grid, the outer ones cut by the frame's edge)."""
    W, H = arena_size(rec)
    if rec.background == "walls":
        wall = wall_width(rec)
        return (H, W + 2 * wall), np.array([wall, 0.0])
    if rec.background == "rim":
        side = 2 * int(math.ceil(dish_radius(rec) + 12))
        return (max(side, H), max(side, W)), np.array([(max(side, W) - W) / 2, (max(side, H) - H) / 2])
    if rec.background == "chambers":
        mx, my = int(0.25 * W), int(0.25 * H)
        return (H + 2 * my, W + 2 * mx), np.array([float(mx), float(my)])
    return (H, W), np.zeros(2)


def wall_width(rec: Recording) -> int:
    """Width of each dark side wall, px (a tenth of the arena's width)."""
    return int(round(0.1 * arena_size(rec)[0]))


def path_margin(rec: Recording) -> float:
    """How far the body reaches from its path, plus room: half-width, eyes and the body wave, px."""
    return (0.12 * rec.width + 0.04) * rec.body_length + 10.0


def dish_radius(rec: Recording) -> float:
    """Radius of the dish (``rim``): its floor holds the path's ellipse and the body beside it, px."""
    return max(arena_size(rec)) / 2 + 8.0


def ellipse_track(rec: Recording, n: int = 4000) -> np.ndarray:
    """A closed path [n, 2] (arena px) round the arena's middle, clockwise on screen, clear of its
    edges by :func:`path_margin`; its radius wobbles by 6 % three times round, so it is no circle."""
    W, H = arena_size(rec)
    margin = path_margin(rec)
    phi = np.linspace(0.0, 2 * np.pi, n)
    wobble = 1.0 - 0.06 * (1 + np.sin(3 * phi)) / 2
    return np.column_stack([W / 2 + (W / 2 - margin) * wobble * np.cos(phi),
                            H / 2 + (H / 2 - margin) * wobble * np.sin(phi)])


def leaving_track(rec: Recording, n: int = 4000) -> np.ndarray:
    """A stadium [n, 2] (arena px): rightwards along the upper straight from the middle of the arena,
    out through the right edge until the body is wholly outside, round, and back in along the lower
    straight to a turn at the left; traversed once, never closed."""
    W, H = arena_size(rec)
    length = rec.body_length
    bend = 0.2 * H
    x_out, x_in = W + length + path_margin(rec), 0.3 * W
    top, bottom = H / 2 - bend, H / 2 + bend
    straight = int(n * 0.3)
    right = np.linspace(-np.pi / 2, np.pi / 2, n // 10)
    left = np.linspace(np.pi / 2, 1.5 * np.pi, n // 10)
    return np.vstack([np.column_stack([np.linspace(x_in, x_out, straight), np.full(straight, top)]),
                      np.column_stack([x_out + bend * np.cos(right), H / 2 + bend * np.sin(right)]),
                      np.column_stack([np.linspace(x_out, x_in, straight), np.full(straight, bottom)]),
                      np.column_stack([x_in + bend * np.cos(left), H / 2 + bend * np.sin(left)])])


def resample(points: np.ndarray, count: int = M) -> np.ndarray:
    """The polyline [n, 2] as ``count`` points equally spaced by arc length along it, ends kept (linear:
    the truth does not go through the spline of the library under test, :func:`sss.curve.resample`)."""
    s = arc_length(points)
    even = np.linspace(0.0, s[-1], count)
    return np.column_stack([np.interp(even, s, points[:, 0]), np.interp(even, s, points[:, 1])])


def along_track(track: np.ndarray, positions: np.ndarray, closed: bool) -> tuple[np.ndarray, np.ndarray]:
    """Points [k, 2] of ``track`` at arc-length ``positions`` [k] px (wrapped round a closed track)
    and the unit normals [k, 2] there (the tangent turned a quarter turn, y down)."""
    s = arc_length(track)
    q = np.mod(positions, s[-1]) if closed else np.clip(positions, 0.0, s[-1])
    xy = np.column_stack([np.interp(q, s, track[:, 0]), np.interp(q, s, track[:, 1])])
    tangent = np.gradient(track, axis=0)
    tx, ty = np.interp(q, s, tangent[:, 0]), np.interp(q, s, tangent[:, 1])
    norm = np.hypot(tx, ty)
    return xy, np.column_stack([-ty / norm, tx / norm])


@functools.lru_cache(maxsize=4)
def track_of(rec: Recording) -> np.ndarray:
    """The path [n, 2] (arena px) a free body's head moves along and its body follows: the ellipse or,
    with ``leave``, the stadium out of the frame and back; a worm's is wavy (it crawls in its own
    track: a sine of 0.07 lengths amplitude and 0.6 lengths wavelength along the path)."""
    track = leaving_track(rec) if rec.leave else ellipse_track(rec)
    if rec.base == "worm":
        length = rec.body_length
        along, normal = along_track(track, np.arange(0, arc_length(track)[-1], 0.5), closed=not rec.leave)
        track = along + normal * (0.07 * length * np.sin(2 * np.pi * arc_length(along) / (0.6 * length)))[:, None]
    track.setflags(write=False)
    return track


def radius_profile(rec: Recording, s: np.ndarray) -> np.ndarray:
    """Half-width [M] px at arc-length fractions ``s`` [M] (0: head or fixed end), at least 1 px."""
    knots = {"larva": ([0, 0.04, 0.12, 0.3, 0.6, 1.0], [0.045, 0.062, 0.065, 0.045, 0.03, 0.018]),
             "eel": ([0, 0.05, 0.3, 1.0], [0.025, 0.035, 0.033, 0.014]),
             "arm": ([0, 1.0], [0.07, 0.015])}
    if rec.base == "worm":  # uniform, both ends rounded alike over their last 6 %
        u = np.clip(np.minimum(s, 1 - s) / 0.06, 0, 1)
        fraction = 0.038 * np.sqrt(0.12 + 0.88 * u * (2 - u))
    else:
        fraction = np.interp(s, *knots[rec.base])
    return np.maximum(fraction * rec.width * rec.body_length, 1.0)


def contrast_profile(rec: Recording, s: np.ndarray) -> np.ndarray:
    """Darkness [M] as a fraction of the ink's at arc-length fractions ``s``: the head's (:data:`HEAD`)
    up to 0.35 of the length, fading smoothly to ``faint`` of it by 0.7, then constant."""
    return HEAD * (1.0 - (1.0 - rec.faint) * smoothstep((s - 0.35) / 0.35))


def body_shape(rec: Recording, t: float) -> np.ndarray | None:
    """The true centreline [n, 2] (arena px, head first, not yet equally spaced) at time ``t`` frames
    after the body appeared; None before it appears."""
    if t < 0:
        return None
    length = rec.body_length
    s = np.linspace(0.0, length, M)
    u = s / length
    period = max(rec.wave_period, 1e-6)
    if rec.base == "arm":  # the thick end fixed, hanging down, swaying and bending
        W, H = arena_size(rec)
        phase = 2 * np.pi * t / period
        theta = np.pi / 2 + 0.5 * np.sin(phase) * u + 0.6 * np.sin(2 * np.pi * u / 0.9 - phase + 0.3) * u ** 2
        return curve_from_angles(np.array([W / 2, 0.08 * H]), theta, s[1])
    if rec.motion == "headfixed":  # the head still, pointing left; the beat grows from 0.1 of the length on
        W, H = arena_size(rec)
        theta = 0.7 * smoothstep((u - 0.1) / 0.5) * u * np.sin(2 * np.pi * (u / 0.9 - t / period))
        return curve_from_angles(np.array([0.2 * W, H / 2]), theta, s[1])
    # free: the head moves along a track and the body follows it, with a travelling wave (fish) or a
    # wavy track of its own (worm)
    track = track_of(rec)
    head = length + 4.0 + rec.head_speed * t
    xy, normal = along_track(track, head - s, closed=not rec.leave)
    if rec.base != "worm":
        amplitude = (0.08 * u ** 2 if rec.base == "larva" else 0.06 * (0.3 + 0.7 * u)) * length
        wavelength = 0.9 if rec.base == "larva" else 0.55
        xy = xy + normal * (amplitude * np.sin(2 * np.pi * (u / wavelength - t / period)))[:, None]
    return xy


def pose(rec: Recording, frame: float) -> Pose | None:
    """The body on clip frame ``frame`` (may be fractional: an interlaced field), frame px; None on the
    empty frames before the body appears."""
    shape = body_shape(rec, frame - rec.empty_start)
    if shape is None:
        return None
    _, offset = frame_layout(rec)
    centreline = resample(shape + offset)
    s = np.linspace(0.0, 1.0, M)
    radius = radius_profile(rec, s)
    eyes = []
    if rec.base == "larva":  # two discs beside the midline behind the snout, bulging out of the head
        k = int(0.08 * (M - 1))
        tangent = centreline[k + 1] - centreline[k - 1]
        normal = np.array([-tangent[1], tangent[0]]) / np.hypot(*tangent)
        side = 0.05 * rec.width * rec.body_length
        eyes = [(centreline[k] + sign * side * normal, max(0.032 * rec.width * rec.body_length, 0.8))
                for sign in (1, -1)]
    return Pose(centreline, radius, contrast_profile(rec, s), eyes)
