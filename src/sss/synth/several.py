"""Several tapered bodies swimming in one frame, with ground truth (issue 19's tests and benchmark).

A swimmer's head (its thick end) moves along a straight path at a constant velocity; its body trails
behind along the heading with a travelling lateral wave whose amplitude grows towards the tail.
:func:`swimmers` gives, per frame, each body's centreline [M, 2] (head first) and half-width [M];
:func:`render_frame` draws them on the lit, textured background of :mod:`sss.synth.render`;
:func:`plate_frame` does so inside the bright wells of a multi-well plate.
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from .render import Style, body_coverage, compose_frame

M = 600
STYLE = Style(background=200, body=60, gradient=0.2, texture=4, noise_sigma=3, blur_sigma=0.8)


@dataclass(frozen=True)
class Swimmer:
    """A body of ``length`` px whose head starts at ``start`` (x, y) and moves by ``velocity`` px a
    frame; ``thick`` / ``thin`` the half-widths at the head and the tail, ``wave`` the tail's lateral
    amplitude, px, ``period`` the wave's period in frames, ``phase`` its phase."""

    start: tuple
    velocity: tuple
    length: float = 120.0
    thick: float = 7.0
    thin: float = 2.0
    wave: float = 8.0
    period: float = 25.0
    phase: float = 0.0
    turn: float = 0.0  # radians a frame the path turns by (0: straight)


def body(swimmer: Swimmer, t: float) -> tuple[np.ndarray, np.ndarray]:
    """(centreline [M, 2] head to tail, half-width [M]) of ``swimmer`` at frame ``t``."""
    s = np.linspace(0.0, 1.0, M)
    v = np.asarray(swimmer.velocity, float)
    speed = float(np.hypot(*v))
    angle0 = np.arctan2(v[1], v[0])
    if swimmer.turn and speed:
        # a circular path: the head's angle around the centre grows by ``turn`` a frame
        radius = speed / swimmer.turn
        centre = np.asarray(swimmer.start, float) + radius * np.array([-np.sin(angle0), np.cos(angle0)])
        angle = angle0 + swimmer.turn * t
        head = centre + radius * np.array([np.sin(angle), -np.cos(angle)])
        heading = angle
    else:
        head = np.asarray(swimmer.start, float) + v * t
        heading = angle0
    forward = np.array([np.cos(heading), np.sin(heading)])
    normal = np.array([-forward[1], forward[0]])
    lateral = swimmer.wave * s ** 1.5 * np.sin(2 * np.pi * (s * 0.8 - t / swimmer.period) + swimmer.phase)
    raw = head - (s * swimmer.length)[:, None] * forward + lateral[:, None] * normal
    # equal arc-length spacing (the lateral wave stretches the raw parameter)
    arc = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(raw, axis=0).T))))
    even = np.linspace(0, arc[-1], M)
    centreline = np.column_stack([np.interp(even, arc, raw[:, 0]), np.interp(even, arc, raw[:, 1])])
    u = even / arc[-1]
    radius = swimmer.thick + (swimmer.thin - swimmer.thick) * u ** 0.8
    return centreline, radius


def swimmers(bodies, frames: int):
    """Per frame, the list of (centreline, radius) of every swimmer."""
    return [[body(b, t) for b in bodies] for t in range(frames)]


def render_frame(tubes, rng, shape=(480, 640), style: Style = STYLE) -> np.ndarray:
    """uint8 [H, W]: the tubes [(centreline, radius), ...] on the textured background."""
    coverage = body_coverage([c for c, _ in tubes], [r for _, r in tubes], shape)
    return compose_frame(coverage, style, rng)


def wells(rows: int = 2, cols: int = 3, diameter: float = 200.0, gap: float = 30.0, border: float = 30.0):
    """(frame shape (H, W), well centres [rows * cols, 2], radius) of a plate, numbered row by row."""
    pitch = diameter + gap
    H = int(round(2 * border + rows * diameter + (rows - 1) * gap))
    W = int(round(2 * border + cols * diameter + (cols - 1) * gap))
    centres = np.array([[border + diameter / 2 + c * pitch, border + diameter / 2 + r * pitch]
                        for r in range(rows) for c in range(cols)])
    return (H, W), centres, diameter / 2


def plate_frame(tubes, rng, shape, centres, radius, style: Style = STYLE, outside: float = 35.0) -> np.ndarray:
    """uint8 [H, W]: the tubes in a plate whose wells (discs at ``centres`` of ``radius``) are the
    lit floor and whose plastic between them is dark (``outside`` grey level)."""
    floor = np.zeros(shape, np.float32)
    for cx, cy in centres:
        cv2.circle(floor, (int(round(cx * 16)), int(round(cy * 16))), int(round(radius * 16)), 1.0, -1,
                   cv2.LINE_AA, 4)
    floor = cv2.GaussianBlur(floor, (0, 0), 1.5)
    frame = render_frame(tubes, rng, shape, style).astype(np.float32)
    dark = outside + rng.normal(0, style.noise_sigma, shape).astype(np.float32)
    return np.clip(np.rint(floor * frame + (1 - floor) * dark), 0, 255).astype(np.uint8)


#: the frame of :func:`crossing_pair`
CROSSING_SHAPE = (560, 640)


def crossing_pair(frames: int = 80, speed: float = 4.0):
    """Three swimmers in a frame of CROSSING_SHAPE: two whose paths cross at right angles near
    (300, 260) in the middle of the ``frames``, and a third on a circle far from them."""
    a = Swimmer((300 - 0.4 * frames * speed, 260), (speed, 0.0), phase=0.0)
    b = Swimmer((300, 260 - 0.4 * frames * speed), (0.0, speed), phase=1.0)
    c = Swimmer((520, 390), (2.0, 0.0), turn=0.04, phase=2.0, length=80)
    return [a, b, c]


def leaving_pair(frames: int = 100):
    """Two swimmers in a 480 x 640 frame: the first swims out through the right edge (wholly gone from about
    frame 40) and comes back in from it at frame 2 * frames / 3 (a second Swimmer, the same animal);
    the second swims slowly on a circle in the left half. Returns per frame the visible tubes and
    which animal (0 or 1) each one is."""
    out = [Swimmer((450, 150), (8.0, 0.0)), Swimmer((160, 300), (1.5, 0.0), turn=0.03, length=100)]
    back_at = int(2 * frames / 3)
    back = Swimmer((660, 330), (-8.0, 0.0), phase=0.5)
    tubes, who = [], []
    for t in range(frames):
        first = body(out[0], t) if t < back_at else body(back, t - back_at)
        tubes.append([first, body(out[1], t)])
        who.append([0, 1])
    return tubes, who


#: the kinds of arena :func:`scene` draws
ARENAS = ("open", "dish", "tank", "wells")


def scene(arena: str, count: int, length: float = 60.0, frames: int = 30, seed: int = 0, touching: bool = False,
          style: Style = STYLE, lamp: float = 0.0):
    """(frames uint8 [H, W] list, the number of animals) of ``count`` larvae of ``length`` px, each
    circling in its own cell of a grid, in an ``arena``: "open" (the lit floor fills the frame), "dish"
    (one lit disc in a dark frame), "tank" (dark walls at the sides), "wells" (one well per animal,
    dark plastic between). ``touching``: the first two swim on crossing straight paths instead (they
    meet a quarter of the way in and have parted, tails clear, by the last sixth), not in wells. ``style``: the look of the floor and the bodies (noise, blur, light).
    ``lamp``: a lamp above the frame's top edge (:func:`lamp_light`), whose light falls by that
    fraction to the floor's far side and lights the outside near it.
    The truth per animal: ``swimmers(scene_bodies(arena, count, length, frames, touching), frames)``."""
    return list(scene_frames(arena, count, length, frames, seed, touching, style, lamp)), count


def lamp_light(floor: np.ndarray, fall: float) -> tuple[np.ndarray, np.ndarray]:
    """(the light on the floor, the grey level of the outside), float32, for the 0-1 ``floor`` mask
    [H, W] lit by a lamp a tenth of the frame's height above its top edge's middle: the floor's light
    falls by ``fall`` of its brightness to the frame's far corners (quadratically in the distance
    from the lamp); the outside (grey 35 unlit) is lit near the lamp up to about the floor's dim
    side (a box's wall facing the lamp, 100 grey levels at ``fall`` 0.5), but a dark band as wide as
    2 % of the frame's short side stays round the floor (the wall's shadow). 0: an even light."""
    H, W = floor.shape
    y, x = np.mgrid[0:H, 0:W].astype(np.float32)
    far = (x - W / 2) ** 2 + (y + 0.1 * H) ** 2
    q = far / far.max()
    band = 0.02 * min(H, W)
    clear = cv2.distanceTransform((floor < 0.5).astype(np.uint8), cv2.DIST_L2, 5) > band
    clear = cv2.GaussianBlur(clear.astype(np.float32), (0, 0), band / 2)
    return 1.0 - fall * q, 35.0 + 130.0 * fall * (1.0 - q) ** 4 * clear


def scene_frames(arena: str, count: int, length: float = 60.0, frames: int = 30, seed: int = 0,
                 touching: bool = False, style: Style = STYLE, lamp: float = 0.0):
    """The frames of :func:`scene` one at a time (a long recording need not be held in memory)."""
    (H, W), wall, animals = _layout(arena, count, length, frames, touching)
    cell = 3.2 * length
    rng = np.random.default_rng(seed)
    floor = np.ones((H, W), np.float32)
    if arena == "dish":
        floor[:] = 0
        cv2.circle(floor, (W // 2, H // 2), int(0.5 * min(W, H) - 4), 1.0, -1, cv2.LINE_AA)
    elif arena == "tank":
        floor[:, :wall] = floor[:, W - wall:] = 0
    elif arena == "wells":
        floor[:] = 0
        for a in animals:
            c = np.asarray(a.start) + (0.0, 0.5 * length)
            cv2.circle(floor, tuple(int(v) for v in c), int(0.48 * cell), 1.0, -1, cv2.LINE_AA)
    floor = cv2.GaussianBlur(floor, (0, 0), 1.5)
    light, outside = lamp_light(floor, lamp)
    for t in range(frames):
        frame = render_frame([body(a, t) for a in animals], rng, (H, W), style).astype(np.float32) * light
        dark = outside + rng.normal(0, style.noise_sigma, (H, W)).astype(np.float32)
        yield np.clip(np.rint(floor * frame + (1 - floor) * dark), 0, 255).astype(np.uint8)


def scene_bodies(arena: str, count: int, length: float = 60.0, frames: int = 30, touching: bool = False):
    """The :class:`Swimmer` of every animal of :func:`scene`, in the order the scene draws them: the
    ground truth of its recordings."""
    return _layout(arena, count, length, frames, touching)[2]


def _layout(arena, count, length, frames, touching):
    """((H, W), the width of a tank's walls, the swimmers) of :func:`scene`."""
    cols = int(np.ceil(np.sqrt(count * 1.5)))
    rows = int(np.ceil(count / cols))
    cell = 3.2 * length
    margin = 0.25 * cell
    W, H = int(cols * cell + 2 * margin), int(rows * cell + 2 * margin)
    margin_x = margin_y = margin
    if arena == "dish":  # a square frame whose dish holds the whole grid, dark in its corners
        side = int(np.hypot(cols * cell, rows * cell) + 2 * margin)
        margin_x, margin_y = (side - cols * cell) / 2, (side - rows * cell) / 2
        W = H = side
    wall = int(0.1 * W) if arena == "tank" else 0  # the walls stand beside the floor the animals swim on
    W, margin_x = W + 2 * wall, margin_x + wall
    speed, size = 0.05 * length, dict(length=length, thick=length / 12, thin=length / 40, wave=length / 12)
    animals = [Swimmer((margin_x + cell * (k % cols + 0.5), margin_y + cell * (k // cols + 0.5)), (speed, 0.0),
                       turn=speed / (0.5 * length), phase=k, **size) for k in range(count)]
    if touching and count >= 2 and arena != "wells":
        mid = np.array([margin_x + 0.5 * cell, margin_y + 0.5 * cell]) + (0.5 * cell, 0.0)
        step = 2.0 * length / frames
        animals[0] = Swimmer(tuple(mid - (0.6 * length, 0.0)), (step, 0.0), **size)
        animals[1] = Swimmer(tuple(mid - (0.0, 0.6 * length)), (0.0, step), phase=1.0, **size)
    return (H, W), wall, animals


# -- the workflow's case study (config/config.yaml: swimmers) --------------------------------------

N_FRAMES = 100
QUICK_FRAMES = 100
ARMS = 1
ANIMALS = 3  # what the case suggests (sss.cases.config reads it when the config leaves it out)


def school(frames: int, width: int, height: int):
    """Three swimmers scaled to a ``width`` x ``height`` frame: two whose straight paths (one level,
    one at 45 degrees) cross in the frame's centre half-way through the ``frames``, so they touch for
    about a quarter of them, and a smaller one circling in a corner clear of both."""
    scale = width / 640
    speed = 0.62 * width / frames
    centre = np.array([0.5 * width, 0.5 * height])
    size = dict(length=100 * scale, thick=7 * scale, thin=2 * scale, wave=8 * scale)
    level, diagonal = np.array([1.0, 0.0]), np.array([1.0, 1.0]) / np.sqrt(2)
    return [Swimmer(tuple(centre - 0.5 * frames * speed * level), tuple(speed * level), phase=0.0, **size),
            Swimmer(tuple(centre - 0.5 * frames * speed * diagonal), tuple(speed * diagonal), phase=1.0, **size),
            Swimmer((0.8 * width, 0.12 * height), (-2.0 * scale, 0.0), turn=-0.05, length=70 * scale,
                    thick=6 * scale, thin=2 * scale, wave=6 * scale, phase=2.0)]


def generate(outdir, n_frames: int | None = None, seed: int = 0, quick: bool = False) -> dict:
    """Write the swimmers case (video, truth, meta) into ``outdir``: three tapered bodies, two of which
    cross (:func:`school`). ``truth.npz`` holds one curve per animal on its arm axis
    (``centerlines`` [frames, animals, M, 2], head first); ``meta["animals"]`` says so."""
    from .render import case_setup, write_case

    width, height, n, _ = case_setup(quick, n_frames, N_FRAMES, QUICK_FRAMES, seed)
    tubes = swimmers(school(n, width, height), n)
    centrelines = np.array([[c for c, _ in frame] for frame in tubes])
    radius = np.array([[r for _, r in frame] for frame in tubes])
    meta = {"case": "swimmers", "quick": bool(quick), "animals": ANIMALS,
            "truth_axis": "animals: one curve per animal, head first",
            "skeletonize": {"animals": ANIMALS, "arms": ARMS, "polarity": "dark", "n_points": 1000}}
    return write_case(outdir, "swimmers", centrelines, radius, centrelines[:, 0, 0], (height, width), STYLE,
                      25.0, seed, meta)
