"""How far an end may move in one frame, from the body's own size and the ends' own recent motion.

The paper searches each tip within a disc of radius epsilon around the previous one. A fixed radius
is right for one speed and one size only: a long body's tail beating fast leaves the disc on every
frame (``tip_at_search_edge``), while a larger disc lets a slow end reach a side branch (a fish's
pectoral fin near its head). So each end's disc follows that end: epsilon, or MARGIN times the
median step the end took over its last STEPS frames, whichever is longer, but never more than
JUMP_SHARE of the body's recent length. An end that moved farther than that share of the length
(or ``max_tip_jump`` when given) has jumped (``tip_jump`` / ``basal_jump``): no tail beat of a
moving body moves a tip that far; a swap of the ends, an end on another body, moves it about a whole
length. The free end of a body held still at its other end (a head-fixed larva) may swing within
the whole length: a swap of the ends moves the held end too.
"""
from __future__ import annotations

import statistics
from collections import deque

import numpy as np

#: an end may move this share of its curve's recent good length in one frame before that is a jump: a
#: swap of the ends moves them a whole length, a tail tip beating fast (a head-fixed larva: up to 0.5 of
#: its length per frame) less
JUMP_SHARE = 0.5
#: an end's search disc: MARGIN times its median step over its last STEPS frames (a steady end moves
#: about as far as it did; a beat's fastest step is about 1.6 times its mean; one slip of a blunt end
#: along its rim does not widen the disc)
MARGIN, STEPS = 2.0, 5


class EndMotion:
    """The recent steps of a tracker's ends: mode "end" (``one_curve``), 0 the basal end and 1 the
    tip, both of the one curve whose recent good lengths are ``lengths[0]``; else each arm's tip, on
    the curve of ``lengths[arm]``."""

    def __init__(self, epsilon: float, max_tip_jump: float | None, one_curve: bool, lengths: list):
        self.epsilon, self.max_tip_jump = float(epsilon), max_tip_jump
        self.lengths = [lengths[0], lengths[0]] if one_curve else lengths
        self.steps = [deque(maxlen=STEPS) for _ in self.lengths]

    def radius(self, end: int) -> float:
        """The search disc of ``end``, px."""
        wanted = MARGIN * statistics.median(self.steps[end]) if self.steps[end] else 0.0
        if self.lengths[end] and wanted > self.epsilon:
            wanted = min(wanted, JUMP_SHARE * statistics.median(self.lengths[end]))
        return max(self.epsilon, float(wanted))

    def step(self, end: int) -> float:
        """The median step of ``end`` over its last STEPS frames, px (0 before any)."""
        return float(statistics.median(self.steps[end])) if self.steps[end] else 0.0

    def radii(self) -> list[float]:
        return [self.radius(end) for end in range(len(self.steps))]

    def jump(self, end: int, swinging: bool = False) -> float:
        """How far ``end`` may move in one frame before that is a jump, px; ``swinging``: the end is
        the free end of a body held still at its other (:func:`sss.track.flags.held_still`), which
        may swing anywhere within the body's length (a head-fixed larva's tail tip moved 0.58 of it
        in one frame on the shared recording), not JUMP_SHARE of it."""
        if self.max_tip_jump:
            return float(self.max_tip_jump)
        lengths = self.lengths[end]
        share = 1.0 if swinging else JUMP_SHARE
        return max(self.epsilon, share * statistics.median(lengths)) if lengths else self.epsilon

    def carried(self, before, after) -> None:
        """The ends were carried from ``before`` to ``after`` (frame px [ends, 2], None unknown)."""
        for end, (old, new) in enumerate(zip(before, after)):
            if old is not None and new is not None and np.isfinite(old).all() and np.isfinite(new).all():
                self.steps[end].append(float(np.hypot(*(np.asarray(new) - np.asarray(old)))))
