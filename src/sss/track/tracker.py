"""The Tracker: one frame after another, carrying s(t-1), d^n(t-1) and the recent good lengths and
areas between them; the only place in the library that keeps state from frame to frame."""
from __future__ import annotations

import statistics
from collections import deque

import numpy as np

from .. import backtrack as bt
from ..errors import InputError
from ..fields import distance_field, extend_outside
from ..segment.choose import make_segmenter
from ..endpoints import basal_max_distance, basal_on_line, snap_inside, track_tips
from . import flags
from .curves import backtracked_path, end_between_eyes, end_on_axis, ends_at_edges, smooth_curve, travel_time_from
from .faint_end import FaintFloor, continue_tip, misses_faint_end
from .motion import EndMotion
from .orientation import Orientation
from .recovery import Recovery
from .result import FrameResult, flagged_result
from .second_look import SecondLook
from .self_contact import carried_prior, through_contact
from .start import StartGate, first_points, restart_ends

#: good frames whose lengths and areas are kept as the reference of length_change / area_change
GOOD_MEMORY = 75


class Tracker:
    """Skeletonizes frames one after another, carrying s(t-1) and d^n(t-1) between them.

    ``track``: the annotated basal point per frame (mode "track"); ``background``: a background
    model for the segmentation (:mod:`sss.segment.background`). Mode "end": a resolved ``faint_ends``
    continues the tip along its faint end (:mod:`sss.track.faint_end`), ``faint_check`` flags a frame
    whose mask misses one; a body touching itself is tracked through (:mod:`sss.track.self_contact`)."""

    def __init__(self, params, track: dict | None = None, background=None):
        self.p = params
        self.mode = params.resolved_mode()
        self.track = track
        self.segmenter = make_segmenter(params, background)
        self.second_look = SecondLook.of(params, background, GOOD_MEMORY)  # where the strict mask misses a faint part
        self.floor = FaintFloor.of(params, params.presmooth)
        self.basal = None if params.basal is None else np.asarray(params.basal, float)
        self.tips = None if params.tips is None else np.asarray(params.tips, float)
        self.anchor = self.basal  # mode "end": the source of T, the middle of the last good curve
        self.recent_lengths = [deque(maxlen=GOOD_MEMORY) for _ in range(params.arms)]
        self.recent_areas = deque(maxlen=GOOD_MEMORY)
        self.recovery = Recovery(params)  # several arms: lost arms searched for afresh
        self.orientation = Orientation(params.max_extension)  # mode "end": decided over a stretch after a restart
        self.motion = EndMotion(params.epsilon, params.max_tip_jump, self.mode == "end", self.recent_lengths)
        self.start_points, self.gate = None, StartGate(params)  # the automatic start waits for the body
        self.pending = {}       # end -> where it jumped to on the last frame (see _update)
        self.last_curve, self.last_folded = None, False  # mode "end": the previous good frame's curve; a fold
        self.prior = None  # mode "end": the last good curve and the frames since (sss.track.self_contact)

    @property
    def polarity(self) -> str:
        return self.segmenter.polarity

    def flagged(self, reasons: list[str], seg=None) -> FrameResult:
        """A frame with no curves: every arm flagged with ``reasons``."""
        return flagged_result(self.p.arms, self.p.n_points, reasons, seg)

    def __call__(self, frame: np.ndarray, index: int, given: np.ndarray | None = None) -> FrameResult:
        """Skeletonize one frame (grey uint8 [H, W], or BGR [H, W, 3] for the colour options);
        ``given``: an external mask of the frame that replaces the segmentation."""
        result = self.second_look(self, frame, index) if self.second_look and given is None else \
            self.frame(frame, index, given)
        if self.start_points is None:  # a frame the start refused leaves nothing behind (an empty opening)
            self.segmenter.forget()
        return result

    def frame(self, frame, index, given=None, segmenter=None) -> FrameResult:
        """One frame, segmented by ``segmenter`` (default: the run's)."""
        p = self.p
        segmenter = segmenter or self.segmenter
        gray, bgr = segmenter.grey(frame)
        min_area = max(p.min_area, int(0.25 * statistics.median(self.recent_areas))) if self.recent_areas else None
        seed = self.anchor if self.anchor is not None else self.basal
        seg = segmenter.segment(gray, bgr, given, seed, min_area)
        if seg is None:
            return self.flagged(["empty_mask"])
        if seg.low_contrast and self.start_points is None:
            return self.flagged(["low_contrast"], seg)  # no automatic start on a blank or noise frame
        offset = np.array(seg.box[:2], float)
        mask, D = seg.mask, distance_field(seg.mask)
        if self.start_points is None:
            refused = self.gate(seg, D, self.mode)
            if refused:
                return self.flagged(refused, seg)
            self._start(mask, D, offset, gray.shape, index)
        before = self.basal.copy(), self.tips.copy()
        source = self._basal_source(mask, D, offset, index)
        restarted = source is None and self.mode == "end"
        if restarted:
            source = self._restart(mask, D, offset)
        if source is None:
            return self.flagged(["basal_lost"], seg)
        T_raw = travel_time_from(mask, D, source, p)
        if T_raw is None:
            return self.flagged(["travel_time_failed"], seg)
        if self.mode == "end":
            result = self._end_to_end(D, T_raw, mask, source, seg, offset, gray)
            result = through_contact(self, result, seg, offset)  # a body touching itself, from its last curve
            if not restarted and flags.LOST & set(result.reasons[0]):
                # tracking slipped (after a coil, a fast turn): find both ends afresh, once
                source = self._restart(mask, D, offset)
                T_raw = None if source is None else travel_time_from(mask, D, source, p)
                if T_raw is not None:
                    result, restarted = self._end_to_end(D, T_raw, mask, source, seg, offset, gray), True
            if restarted:  # judge the jump against the last good ends, not the restarted ones
                held = flags.held_still(result.points[0], self.last_curve)  # (a head-fixed larva's tail swings)
                result.reasons[0] += self.recovery.jumps(result, before, self.motion, held)
            self.orientation.judge(result, D, offset)
            ends = [tuple(i for i in (0, -1) if i not in result.contact_ends)]  # those clear of a contact
        else:
            found = track_tips(T_raw, mask, self.tips - offset, self.motion.radii())
            tips = self.recovery.tips(T_raw, mask, found, offset, source + offset, self.tips)  # a recovered arm's tip is its reference
            result = self._arm_curves(D, extend_outside(T_raw, mask), source, tips, seg, offset, gray.shape)
            ends = [(-1,)] * p.arms
        # every mask, a hysteresis of the frame too: its lenient level holds a quarter of the core's
        # contrast, and a tail may fade below that while it stands out of the noise
        flags.faint_extensions(result, gray, seg, ends, p.max_extension, self.segmenter.frame_polarity(gray, seed),
                               self.segmenter.p.noise_sigmas, self.floor)
        self._update(result)
        return result

    def _start(self, mask, D, offset, frame_shape, index):
        """Check the user's first-frame points, or choose them (see :func:`sss.track.start.first_points`)."""
        if self.mode == "track" and self.basal is None:
            if index not in self.track:
                raise InputError(f"the basal track has no entry for the first frame ({index})")
            self.basal = np.asarray(self.track[index], float)
        guessed = self.p.polarity == "auto" and self.segmenter.uses_image_threshold()
        self.basal, anchor, self.tips = first_points(mask, D, offset, frame_shape, self.p, self.mode, self.basal,
                                                     self.tips, guessed)
        if anchor is not None:
            self.anchor = anchor
        self.start_points = {"basal": np.round(self.basal, 2).tolist(), "tips": np.round(self.tips, 2).tolist()}

    def _restart(self, mask, D, offset):
        """Mode "end": both ends found afresh (:func:`sss.track.start.restart_ends`); the source in box
        coordinates, or None."""
        found = restart_ends(mask, D, offset, self.p.alpha, self.basal, self.tips[0])
        if found is None:
            return None
        self.basal, tip, anchor, told = found
        self.orientation.restarted(told, self.last_folded)
        self.tips, self.anchor = tip[None], anchor + offset
        return anchor

    def _basal_source(self, mask, D, offset, index):
        """s(t) in box coordinates, from the mode's rule (mode "end": the body's middle); None when lost."""
        p, mode = self.p, self.mode
        if mode == "track":
            return snap_inside(D, np.asarray(self.track[index]) - offset, radius=3.0) if index in self.track else None
        if mode == "end":
            return snap_inside(D, self.anchor - offset, radius=max(3.0, p.epsilon / 4))
        if mode == "max-distance":
            return basal_max_distance(D, mask, self.basal - offset, p.epsilon)
        return basal_on_line(D, mask, self.basal - offset, p.epsilon, "row" if mode == "fixed-row" else "column")

    def _arm_flags(self, arm, length, tip, swinging=False) -> list[str]:
        why = ["length_change"] if flags.length_changed(length, self.recent_lengths[arm], self.p.max_length_change,
                                                        self.orientation.steady_length) else []
        limit = self.motion.jump(1 if self.mode == "end" else arm, swinging)
        return why + (["tip_jump"] if self.recovery.moved(tip, self.tips[arm], arm, limit) else [])

    def _arm_curves(self, D, T, source, tips, seg, offset, frame_shape):
        """One curve per arm, from the basal point s(t) to each tip (the paper's scheme)."""
        p = self.p
        points, out_tips = np.full((p.arms, p.n_points, 2), np.nan), np.full((p.arms, 2), np.nan)
        lengths, reasons = np.zeros(p.arms), []
        for arm in range(p.arms):
            why = flags.mask_flags(seg, self.recent_areas, p.max_area_change)
            if np.isnan(tips[arm, 0]):
                reasons.append(why + ["tip_lost"])
                continue
            path, failure = backtracked_path(D, T, tips[arm], source, p)
            if failure:
                reasons.append(why + [failure])
                continue
            points[arm], lengths[arm] = smooth_curve(path[::-1], offset, p)
            out_tips[arm] = path[0] + offset
            if flags.at_search_edge(out_tips[arm], self.tips[arm], self.motion.radius(arm)):
                why.append("tip_at_search_edge")
            reasons.append(why + self._arm_flags(arm, lengths[arm], out_tips[arm]))
        flags.share_tips(out_tips, reasons, max(5.0, p.stop_distance))
        flags.share_paths(points, reasons)
        flags.border_arms(reasons, points, frame_shape)
        return FrameResult(points, source + offset, out_tips, reasons, lengths, seg.area, mask=seg.mask, box=seg.box)

    def _end_to_end(self, D, T_raw, mask, source, seg, offset, gray):
        """Mode "end": the travel time starts in the body's middle, both ends are found like tips
        (identity kept by assignment) and the two backtracked halves are joined through the middle.

        Near the source the two halves converge onto one point that may sit off the ridge, so the
        stretch within the source's depth plus the stop distance is left to the cubic curve.
        """
        p = self.p
        T = extend_outside(T_raw, mask)
        radii = self.motion.radii()
        ends = track_tips(T_raw, mask, np.vstack((self.basal, self.tips[0])) - offset, radii)
        why = flags.mask_flags(seg, self.recent_areas, p.max_area_change)
        if np.isnan(ends).any():
            return self.flagged(why + ["tip_lost"], seg)
        halves = []
        for end in ends:
            path, failure = backtracked_path(D, T, end, source, p)
            if failure:
                return self.flagged(why + [failure], seg)
            gap = np.hypot(*(path - source).T) > bt._bilinear(D, source[0], source[1]) + p.stop_distance
            halves.append(path[gap] if gap.sum() >= 2 else path)
        halves[0] = end_on_axis(halves[0], D, halves[1])  # the basal end is the thicker one: a head between its eyes
        box_grey = gray[seg.box[1]:seg.box[3], seg.box[0]:seg.box[2]]
        halves[0] = end_between_eyes(halves[0], D, box_grey, self.polarity)
        halves = ends_at_edges(halves, D, box_grey, self.polarity)  # not in a dark head's blurred halo
        curve, length = smooth_curve(np.vstack((halves[0], halves[1][::-1])), offset, p)
        mask_curve, mask_length = curve, length
        curve, length = continue_tip(self.floor, curve, length, gray, D, offset, self.polarity, self.recent_lengths[0],
                                     p.max_extension)
        basal, tip = halves[0][0] + offset, halves[1][0] + offset  # followed: the mask's ends
        if flags.at_search_edge(basal, self.basal, radii[0]) or flags.at_search_edge(tip, self.tips[0], radii[1]):
            why.append("tip_at_search_edge")
        why += self._arm_flags(0, length, tip, flags.held_still(curve, self.last_curve))
        if self.recovery.moved(basal, self.basal, "basal", self.motion.jump(0)) or flags.basal_hops(curve, self.last_curve):
            why.append("basal_jump")
        if flags.folded(basal, tip, length, self.recent_lengths[0], seg.area, D):
            why.append("folded")
        elif flags.retraced(curve, D, offset):
            why.append("retraced")
        if not ({"tip_jump", "basal_jump", "folded"} & set(why)):
            self.anchor = curve[len(curve) // 2].copy()  # the middle by arc length (equally spaced)
        if not why and misses_faint_end(self.floor, mask_curve, mask_length, gray, D, offset, self.polarity,
                                        p.max_extension, halves):
            why.append("faint_extension")
        # the reported tip: the traced or completed one
        shown, followed = (curve[-1:].copy(), tip[None]) if curve is not mask_curve else (tip[None], None)
        return FrameResult(curve[None], basal, shown, [why], np.array([length]), seg.area,
                           mask=seg.mask, box=seg.box, tracked=followed)

    def _update(self, result: FrameResult):
        """Carry the state to the next frame; flagged arms keep tracking unless their tip is suspect.

        An end flagged only for a jump is adopted once it is found again at the same place on the
        next frame (the body did move there, e.g. the automatic start's end was a fork of a fin):
        else a real move would stay flagged for ever."""
        why = set(result.reasons[0])
        before = np.array([self.basal, *self.tips] if self.mode == "end" else self.tips, float)
        # mode "end": the basal point is an end like the tip, held on the same failures (a fold)
        lost = self.mode == "end" and bool((flags.LOST - {"tip_at_search_edge", "basal_jump", "tip_jump"}) & why)
        # an end that jumped onto where the other end was is a swap, never adopted
        swapped = self.mode == "end" and "basal_jump" in why and \
            np.hypot(*(result.basal - self.tips[0])) < np.hypot(*(result.basal - self.basal))
        if np.isfinite(result.basal).all() and not lost and not swapped and \
                ("basal_jump" not in why or confirmed(self.pending, "basal", result.basal, self.p.epsilon)):
            self.basal = result.basal.copy()
        for arm, why in enumerate(result.reasons):
            suspect = (flags.LOST - {"tip_at_search_edge"}) & set(why)
            jumped_only = suspect and suspect <= {"tip_jump", "basal_jump"} and np.isfinite(result.followed[arm]).all()
            if not suspect or (jumped_only and confirmed(self.pending, ("tip", arm), result.followed[arm], self.p.epsilon)):
                self.tips[arm] = result.followed[arm]
            if not suspect:
                self.pending.pop(("tip", arm), None)
            if not why:
                self.recent_lengths[arm].append(result.lengths[arm])
        self.recovery.update(result, self.tips, self.basal)
        # the ends carried on (a jump held back is no step)
        self.motion.carried(before, [self.basal, *self.tips] if self.mode == "end" else self.tips)
        good = not any(result.reasons)
        if good:
            self.recent_areas.append(result.mask_area)
        if self.mode == "end":
            self.last_curve = result.points[0].copy() if good else None
            self.prior = carried_prior(self.prior, self.last_curve)
            self.last_folded = "folded" in result.reasons[0]


def confirmed(pending: dict, key, point, epsilon: float) -> bool:
    """``point`` lies within ``epsilon`` / 2 of where the same end jumped to on the frame before
    (``pending``: key -> that point, updated)."""
    previous = pending.get(key)
    pending[key] = np.array(point, float)
    return previous is not None and bool(np.hypot(*(point - previous)) < epsilon / 2)
