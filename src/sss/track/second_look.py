"""A second look at a frame whose strict mask misses a faint part of the body.

``threshold: auto`` decides once per recording between the strict mask (hysteresis) and the
sensitive one (adaptive on a blurred frame, :mod:`sss.segment.choose`), on the evidence of frames
spread over it. Where it chose the strict mask, a single frame may still lose a faint tail to grain,
blur, compression or interlacing: the lenient check (``faint_extension``) then finds a faint part of
the body beyond an end. That frame is tracked again, from the state the tracker had before it, on
the sensitive candidate's mask, and the second curve replaces the first only when it passes every
check of the first and its length is the body's usual one (within the recent good lengths' own
spread, or the reach of the sensitive mask's blur at both ends): a mask that joins a speck or the
background beyond the tip is longer than the body.
Otherwise the first result and its flags stand.
"""
from __future__ import annotations

import copy
from collections import deque

import numpy as np

from ..segment.choose import sensitive_segmenter
from .result import FrameResult

#: the Tracker's attributes carried from frame to frame: what a second look restores
CARRIED = ("basal", "tips", "anchor", "recent_lengths", "recent_areas", "recovery", "orientation", "motion",
           "start_points", "gate", "pending", "last_curve", "last_folded", "prior")


def misses_faint_part(result: FrameResult) -> bool:
    """Whether the lenient check found a faint part of the body beyond an end of an arm's curve."""
    return any("faint_extension" in why for why in result.reasons)


def usual_length(length: float, recent, slack: float) -> bool:
    """Whether ``length`` lies within the body's own variation of its ``recent`` good lengths (three
    or more of them): three robust standard deviations of them, or ``slack`` px where they hardly vary."""
    recent = np.asarray(recent, float)
    if len(recent) < 3:
        return False
    median = float(np.median(recent))
    spread = 1.4826 * float(np.median(np.abs(recent - median)))
    return abs(length - median) <= max(3 * spread, slack)


class SecondLook:
    """The sensitive candidate's segmenter for a :class:`sss.track.tracker.Tracker` and the areas of
    the masks it gave (``area_change`` compares a mask with masks of its own kind)."""

    def __init__(self, segmenter, memory: int):
        self.segmenter = segmenter
        self.areas = deque(maxlen=memory)
        # the sensitive mask's blur moves each end out by up to two of its standard deviations
        self.slack = 4.0 * segmenter.p.presmooth

    @classmethod
    def of(cls, params, background, memory: int) -> "SecondLook | None":
        """For resolved ``params`` whose ``second_look`` is set (``threshold: auto`` chose the strict
        mask), else None."""
        segmenter = sensitive_segmenter(params, background)
        return None if segmenter is None else cls(segmenter, memory)

    @staticmethod
    def state(tracker) -> dict:
        """A copy of what ``tracker`` carries from frame to frame (shared references kept shared)."""
        state = copy.deepcopy({k: getattr(tracker, k) for k in CARRIED})
        if tracker.floor is not None:  # what the floor's checks remember of the recent frames
            state["floor"] = copy.copy(tracker.floor.tapers), copy.copy(tracker.floor.checked)
        return state

    @staticmethod
    def restore(tracker, state: dict) -> None:
        for k in CARRIED:
            setattr(tracker, k, state[k])
        if tracker.floor is not None:
            tracker.floor.tapers, tracker.floor.checked = state["floor"]

    def __call__(self, tracker, frame, index: int) -> FrameResult:
        """``frame`` tracked by ``tracker`` (:meth:`sss.track.tracker.Tracker.frame`); where its strict
        mask misses a faint part, again from the state before it on the sensitive mask: the second
        result where its every arm is ok at its usual length, else the first (and the state after it)."""
        before = self.state(tracker)
        first = tracker.frame(frame, index)
        if tracker.start_points is None or not misses_faint_part(first):
            return first
        after = self.state(tracker)
        self.restore(tracker, before)
        tracker.recent_areas, strict_areas = self.areas, tracker.recent_areas
        second = tracker.frame(frame, index, None, self.segmenter)
        self.areas, tracker.recent_areas = tracker.recent_areas, strict_areas
        if all(not why and usual_length(length, tracker.recent_lengths[arm], self.slack)
               for arm, (why, length) in enumerate(zip(second.reasons, second.lengths))):
            return second
        self.restore(tracker, after)
        return first
