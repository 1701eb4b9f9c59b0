"""The per-frame loop: segment, fields, basal point, travel time, tips, backtrack, curve.

``skeletonize_video`` streams a video through :class:`Tracker` (the only place that carries state
from frame to frame) and writes ``skeleton.npz``, ``frames.csv`` and ``preview.png``
(see docs/formats.md).
"""
from __future__ import annotations

import csv
import time
from collections import deque
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np

from . import backtrack as bt
from .curve import curve_length, moving_average, resample
from .errors import InputError
from .fields import distance_field, extend_outside, travel_time
from .segment import MedianBackground, Mog2Background, body_mask, foreground
from .tracking import (argmax_in, basal_max_distance, basal_on_line, farthest_tips, snap_inside,
                       track_tips)
from .video import open_frames

#: reasons that mean an end was lost, not just that the frame looks unusual
LOST = {"tip_lost", "tip_jump", "basal_jump", "tip_at_search_edge", "backtrack_stalled", "backtrack_step_cap"}

BASAL_MODES = ("auto", "end", "max-distance", "fixed-row", "fixed-column", "track")


@dataclass
class SkeletonParams:
    """Every parameter of the skeletonizer (the paper's symbols in brackets).

    arms : number of skeletal curves (arms) to extract, N.
    basal : first-frame basal point s(0) as (x, y) px; None for the automatic start.
    tips : first-frame tip points d^n(0), one (x, y) per arm; None for the automatic start.
    basal_mode : how s(t) follows the body: "max-distance" (eq. A1-A2), "fixed-row" / "fixed-column"
        (eq. A3-A4, e.g. an arm hanging from a motor), "track" (read from ``basal_track``), "end"
        (the basal point is an end of the body, for worms and fish with no annotated head), or
        "auto" ("end" for one arm, "max-distance" for several).
    basal_track : CSV with columns frame, x, y (the annotated basal point; mode "track").
    threshold : grey level, "otsu" or "triangle" (see :func:`sss.segment.foreground`).
    polarity : "auto", "dark" (body darker than background) or "bright".
    background : "none", "median" (median image of frames spread over the video) or "mog2".
    alpha : convexity of the speed F = exp(alpha D) (eq. 1).
    delta : backtracking step, px (Algorithm 1).
    smooth : half-width K of the moving average (eq. 5).
    smooth_ends : "reflect" (the curve keeps its end points exactly) or "clamp" (eq. 5 as printed,
        which pulls both ends of the curve inwards by about a pixel; see :func:`sss.curve.moving_average`).
    n_points : points per curve, N_dim.
    epsilon : search radius for s(t) and d^n(t) around their previous positions, px.
    frames : (start, stop) frame range, or None for all.
    roi : (x, y, w, h) region of interest, or None.
    channel : "gray", "blue", "green" or "red".
    min_area : smallest body, px; smaller components are specks.
    max_length_change : flag a curve whose length differs from the median of the last 9 good frames by
        more than this fraction (a sudden change: an end lost or a coil; slow growth passes).
    max_tip_jump : flag a tip that moved more than this many px since the previous frame (None: epsilon).
    max_hole_fraction : flag the frame ("self_contact") when hole filling closed a hole larger than
        this fraction of the area and than four times the body's squared half-width (the body
        touches itself, e.g. a coiled worm).
    stop_distance : backtracking stops this close to s(t), px.
    fmm_order : 1 or 2, order of scikit-fmm's travel-time solver.
    refine_ends : move each tip from the raw maximum of T to where the ridge of D leaves the body.
    """

    arms: int = 1
    basal: tuple[float, float] | None = None
    tips: list[tuple[float, float]] | None = None
    basal_mode: str = "auto"
    basal_track: str | None = None
    threshold: float | str = "otsu"
    polarity: str = "auto"
    background: str = "none"
    alpha: float = 0.5
    delta: float = 0.5
    smooth: int = 4
    smooth_ends: str = "reflect"
    n_points: int = 1000
    epsilon: float = 20.0
    frames: tuple[int | None, int | None] | None = None
    roi: tuple[int, int, int, int] | None = None
    channel: str = "gray"
    min_area: int = 50
    max_length_change: float = 0.25
    max_tip_jump: float | None = None
    max_hole_fraction: float = 0.02
    stop_distance: float = 2.0
    fmm_order: int = 2
    refine_ends: bool = True

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        """Raise InputError naming the parameter when a value has the wrong type or range."""
        def need(ok, name, what):
            if not ok:
                raise InputError(f"parameter {name}={getattr(self, name)!r}: {what}")

        need(_is_int(self.arms) and self.arms >= 1, "arms", "must be an integer >= 1")
        need(self.basal_mode in BASAL_MODES, "basal_mode", f"must be one of {', '.join(BASAL_MODES)}")
        need(self.polarity in ("auto", "dark", "bright"), "polarity", "must be auto, dark or bright")
        need(self.background in ("none", "median", "mog2"), "background", "must be none, median or mog2")
        need(self.threshold in ("otsu", "triangle") or (_is_number(self.threshold) and 0 <= self.threshold <= 255),
             "threshold", "must be 'otsu', 'triangle' or a grey level in [0, 255]")
        for name in ("alpha", "delta", "epsilon", "stop_distance", "max_length_change", "max_hole_fraction"):
            need(_is_number(getattr(self, name)) and getattr(self, name) > 0, name, "must be a positive number")
        need(_is_int(self.smooth) and self.smooth >= 0, "smooth", "must be an integer >= 0")
        need(self.smooth_ends in ("reflect", "clamp"), "smooth_ends", "must be reflect or clamp")
        need(_is_int(self.n_points) and self.n_points >= 2, "n_points", "must be an integer >= 2")
        need(_is_int(self.min_area) and self.min_area >= 1, "min_area", "must be an integer >= 1")
        need(self.fmm_order in (1, 2), "fmm_order", "must be 1 or 2")
        need(self.max_tip_jump is None or (_is_number(self.max_tip_jump) and self.max_tip_jump > 0),
             "max_tip_jump", "must be a positive number or null")
        need(self.basal is None or _is_point(self.basal), "basal", "must be [x, y] in pixels")
        if self.tips is not None:
            need(isinstance(self.tips, (list, tuple)) and all(_is_point(t) for t in self.tips),
                 "tips", "must be a list of [x, y] points")
            need(len(self.tips) == self.arms, "tips", f"must hold one point per arm ({self.arms})")
        need(self.basal_mode != "track" or self.basal_track, "basal_track",
             "basal_mode 'track' needs a CSV file with columns frame, x, y")
        need(self.roi is None or (len(self.roi) == 4 and all(_is_int(v) for v in self.roi)), "roi",
             "must be [x, y, w, h] integers")

    def resolved_mode(self) -> str:
        if self.basal_mode != "auto":
            return self.basal_mode
        return "end" if self.arms == 1 else "max-distance"

    @classmethod
    def from_dict(cls, values: dict) -> "SkeletonParams":
        """Build from a dict (a config entry, a JSON blob); unknown keys are an error."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise InputError(f"unknown skeletonize parameter(s): {', '.join(unknown)}; known: {', '.join(sorted(known))}")
        return cls(**values)


def _is_number(v) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool) and np.isfinite(v)


def _is_int(v) -> bool:
    return isinstance(v, (int, np.integer)) and not isinstance(v, bool)


def _is_point(v) -> bool:
    return isinstance(v, (list, tuple, np.ndarray)) and len(v) == 2 and all(_is_number(c) for c in v)


@dataclass
class FrameResult:
    """The skeleton of one frame: curves [arms, N, 2], basal [2], tips [arms, 2] in frame pixels (x, y)."""

    points: np.ndarray
    basal: np.ndarray
    tips: np.ndarray
    reasons: list[list[str]]
    lengths: np.ndarray
    mask_area: int
    ms: float = 0.0
    mask: np.ndarray | None = None
    box: tuple[int, int, int, int] | None = None

    @property
    def ok(self) -> np.ndarray:
        return np.array([not r for r in self.reasons])


class Tracker:
    """Skeletonizes frames one after another, carrying s(t-1) and d^n(t-1) between them."""

    def __init__(self, params: SkeletonParams, track: dict | None = None):
        self.p = params
        self.mode = params.resolved_mode()
        self.track = track
        self.basal = None if params.basal is None else np.asarray(params.basal, float)
        self.tips = None if params.tips is None else np.asarray(params.tips, float)
        self.anchor = self.basal  # mode "end": the source of T, the middle of the last good curve
        self.polarity = params.polarity
        self.background = None
        self.recent_lengths = [deque(maxlen=9) for _ in range(params.arms)]
        self.start_points = None
        self.last_box = None

    # -- segmentation ------------------------------------------------------------------------
    def segment(self, gray):
        """The body mask, searched first in a window around the previous body (fast), else everywhere."""
        p = self.p
        image, polarity = gray, self.polarity
        if self.background is not None:
            image, polarity = self.background(gray), "bright"
        seed = self._seed_point()
        window = self._search_window(gray.shape)
        if window is not None:
            x0, y0, x1, y1 = window
            fg, _ = foreground(image[y0:y1, x0:x1], p.threshold, polarity, None)
            seg = body_mask(fg, seed, min_area=p.min_area, origin=(x0, y0), frame_shape=gray.shape,
                            hole_fraction=p.max_hole_fraction)
            if seg is not None and _inside(seg.box, window, gray.shape):
                self.last_box = seg.box
                return seg
        fg, used = foreground(image, p.threshold, polarity, seed)
        if self.polarity == "auto" and self.background is None:
            self.polarity = used  # decided once, on the first frame
        seg = body_mask(fg, seed, min_area=p.min_area, hole_fraction=p.max_hole_fraction)
        self.last_box = None if seg is None else seg.box
        return seg

    def _search_window(self, shape):
        if self.last_box is None or self.polarity == "auto":
            return None
        grow = int(self.p.epsilon) + 10
        x0, y0, x1, y1 = self.last_box
        H, W = shape
        return max(x0 - grow, 0), max(y0 - grow, 0), min(x1 + grow, W), min(y1 + grow, H)

    def _seed_point(self):
        for point in (self.anchor, self.basal):
            if point is not None:
                return point
        return None

    # -- one frame ----------------------------------------------------------------------------
    def __call__(self, gray: np.ndarray, index: int) -> FrameResult:
        p = self.p
        seg = self.segment(gray)
        if seg is None:
            return self._flagged(["empty_mask"])
        x0, y0 = seg.box[:2]
        offset = np.array([x0, y0], float)
        mask, D = seg.mask, distance_field(seg.mask)
        if self.start_points is None:
            if self.mode == "track" and self.basal is None:
                if index not in self.track:
                    raise InputError(f"the basal track has no entry for the first frame ({index})")
                self.basal = np.asarray(self.track[index], float)
            self._start(mask, D, offset, gray.shape)
        source = self._basal_source(mask, D, offset, index)
        if source is None and self.mode == "end":
            source = self._restart(mask, D, offset)
        if source is None:
            return self._flagged(["basal_lost"], seg)
        try:
            T = travel_time(mask, D, source, p.alpha, p.fmm_order)
        except ValueError as exc:  # scikit-fmm: no front inside the body
            return self._flagged([f"travel_time_failed ({exc})"], seg)
        T, T_raw = extend_outside(T, mask), T
        if self.mode == "end":
            result = self._end_to_end(D, T, T_raw, mask, source, seg, offset)
            if LOST & set(result.reasons[0]):
                # tracking slipped (after a coil, a fast turn): find both ends afresh, once
                source = self._restart(mask, D, offset)
                if source is not None:
                    T_raw = travel_time(mask, D, source, p.alpha, p.fmm_order)
                    result = self._end_to_end(D, extend_outside(T_raw, mask), T_raw, mask, source, seg, offset)
        else:
            tips = track_tips(T_raw, mask, self.tips - offset, p.epsilon)
            result = self._arm_curves(D, T, source, tips, seg, offset)
        self._update(result)
        return result

    def _flagged(self, reasons: list[str], seg=None):
        """A frame with no curves: every arm flagged with ``reasons``."""
        arms, n = self.p.arms, self.p.n_points
        return FrameResult(np.full((arms, n, 2), np.nan), np.full(2, np.nan), np.full((arms, 2), np.nan),
                           [list(reasons) for _ in range(arms)], np.zeros(arms), 0 if seg is None else seg.area,
                           mask=None if seg is None else seg.mask, box=None if seg is None else seg.box)

    def _basal_source(self, mask, D, offset, index):
        """s(t) in box coordinates, from the mode's rule (mode "end": the body's middle); None when lost."""
        p, mode = self.p, self.mode
        if mode == "track":
            if index not in self.track:
                return None
            point = snap_inside(D, np.asarray(self.track[index]) - offset, radius=3.0)
        elif mode == "end":
            point = snap_inside(D, self.anchor - offset, radius=max(3.0, p.epsilon / 4))
        elif mode == "max-distance":
            point = basal_max_distance(D, mask, self.basal - offset, p.epsilon)
        else:
            point = basal_on_line(D, mask, self.basal - offset, p.epsilon,
                                  "row" if mode == "fixed-row" else "column")
        return point

    def _frame_flags(self, seg, D):
        why = []
        if seg.touches_border:
            why.append("touches_border")
        if seg.self_contact:
            why.append("self_contact")
        return why

    def _path(self, D, T, start, source):
        """(path [n, 2] from ``start`` (a tip) to ``source``, backtracked and end-refined, None),
        or (None, reason) when the descent failed."""
        p = self.p
        h, w = D.shape
        path, status = bt.descend(T, start[0], start[1], source[0], source[1], p.delta, p.stop_distance,
                                  int(4 * (h + w) / p.delta), int(np.ceil(10.0 / p.delta)))
        if status != bt.REACHED and np.hypot(*(path[-1] - source)) > 3 * p.stop_distance:
            return None, "backtrack_stalled" if status == bt.STALLED else "backtrack_step_cap"
        path = np.vstack((path, source))
        return (bt.refine_end(path, D, p.delta) if p.refine_ends else path), None

    def _curve(self, path_from_basal, offset):
        """Eq. 5 smoothing, then the cubic curve through about one smoothed point per pixel."""
        smoothed = moving_average(path_from_basal, self.p.smooth, self.p.smooth_ends)
        step = max(1, int(round(1.0 / self.p.delta)))
        if step > 1 and len(smoothed) > 2 * step:
            smoothed = np.vstack((smoothed[:-1:step], smoothed[-1:]))
        curve = resample(smoothed, self.p.n_points) + offset
        return curve, curve_length(curve)

    def _arm_curves(self, D, T, source, tips, seg, offset):
        """One curve per arm, from the basal point s(t) to each tip (the paper's scheme)."""
        p = self.p
        points = np.full((p.arms, p.n_points, 2), np.nan)
        out_tips = np.full((p.arms, 2), np.nan)
        lengths = np.zeros(p.arms)
        reasons = []
        for arm in range(p.arms):
            why = self._frame_flags(seg, D)
            if np.isnan(tips[arm, 0]):
                reasons.append(why + ["tip_lost"])
                continue
            path, failure = self._path(D, T, tips[arm], source)
            if failure:
                reasons.append(why + [failure])
                continue
            points[arm], lengths[arm] = self._curve(path[::-1], offset)
            out_tips[arm] = path[0] + offset
            if self._at_search_edge(out_tips[arm], self.tips[arm]):
                why.append("tip_at_search_edge")
            reasons.append(why + self._length_and_jump_flags(arm, lengths[arm], out_tips[arm]))
        return FrameResult(points, source + offset, out_tips, reasons, lengths, seg.area,
                           mask=seg.mask, box=seg.box)

    def _end_to_end(self, D, T, T_raw, mask, source, seg, offset):
        """Mode "end": the travel time starts in the body's middle, both ends are found like tips
        (identity kept by assignment) and the two backtracked halves are joined through the middle.

        Near the source the two halves converge onto one point that may sit off the ridge, so the
        stretch within the source's depth plus the stop distance is left to the cubic curve.
        """
        p = self.p
        previous = np.vstack((self.basal, self.tips[0])) - offset
        ends = track_tips(T_raw, mask, previous, p.epsilon)
        why = self._frame_flags(seg, D)
        if np.isnan(ends).any():
            return self._flagged(why + ["tip_lost"], seg)
        halves = []
        for end in ends:
            path, failure = self._path(D, T, end, source)
            if failure:
                return self._flagged(why + [failure], seg)
            gap = np.hypot(*(path - source).T) > bt._bilinear(D, source[0], source[1]) + p.stop_distance
            halves.append(path[gap] if gap.sum() >= 2 else path)
        curve, length = self._curve(np.vstack((halves[0], halves[1][::-1])), offset)
        basal, tip = halves[0][0] + offset, halves[1][0] + offset
        if self._at_search_edge(basal, self.basal) or self._at_search_edge(tip, self.tips[0]):
            why.append("tip_at_search_edge")
        why += self._length_and_jump_flags(0, length, tip)
        if np.hypot(*(basal - self.basal)) > (p.max_tip_jump or p.epsilon):
            why.append("basal_jump")
        if not why or not ({"tip_jump", "basal_jump"} & set(why)):
            self.anchor = _midpoint(curve)
        return FrameResult(curve[None], basal, tip[None], [why], np.array([length]), seg.area,
                           mask=seg.mask, box=seg.box)

    def _at_search_edge(self, end, previous) -> bool:
        """The refined end lies on the rim of the search disc: the body's end may lie beyond it.

        Tested on the refined end, not on the raw maximum of T, which on a thick round end slides
        along the cap's rim to the disc's edge even when the end has hardly moved.
        """
        return bool(np.hypot(*(end - previous)) > self.p.epsilon - 1.5)

    def _length_and_jump_flags(self, arm, length, tip):
        why = []
        recent = self.recent_lengths[arm]
        if len(recent) >= 3:
            reference = float(np.median(recent))
            if abs(length - reference) > self.p.max_length_change * reference:
                why.append("length_change")
        jump = self.p.max_tip_jump or self.p.epsilon
        if np.hypot(*(tip - self.tips[arm])) > jump:
            why.append("tip_jump")
        return why

    def _update(self, result: FrameResult):
        """Carry the state to the next frame; flagged arms keep tracking unless their tip is suspect."""
        if np.isfinite(result.basal).all() and "basal_jump" not in result.reasons[0]:
            self.basal = result.basal.copy()
        for arm, why in enumerate(result.reasons):
            if not (LOST - {"tip_at_search_edge"}) & set(why):
                self.tips[arm] = result.tips[arm]
            if not why:
                self.recent_lengths[arm].append(result.lengths[arm])

    def _restart(self, mask, D, offset):
        """Mode "end", middle lost: find both ends afresh, keeping the last frame's orientation."""
        try:
            basal, anchor, tips = automatic_start(mask, D, 1, self.p.alpha, "end")
        except (InputError, ValueError):
            return None
        basal, tip = basal + offset, tips[0] + offset
        if np.hypot(*(tip - self.basal)) + np.hypot(*(basal - self.tips[0])) < \
                np.hypot(*(basal - self.basal)) + np.hypot(*(tip - self.tips[0])):
            basal, tip = tip, basal
        self.basal, self.tips, self.anchor = basal, tip[None], anchor + offset
        return anchor

    # -- first frame ----------------------------------------------------------------------------
    def _start(self, mask, D, offset, frame_shape):
        """Check the user's first-frame points, or choose them (see :func:`automatic_start`)."""
        x0, y0 = offset.astype(int)
        if x0 == 0 and y0 == 0 and mask.shape == tuple(frame_shape):
            seed = "" if self._seed_point() is None else " (does the basal point lie on the background?)"
            raise InputError(f"the body fills the first frame from edge to edge: the segmentation took the "
                             f"background for the body{seed}; set --polarity dark or bright, or --threshold")
        for name, point in [("basal", self.basal)] + [(f"tip {i + 1}", t) for i, t in enumerate(
                [] if self.tips is None else self.tips)]:
            if point is not None and self.mode != "track" and snap_inside(D, point - offset, 3.0) is None:
                raise InputError(f"the {name} point ({point[0]:.1f}, {point[1]:.1f}) is outside the body in the "
                                 f"first frame; pick a point on the body or leave it out for the automatic start")
        if self.tips is None or self.basal is None:
            given = None if self.basal is None else self.basal - offset
            basal, anchor, tips = automatic_start(mask, D, self.p.arms, self.p.alpha, self.mode, given)
            if self.tips is not None:  # tips given, basal chosen: keep the user's tips
                tips = self.tips - offset
            self.basal, self.anchor, self.tips = basal + offset, anchor + offset, tips + offset
        elif self.mode == "end":
            path = geodesic(mask, D, snap_inside(D, self.basal - offset, 3.0),
                            snap_inside(D, self.tips[0] - offset, 3.0), self.p.alpha)
            self.anchor = path[len(path) // 2] + offset
        self.start_points = {"basal": np.round(self.basal, 2).tolist(), "tips": np.round(self.tips, 2).tolist()}


def _midpoint(curve):
    """The point halfway along a curve [n, 2] by arc length (curves are equally spaced)."""
    return curve[len(curve) // 2].copy()


def _inside(box, window, shape) -> bool:
    """The body's box lies inside the search window (or the window reaches the frame edge there)."""
    H, W = shape
    return all((b > w or w == 0) for b, w in ((box[0], window[0]), (box[1], window[1]))) and \
        all((b < w or w == e) for b, w, e in ((box[2], window[2], W), (box[3], window[3], H)))


def automatic_start(mask, D, arms, alpha, mode, given_basal=None):
    """First-frame basal point, basal anchor and tips with no clicks.

    One arm: the two ends of the longest geodesic path through the body (the farthest point, in
    travel time, from the farthest point from the deepest point); the thicker end is the basal
    end (a fish's head). Several arms: the basal point at the maximum of D, the tips at the ``arms``
    highest well-separated maxima of the travel time from it, numbered clockwise from the top.

    Returns (basal [2], anchor [2], tips [arms, 2]) in the coordinates of ``mask``.
    """
    deepest = argmax_in(D, mask)
    if arms > 1 or given_basal is not None:
        basal = deepest if given_basal is None else given_basal
        T = travel_time(mask, D, basal, alpha)
        tips = farthest_tips(T, mask, arms, min_separation=max(2.0 * float(D.max()), 5.0), source_xy=basal)
        if tips is None:
            raise InputError(f"automatic start found fewer than {arms} separate arm ends in the first frame; "
                             "give --basal and --tip points, or fewer --arms")
        return basal, basal, tips
    end_a = argmax_in(travel_time(mask, D, deepest, alpha), mask)
    end_b = argmax_in(travel_time(mask, D, end_a, alpha), mask)
    path = geodesic(mask, D, end_a, end_b, alpha)  # from end_b to end_a
    # the raw maxima of T can sit anywhere on a round end's rim: move both to the extreme points
    path = bt.refine_end(bt.refine_end(path, D, 0.5)[::-1], D, 0.5)[::-1]
    end_a, end_b = path[-1], path[0]
    depth = D[np.clip(path[:, 1].round().astype(int), 0, D.shape[0] - 1),
              np.clip(path[:, 0].round().astype(int), 0, D.shape[1] - 1)]
    fifth = max(1, len(path) // 5)
    b_is_thicker = depth[:fifth].mean() > depth[-fifth:].mean()
    basal_end, tip_end = (end_b, end_a) if b_is_thicker else (end_a, end_b)
    if mode == "end":
        return basal_end, path[len(path) // 2], tip_end[None]
    anchor = anchor_point(D, np.ascontiguousarray(path if b_is_thicker else path[::-1]))
    return anchor, anchor, tip_end[None]


def geodesic(mask, D, source, start, alpha):
    """The minimal path [n, 2] (x, y) from ``start`` to ``source`` through the body (eq. 3)."""
    T = extend_outside(travel_time(mask, D, source, alpha), mask)
    path, _ = bt.descend(T, start[0], start[1], source[0], source[1], 0.5, 1.0, int(8 * sum(mask.shape)), 40)
    return np.vstack((path, source))


def anchor_point(D, curve):
    """A point on ``curve`` [n, 2] a little way in from its first end, where the ridge is well defined."""
    j, _ = bt._ridge_join(D, np.ascontiguousarray(curve))
    return curve[max(j, 1)] if j >= 0 else curve[len(curve) // 10]


# -- the video loop ------------------------------------------------------------------------------

def read_track(path) -> dict[int, tuple[float, float]]:
    """Annotated basal points from a CSV with columns frame, x, y; linear between annotated frames."""
    path = Path(path)
    if not path.exists():
        raise InputError(f"basal track not found: {path} (a CSV with columns frame, x, y)")
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    try:
        data = np.array([[float(r["frame"]), float(r["x"]), float(r["y"])] for r in rows])
    except (KeyError, ValueError) as exc:
        raise InputError(f"basal track {path} must have numeric columns frame, x, y ({exc})") from None
    if len(data) == 0:
        raise InputError(f"basal track {path} has no rows")
    data = data[np.argsort(data[:, 0])]
    frames = np.arange(int(data[0, 0]), int(data[-1, 0]) + 1)
    xs, ys = np.interp(frames, data[:, 0], data[:, 1]), np.interp(frames, data[:, 0], data[:, 2])
    return {int(f): (float(x), float(y)) for f, x, y in zip(frames, xs, ys)}


def skeletonize_video(source, outdir, params: SkeletonParams | None = None, progress: bool = True,
                      preview: bool = True, workers: int = 1) -> Path:
    """Skeletonize every frame of ``source`` (video, image folder, TIFF, image) into ``outdir``.

    Writes skeleton.npz, frames.csv and preview.png (docs/formats.md) and returns the npz path.
    If a frame raises an unexpected error, what was computed so far is still written.

    With ``workers`` > 1 a long video is cut into that many consecutive chunks tracked in parallel
    processes (the fast-marching solver holds the GIL). Each chunk after the first starts with the
    automatic start a few frames early; on those overlapping frames its arms are matched to the
    previous chunk's (and, for an end-to-end body, its orientation), so arm identity runs through
    the whole video. A chunk that cannot be matched is tracked again from the previous chunk's points;
    a chunk that fails unexpectedly makes the whole video run sequentially (which writes what it
    computed even if it fails too).
    """
    params = params or SkeletonParams()
    frames = open_frames(source, params.roi, params.frames, params.channel)
    if params.resolved_mode() == "track":
        read_track(params.basal_track)  # fail early on a bad track file
    background = _background_model(params, source)
    ranges = _chunk_ranges(frames, workers)
    if len(ranges) == 1:
        return _track_range(source, params, frames.start, frames.stop, outdir, background,
                            progress=progress, preview=preview, final=True)["path"]
    return _track_parallel(source, params, ranges, outdir, background, progress, preview, frames.fps)


#: frames tracked twice at a chunk boundary, to match the arms of neighbouring chunks
OVERLAP = 12
MIN_CHUNK = 400


def _chunk_ranges(frames, workers: int):
    """[(start, stop), ...] consecutive ranges; stop of chunk k is the start of chunk k+1."""
    n = len(frames)
    if workers <= 1 or n > 10**9 or n < 2 * MIN_CHUNK:
        return [(frames.start, frames.start + n if n < 10**9 else frames.stop)]
    workers = min(workers, n // MIN_CHUNK)
    edges = [int(e) for e in np.linspace(frames.start, frames.start + n, workers + 1).round()]
    return list(zip(edges[:-1], edges[1:]))


def _track_range(source, params, start, stop, outdir, background, progress=True, preview=True,
                 final=False, counter=None):
    """Track frames [start, stop) into ``outdir``: skeleton.npz when ``final``, else the raw curves
    and the per-frame records (a chunk of a parallel run). Returns a summary dict."""
    from tqdm import tqdm

    from .output import SkeletonWriter

    params = SkeletonParams.from_dict({**asdict(params), "frames": (start, stop)})
    frames = open_frames(source, params.roi, params.frames, params.channel)
    track = read_track(params.basal_track) if params.resolved_mode() == "track" else None
    tracker = Tracker(params, track)
    tracker.background = background
    writer = SkeletonWriter(outdir, params.arms, params.n_points)
    first, complete = None, False
    try:
        bar = tqdm(frames, total=len(frames), unit="frame", mininterval=1.0, desc="skeletonize",
                   disable=not progress or len(frames) < 200)
        for index, gray in _prefetch(bar):
            tick = time.perf_counter()
            result = tracker(gray, index)
            result.ms = 1e3 * (time.perf_counter() - tick)
            writer.add(index, result)
            if first is None:
                first = (gray, result)
                if preview:
                    from .plots.preview import save_preview
                    save_preview(Path(outdir) / "preview.png", *first)
            if counter is not None and len(writer.records) % 25 == 0:
                with counter.get_lock():
                    counter.value += 25
        complete = True
    finally:
        used = asdict(params)
        used.update(tracker.start_points or {}, basal_mode=tracker.mode, polarity=tracker.polarity,
                    source=str(source), complete=complete)
        summary = {"params": used, "records": writer.records, "raw": writer.raw_path, "dir": Path(outdir)}
        if final:
            summary["path"] = writer.close(frames.fps, used)
        else:
            writer.raw.close()
            writer.csv_file.close()
    if first is None:
        raise InputError(f"no frame of {source} could be read in the range {start}:{stop}")
    return summary


_COUNTER = None  # frames done, shared by the chunk workers of a parallel run (for the progress bar)


def _set_counter(counter):
    global _COUNTER
    _COUNTER = counter


def _chunk_worker(source, params, start, stop, outdir, background, first):
    """One chunk of a parallel run, in its own process. The first chunk keeps the start points;
    the others start afresh (keeping the fixed row or column of the basal point)."""
    if not first:
        keep_basal = params.resolved_mode() in ("fixed-row", "fixed-column")
        params = SkeletonParams.from_dict({**asdict(params), "tips": None,
                                           "basal": params.basal if keep_basal else None})
    return _track_range(source, params, start, stop, outdir, background, progress=False,
                        preview=first, counter=_COUNTER)


def _track_parallel(source, params, ranges, outdir, background, progress, preview, fps):
    import multiprocessing as mp
    import shutil
    import tempfile
    from concurrent.futures import ProcessPoolExecutor

    from tqdm import tqdm

    from .output import SkeletonWriter, read_raw_frame

    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    # the first frame fixes the start points every chunk must agree with (and fails early)
    probe = _track_range(source, params, ranges[0][0], ranges[0][0] + 1, tempfile.mkdtemp(dir=outdir),
                         background, progress=False, preview=False)
    shutil.rmtree(probe["dir"])
    fixed = {k: probe["params"][k] for k in ("basal", "tips") if probe["params"].get(k) is not None}
    fixed.update(basal_mode=probe["params"]["basal_mode"], polarity=probe["params"]["polarity"])
    params = SkeletonParams.from_dict({**asdict(params), **fixed})
    work = Path(tempfile.mkdtemp(prefix="chunks-", dir=outdir))
    jobs = [(start if k == 0 else start - OVERLAP, stop) for k, (start, stop) in enumerate(ranges)]
    total = ranges[-1][1] - ranges[0][0]
    try:
        # fork where the platform has it: the workers start at once, with the library already loaded
        context = mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")
        counter = context.Value("i", 0)
        with ProcessPoolExecutor(len(jobs), mp_context=context, initializer=_set_counter,
                                 initargs=(counter,)) as pool:
            futures = [pool.submit(_chunk_worker, source, params, a, b, work / f"chunk{k}", background,
                                   k == 0) for k, (a, b) in enumerate(jobs)]
            with tqdm(total=total, unit="frame", desc="skeletonize", disable=not progress, mininterval=1.0) as bar:
                while not all(f.done() for f in futures):
                    time.sleep(0.5)
                    bar.n = min(counter.value, total)
                    bar.refresh()
            chunks = []
            for k, future in enumerate(futures):
                try:
                    chunks.append(future.result())
                except InputError:
                    if k == 0:
                        raise
                    chunks.append(None)  # e.g. no automatic start on a coiled frame: tracked on below
                except Exception:  # an unexpected failure: the sequential run writes what it computes
                    chunks = None
                    break
        if chunks is None:
            return _track_range(source, params, ranges[0][0], ranges[-1][1], outdir, background,
                                progress=progress, preview=preview, final=True)["path"]
        writer = SkeletonWriter(outdir, params.arms, params.n_points)
        previous = None
        for k, ((start, stop), chunk) in enumerate(zip(ranges, chunks)):
            mapping = None if chunk is None else (_identity(previous, chunk, params) if k else _IDENTITY)
            if mapping is None:  # no match at the boundary: track this chunk on from the last one
                chunk = _track_range(source, SkeletonParams.from_dict({**asdict(params), **_points_of(
                    previous["records"][-OVERLAP - 1 if len(previous["records"]) > OVERLAP else -1])}),
                    start - OVERLAP, stop, work / f"retry{k}", background, progress=False, preview=False)
                mapping = _IDENTITY
            for i, record in enumerate(chunk["records"]):
                if k and record[0] < start:
                    continue
                curves = read_raw_frame(chunk["raw"], i, params.arms, params.n_points)
                writer.add(record[0], _relabel(record, curves, mapping))
            previous = chunk
        if preview and (work / "chunk0" / "preview.png").exists():
            shutil.move(work / "chunk0" / "preview.png", outdir / "preview.png")
        used = {**chunks[0]["params"], "frames": [ranges[0][0], ranges[-1][1]], "workers": len(ranges),
                "complete": all(c is not None and c["params"]["complete"] for c in chunks)}
        return writer.close(fps, used)
    finally:
        shutil.rmtree(work, ignore_errors=True)


_IDENTITY = (None, False)


def _points_of(record):
    """First-frame points (for SkeletonParams) from a record of the frame before a chunk."""
    _, basal, tips, *_ = record
    return {"basal": tuple(map(float, basal)), "tips": [tuple(map(float, t)) for t in tips]}


def _identity(previous, chunk, params, tolerance: float = 3.0):
    """(arm permutation, flipped) that maps ``chunk``'s arms onto ``previous``'s on their overlap.

    Returns None when no overlapping frame is ok in both, or the match is worse than ``tolerance`` px.
    """
    from scipy.optimize import linear_sum_assignment

    if previous is None:
        return None
    before = {r[0]: r for r in previous["records"][-3 * OVERLAP:]}
    for record in chunk["records"][:OVERLAP]:
        old = before.get(record[0])
        if old is None or not all(not w for w in old[3]) or not all(not w for w in record[3]):
            continue
        cost = np.hypot(*(old[2][:, None] - record[2][None]).transpose(2, 0, 1))
        rows, perm = linear_sum_assignment(cost)
        if params.resolved_mode() == "end":
            straight = np.hypot(*(old[1] - record[1])) + cost[0, 0]
            flipped = np.hypot(*(old[1] - record[2][0])) + np.hypot(*(old[2][0] - record[1]))
            if min(straight, flipped) / 2 > tolerance:
                return None
            return (None, flipped < straight)
        if cost[rows, perm].max() > tolerance:
            return None
        return (perm, False)
    return None


def _relabel(record, curves, mapping):
    """A FrameResult from a chunk's record with its arms permuted / its orientation flipped."""
    index, basal, tips, reasons, lengths, area, ms = record
    perm, flipped = mapping
    if perm is not None:
        curves, tips, lengths = curves[perm], tips[perm], lengths[perm]
        reasons = [reasons[a] for a in perm]
    if flipped:
        curves, basal, tips = curves[:, ::-1], tips[0].copy(), basal[None].copy()
    return FrameResult(curves, basal, tips, reasons, lengths, area, ms)


def _background_model(params: SkeletonParams, source):
    if params.background == "none":
        return None
    if params.background == "mog2":
        return Mog2Background()
    frames = open_frames(source, params.roi, params.frames, params.channel)
    count = min(len(frames), 10**6)
    picks = np.unique(np.linspace(frames.start, frames.start + count - 1, 50).astype(int))
    sample = [gray for pick in picks
              for _, gray in open_frames(source, params.roi, (pick, pick + 1), params.channel)]
    return MedianBackground(sample)


def _prefetch(iterable, depth: int = 8):
    """Iterate in a background thread, so decoding (OpenCV releases the GIL) overlaps the solve."""
    import queue
    import threading

    q: queue.Queue = queue.Queue(maxsize=depth)
    done, stop = object(), threading.Event()

    def worker():
        try:
            for item in iterable:
                if stop.is_set():
                    return
                q.put(item)
        except BaseException as exc:  # handed to the consumer
            q.put(exc)
        q.put(done)

    thread = threading.Thread(target=worker, daemon=True)
    thread.start()
    try:
        while (item := q.get()) is not done:
            if isinstance(item, BaseException):
                raise item
            yield item
    finally:
        stop.set()
        while thread.is_alive():  # let the reader see the stop and release the video
            try:
                q.get(timeout=0.1)
            except queue.Empty:
                pass
