"""The faint end of a body beyond its mask: a larva's transparent tail tip, traced as a thin line.

A threshold cannot hold a tail tip whose contrast falls to the level of the dish's grain: the grain is
as dark. With the grain gone (the frame subtracted from the temporal floor,
:class:`sss.segment.background.TemporalBackground`) the tip stands out as a line a pixel or two
wide, too faint per pixel for any mask but clear along its length. So it is traced, from the curve's
end along its heading: each step takes the direction, within TURN of the last, whose short ray ahead
is the most contrasted, and the trace goes on while the mean contrast of its last WINDOW steps stays
above STOP noise sigmas; then it is cut back to its last point above KEEP sigmas. A trace stops at
the frame's edge, on re-entering the body, and where the body would be longer than USUAL times its
usual length (the median of its recent good frames; MAX_FRACTION of the mask's curve before). A trace
that ends within the blurred edge of the tip's own contrast (:func:`blurred_edge`) is that edge's
fall-off, not a faint part, and is dropped; one that falls sharply from a contrasted tip ends at that
fall's half-maximum unless what follows stands out well (:func:`line_end`).

Where the segmentation found no faint body (a hysteresis mask), the floor serves a check instead
(:func:`misses_faint_end`): the frame is flagged when a trace would add more than ``max_extension``
of the body, counting only a line that holds BODY_SHARE of the tail's own contrast (a clean floor's
noise is a fraction of a grey level, and 2 sigmas of it are the floor's texture, not a fin; a
worm's track on agar holds a tenth) and stopping at a point outside the body more contrasted than
the tail by DEBRIS (debris beyond the tip). It looks only on a body that tapers to its tip (TAPER):
a faint part is a thin one, and what continues a worm's end (its ends alike) is its own track.

Where nothing is traced, a tip that a threshold cut short is completed from the frame itself
(:func:`complete_tip`): the same trace against the window's own median grey level, down to half the
tip's contrast, kept only where it stops within ``max_extension`` of the body (a faint end that goes
on is a dropped part, for the checks to flag).

Only the tip end (mode "end": the thin end, a fish's tail) is traced. The floor is an image file
(``faint_ends`` resolved by the video driver, :func:`sss.run.temporal.resolve_faint_ends`); the
contrast is taken around the end, on the frame and the floor blurred BLUR px, less its median there
(the lamp's flicker), in units of its robust spread there.
"""
from __future__ import annotations

import statistics
from collections import deque
from functools import lru_cache

import cv2
import numba
import numpy as np

from .. import backtrack as bt
from ..curve import arc_length, curve_length, resample
from ..errors import InputError
from ..segment.levels import robust_stats
from .curves import TAPER, bilinear, taper

#: the blur, px, of frame and floor in which the trace runs (joins a grainy tail's pixels)
BLUR = 1.5

#: steps of the trace, px; the directions tried each step, radians either side of the last one
STEP, TURN = 1.0, np.deg2rad(np.arange(-20, 21, 10))
#: the short ray each direction is judged on, px ahead
RAY = np.array([1.0, 2.0, 3.0])
#: the trace goes on while the mean contrast of its last WINDOW points is above STOP noise sigmas,
#: and ends at its last point above KEEP sigmas
WINDOW, STOP, KEEP = 4, 2.0, 2.0
#: the heading: from HEADING[1] to HEADING[0] px before the curve's end; the most the trace turns from it
HEADING, MAX_TURN = (3.0, 12.0), np.deg2rad(60)
#: the longest trace, as a fraction of the mask's curve; the depth, px, inside the body that stops it
MAX_FRACTION, INSIDE = 0.5, 1.5
#: a traced body is at most USUAL times its usual length (the median of its recent good frames')
USUAL = 1.05
#: the check counts a faint end only where it holds BODY_SHARE of the contrast along the curve's
#: tail half (the shared larva's missed tails: 0.34-0.9 of it; a worm's track on agar 0.06-0.13; a
#: trout tank's floor texture 0.015); the hysteresis' lenient level is a quarter of its core's too
BODY_SHARE = 0.25
#: ... and stops at a point outside the body DEBRIS times as contrasted as the tail or more (specks of
#: debris beyond Tierpsy's worm: 1.10-1.29 times; a trunk the mask missed: 1.00-1.03)
DEBRIS = 1.1
#: the check looks for a faint tail only on a body that tapers to it (:data:`sss.track.curves.TAPER`), in
#: the median of its last TAPER_FRAMES checked frames once it has TAPER_LEAST of them (a faint part is a
#: thin, transparent one; what continues a worm's end on agar is its own track)
TAPER_FRAMES, TAPER_LEAST = 25, 5
#: a tip is completed (:func:`complete_tip`) down to EDGE_SHARE of its contrast over the curve's last TIP_PX
EDGE_SHARE, TIP_PX = 0.5, 6.0
#: a trace falls sharply where its contrast drops below EDGE_SHARE of its value FALL_SPAN px before (a
#: step's blur of BLUR px falls from its plateau to its half within two BLURs)
FALL_SPAN = 3


def trace_faint_end(contrast: np.ndarray, curve: np.ndarray, sigma: float, D=None, corner=(0.0, 0.0),
                    longest: float | None = None, share: float = 0.0, least: float = 0.0) -> np.ndarray:
    """The points [k, 2] (x, y, pixels of ``contrast``, k >= 0) that continue ``curve`` [n, 2] beyond
    its last point along a faint line of ``contrast`` (the body positive, the floor about 0, noise
    ``sigma``).

    ``D``: the body's distance field, its pixel (0, 0) at ``corner`` of ``contrast``: the trace stops
    where it is deeper than INSIDE px; ``longest``: the longest the body may become (px), else the
    curve's length and MAX_FRACTION; ``share``: the least fraction of the contrast along the curve's
    tail half that the line must hold as well, and then it stops at a point outside the body DEBRIS
    times as contrasted as the tail (a speck of debris beyond the tip is no faint end); ``least``:
    the least contrast the line holds, whatever the noise.
    """
    steps = np.hypot(*np.diff(curve, axis=0).T)
    length = float(steps.sum())
    if length <= 0 or not sigma > 0:
        return np.empty((0, 2))
    # the heading from HEADING[1] to HEADING[0] px before the end (the last pixels may hook)
    from_end = np.concatenate(([0.0], np.cumsum(steps[::-1])))
    near, far = (len(curve) - 1 - int(np.searchsorted(from_end, min(d, 0.2 * length))) for d in HEADING)
    heading = curve[near] - curve[far]
    if not np.hypot(*heading) > 0:
        return np.empty((0, 2))
    reach = MAX_FRACTION * length if longest is None else min(MAX_FRACTION * length, longest - length)
    body = np.zeros((0, 0)) if D is None else np.ascontiguousarray(D, np.float64)
    most = np.inf
    tail = bilinear(contrast, curve[len(curve) // 2:]) if share else np.zeros(0)
    if np.isfinite(tail).any():  # the check: a share of the tail's contrast, and no more than DEBRIS times it
        least, most = max(least, share * float(np.nanmedian(tail))), DEBRIS * float(np.nanmedian(tail))
    return _trace(np.ascontiguousarray(contrast, np.float64), float(curve[-1, 0]), float(curve[-1, 1]),
                  float(np.arctan2(heading[1], heading[0])), body, float(corner[0]), float(corner[1]),
                  int(max(reach, 0) / STEP), TURN, RAY, MAX_TURN, STEP, WINDOW, max(STOP * sigma, least),
                  max(KEEP * sigma, least), most, INSIDE)


def line_end(values: np.ndarray, sigma: float) -> int:
    """How many of a trace's points (``values``: their contrast, in order from the curve's end, noise
    ``sigma``) are the body: all, but where the trace falls sharply (:data:`FALL_SPAN`) from a value that
    stood 2 * 2 KEEP sigmas out (a contrasted tip, whose half stands out of the noise as much again: its
    half-maximum is where its blurred edge lies) and what follows does not stand out twice as far as the
    trace needs to go on: a continuation at the STOP level is what the memory of the trace's last
    WINDOW values carries it along the floor's noise. Then the points up to the fall."""
    for k in range(FALL_SPAN, len(values)):
        before = values[k - FALL_SPAN]
        if before >= 4 * KEEP * sigma and values[k] < EDGE_SHARE * before:
            return k if np.median(values[k:]) < 2 * STOP * sigma else len(values)
    return len(values)


def _last_pixels(curve: np.ndarray, count: int) -> np.ndarray:
    """The points [count + 1, 2] of ``curve`` (tip last) ``count``, ..., 1 and 0 px before its tip (along it)."""
    from_tip, back = arc_length(curve[::-1]), np.arange(count, -1, -1.0)
    return np.column_stack([np.interp(back, from_tip, curve[::-1, i]) for i in (0, 1)])


def tip_contrast(contrast: np.ndarray, tip: np.ndarray) -> float:
    """The highest ``contrast`` along the last TIP_PX of the curve ``tip`` [n, 2] (its pixels, tip last)."""
    from_end = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(tip[::-1], axis=0).T))))
    return float(np.nanmax(bilinear(contrast, tip[::-1][from_end <= TIP_PX]), initial=0.0))


def blurred_edge(tip: float, sigma: float) -> float:
    """How far (px) beyond its edge a tip of contrast ``tip`` stays above KEEP noise ``sigma`` in the trace's
    blur of BLUR px (a step blurred by a Gaussian falls as its tail: BLUR times the normal quantile of
    1 - KEEP sigma / tip), and a step of the trace; 0 for a tip of 2 KEEP sigmas or less (whose
    half-maximum is below KEEP)."""
    if not tip > 2 * KEEP * sigma:
        return 0.0
    return BLUR * statistics.NormalDist().inv_cdf(1.0 - KEEP * sigma / tip) + STEP


@numba.njit(cache=True, nogil=True)
def _sample(image, x, y):
    """``image`` at (x, y), bilinear (:func:`sss.backtrack._bilinear`); NaN outside."""
    h, w = image.shape
    if not (0 <= x < w - 1 and 0 <= y < h - 1):
        return np.nan
    return bt._bilinear(image, x, y)


@numba.njit(cache=True, nogil=True)
def _trace(contrast, x, y, angle, D, dx, dy, steps, turns, ray, max_turn, step, window, stop, keep, most, inside):
    """The trace of :func:`trace_faint_end` from (x, y) heading ``angle``: each step the direction
    within ``turns`` of the last (and ``max_turn`` of the first) whose ``ray`` averages the most; it
    goes on while its last ``window`` values average ``stop`` or more, up to a point outside the body
    (no deeper than 0 in ``D``) above ``most``, and keeps them up to its last value of ``keep`` or more."""
    start = angle
    points, values = np.empty((steps, 2)), np.empty(steps)
    n = 0
    for _ in range(steps):
        best, best_score = np.nan, -np.inf
        for turn in turns:
            a = angle + turn
            if abs((a - start + np.pi) % (2 * np.pi) - np.pi) > max_turn:
                continue
            score = 0.0
            for r in ray:
                score += _sample(contrast, x + r * np.cos(a), y + r * np.sin(a))
            if score / len(ray) > best_score:  # False for NaN: a ray leaving the image
                best, best_score = a, score / len(ray)
        if np.isnan(best):
            break
        nx, ny = x + step * np.cos(best), y + step * np.sin(best)
        value = _sample(contrast, nx, ny)
        depth = _sample(D, nx - dx, ny - dy) if D.size else 0.0
        if np.isnan(value) or depth > inside or (value > most and not depth > 0):
            break
        points[n, 0], points[n, 1], values[n] = nx, ny, value
        n += 1
        if n >= window and values[n - window:n].mean() < stop:
            break
        x, y, angle = nx, ny, best
    last = -1
    for i in range(n):
        if values[i] >= keep:
            last = i
    return points[:last + 1].copy()


def extend_tip(floor, curve: np.ndarray, length: float, gray, D, offset, polarity: str, recent=()) -> tuple:
    """(``curve`` [N, 2] (frame pixels, basal end first, smoothed) with its tip continued along its
    faint end and resampled to N points, its length): :meth:`FaintFloor.extend`, stopped where it
    re-enters the body (more than INSIDE px deep in ``D``, the box's distance field at ``offset``)
    and where the body would be longer than USUAL times its usual length (the median of the
    ``recent`` good frames' lengths). As it is when ``floor`` is None, only checks, or nothing continues it."""
    if floor is None or not floor.trace:
        return curve, length
    extension = floor.extend(gray, curve, polarity, D, offset, USUAL * float(np.median(recent)) if recent else None,
                             beyond_blur=True)
    if not len(extension):
        return curve, length
    curve = resample(np.vstack((curve, extension)), len(curve))
    return curve, curve_length(curve)


def continue_tip(floor, curve: np.ndarray, length: float, gray, D, offset, polarity: str, recent,
                 max_extension: float) -> tuple:
    """(``curve`` [N, 2], its length) with its tip continued beyond the mask: traced against ``floor``
    when it traces (:func:`extend_tip`), else completed from the frame itself by up to
    ``max_extension`` of its length (:func:`complete_tip`). The same ``curve`` object when nothing
    continues it."""
    if floor is not None and floor.trace:
        return extend_tip(floor, curve, length, gray, D, offset, polarity, recent)
    return complete_tip(gray, curve, length, D, offset, polarity, max_extension * length)


def complete_tip(gray: np.ndarray, curve: np.ndarray, length: float, D, offset, polarity: str,
                 reach: float) -> tuple:
    """(``curve`` [N, 2] (frame px, tip last) with its tip continued along the faint end of the body
    that the mask left out, resampled to N points; its length): the trace of :func:`trace_faint_end`
    in the frame itself, against the window's own floor (its median grey level; the body is a thin
    part of it), down to EDGE_SHARE of the highest contrast along the curve's last TIP_PX (a threshold
    that cut a thin, faint tip; the half-maximum of a blurred tip is where its edge lies). As it is
    when nothing continues it (the mask held the whole tip), and when the faint end goes on for
    ``reach`` px or more: that is a dropped part of the body, for the checks to flag, not a tip to
    finish."""
    if polarity not in ("dark", "bright") or not reach > 0:
        return curve, length
    size = int(np.ceil(reach + 4 * BLUR + RAY[-1]))
    h, w = gray.shape
    x0, y0 = (max(int(v) - size, 0) for v in curve[-1])
    x1, y1 = min(int(curve[-1, 0]) + size + 1, w), min(int(curve[-1, 1]) + size + 1, h)
    if x1 - x0 < 2 or y1 - y0 < 2:  # (an end off the frame: nothing of the frame to complete it from)
        return curve, length
    window = cv2.GaussianBlur(gray[y0:y1, x0:x1].astype(np.float32), (0, 0), BLUR)
    level, spread = robust_stats(window)
    contrast = level - window if polarity == "dark" else window - level
    corner = np.array([x0, y0], float)
    tip = curve - corner
    edge = EDGE_SHARE * tip_contrast(contrast, tip)
    if not edge > 0:
        return curve, length
    extension = trace_faint_end(contrast, tip, spread, D, np.asarray(offset, float) - corner, length + reach + STEP,
                                least=edge)
    if not len(extension) or curve_length(np.vstack((tip[-1:], extension))) >= reach:
        return curve, length
    curve = resample(np.vstack((curve, extension + corner)), len(curve))
    return curve, curve_length(curve)


def misses_faint_end(floor, curve: np.ndarray, length: float, gray, D, offset, polarity: str, reach: float,
                     halves=None) -> bool:
    """True when ``floor`` only checks, the body tapers to its tip (``halves``: the paths from the head
    and from the tail end towards the middle in ``D``'s pixels, whose width ratio
    :func:`sss.track.curves.taper` gives; :meth:`FaintFloor.tapers_to_its_tip`) and its faint end
    (:meth:`FaintFloor.extend`, holding BODY_SHARE of the tail's contrast) continues ``curve`` beyond
    its tip by more than ``reach`` times ``length``: the mask missed a faint tail."""
    if floor is None or floor.trace or not floor.tapers_to_its_tip(taper(*halves, D) if halves else float("nan")):
        return False
    extension = floor.extend(gray, curve, polarity, D, offset, share=BODY_SHARE)
    return bool(len(extension)) and curve_length(np.vstack((curve[-1:], extension))) > reach * length


class FaintFloor:
    """The floor a body's faint end is traced against: ``floor`` [H, W] (grey, the frames' size),
    ``frame_blur``: the blur, px, the frames it is given have had already; ``trace``: False when it
    only checks for a faint end the mask missed (:func:`misses_faint_end`)."""

    def __init__(self, floor: np.ndarray, frame_blur: float = 0.0, trace: bool = True):
        self.floor = cv2.GaussianBlur(floor.astype(np.float32), (0, 0), BLUR)
        self.extra = float(np.sqrt(max(BLUR ** 2 - frame_blur ** 2, 0.0)))
        self.trace = trace
        self.tapers = deque(maxlen=TAPER_FRAMES)
        self.checked = deque(maxlen=TAPER_FRAMES)  # (length, missed a faint part) of the recent checked frames

    def tapers_to_its_tip(self, taper: float) -> bool:
        """``taper`` (a checked frame's head to tail width ratio) recorded; whether the body tapers to
        its tip: TAPER or more in the median of the recent ones (yes until TAPER_LEAST are known)."""
        if np.isfinite(taper):
            self.tapers.append(float(taper))
        return len(self.tapers) < TAPER_LEAST or statistics.median(self.tapers) >= TAPER

    def judge_with_the_recent(self, result, reach: float) -> None:
        """``result``'s one curve recorded as checked (ok, or flagged ``faint_extension`` alone), and
        flagged ``faint_extension`` too when most of the recent checked frames (TAPER_LEAST or more)
        missed a faint part and its length is not longer than theirs by ``reach`` of it: one frame's
        check may not see a tail a few noise sigmas out of the floor, but a mask that ends at the
        same place on most frames misses it on all of them."""
        why, length = result.reasons[0], float(result.lengths[0])
        if set(why) - {"faint_extension"} or not length > 0:
            return
        if not why and self._missed_as_the_recent(length, reach):
            why.append("faint_extension")  # (no evidence of its own: not remembered)
        else:
            self.checked.append((length, bool(why)))

    def can_judge_the_opening(self) -> bool:
        """Whether the frames checked so far are enough to judge the first ones by
        (:meth:`judge_opening`): TAPER_LEAST of them missed a faint part, or TAPER_FRAMES are known."""
        return sum(miss for _, miss in self.checked) >= TAPER_LEAST or len(self.checked) == self.checked.maxlen

    def judge_opening(self, results, reach: float) -> None:
        """The ok ``results`` of a run's first frames, checked before TAPER_LEAST frames were known,
        judged as :meth:`judge_with_the_recent` judges a frame, with the frames checked since."""
        for result in results:
            if not result.reasons[0] and result.lengths[0] > 0 \
                    and self._missed_as_the_recent(float(result.lengths[0]), reach):
                result.reasons[0].append("faint_extension")

    def _missed_as_the_recent(self, length: float, reach: float) -> bool:
        missed = [past for past, miss in self.checked if miss]
        return len(missed) >= TAPER_LEAST and 2 * len(missed) > len(self.checked) \
            and length <= (1 + reach) * statistics.median(missed)

    @classmethod
    def of(cls, params, frame_blur: float = 0.0) -> "FaintFloor | None":
        """The floor of resolved ``params``: ``faint_ends`` (the path of its image) to trace, else
        ``faint_check`` to check against; None when there is none."""
        if params.faint_ends not in (None, "auto", "floor", "off"):
            return cls(read_floor(str(params.faint_ends)), frame_blur)
        if params.faint_check:
            return cls(read_floor(str(params.faint_check)), frame_blur, trace=False)
        return None

    def extend(self, gray: np.ndarray, curve: np.ndarray, polarity: str, D=None, offset=(0.0, 0.0),
               longest=None, share: float = 0.0, beyond_blur: bool = False) -> np.ndarray:
        """The points [k, 2] (frame pixels) that continue ``curve`` [n, 2] (frame pixels, ending at the
        end to trace) along its faint end in ``gray`` (:func:`trace_faint_end`; ``D`` the body's
        distance field, its pixel (0, 0) at frame pixel ``offset``; ``longest`` and ``share`` as there).
        ``beyond_blur``: none when the trace ends within the blurred edge of the tip's own contrast
        (:func:`blurred_edge`): that is the edge's fall-off, not a faint part of the body."""
        if gray.shape != self.floor.shape or polarity not in ("dark", "bright"):
            return np.empty((0, 2))
        reach = int(np.ceil(MAX_FRACTION * curve_length(curve) + 4 * BLUR + RAY[-1]))
        h, w = gray.shape
        x0, y0 = (max(int(v) - reach, 0) for v in curve[-1])
        x1, y1 = min(int(curve[-1, 0]) + reach + 1, w), min(int(curve[-1, 1]) + reach + 1, h)
        frame = gray[y0:y1, x0:x1].astype(np.float32)
        if self.extra:
            frame = cv2.GaussianBlur(frame, (0, 0), self.extra)
        contrast = self.floor[y0:y1, x0:x1] - frame
        if polarity == "bright":
            contrast = -contrast
        level, spread = robust_stats(contrast)
        corner = np.array([x0, y0], float)
        contrast -= level
        tip = curve - corner
        extension = trace_faint_end(contrast, tip, spread, D, np.asarray(offset, float) - corner, longest, share)
        if beyond_blur and len(extension):  # a tip's blurred edge, and the noise beyond a sharp one, are no faint part
            values = bilinear(contrast, np.vstack((_last_pixels(tip, FALL_SPAN), extension)))
            extension = extension[:max(line_end(values, spread) - FALL_SPAN - 1, 0)]
            if not len(extension) or \
                    curve_length(np.vstack((tip[-1:], extension))) <= blurred_edge(tip_contrast(contrast, tip), spread):
                return np.empty((0, 2))
        return extension + corner


@lru_cache(maxsize=4)
def read_floor(path: str) -> np.ndarray:
    """The grey floor image in file ``path`` (read once per process), or an InputError."""
    floor = cv2.imread(path, cv2.IMREAD_GRAYSCALE)
    if floor is None:
        raise InputError(f"cannot read the floor image {path} (faint_ends: a png, tif, jpg or bmp file)")
    return floor
