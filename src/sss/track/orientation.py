"""Orientation kept over a stretch (mode "end"): after a restart whose new ends the last frame's
positions could not tell apart (or a restart out of a fold), which end is basal is decided over the
next frames, not by one: the thicker end (as the automatic start) must be the same end on
:data:`FRAMES` frames in a row. Until then every frame is flagged ``orientation_unsure``; a decision
for the other end turns that frame's curve round. Only a body with a thick end has a head to get
wrong: its first FRAMES good frames must all vote for one end; a body whose ends do not differ so
(a worm) keeps the orientation the positions give, unflagged, as on its first frame."""
from __future__ import annotations

import numpy as np

#: frames in a row whose thicker end must agree before the orientation counts as decided
FRAMES = 3
#: the ends' widths must differ by this factor for a frame to tell (else it does not vote)
RATIO = 1.15


def end_widths(curve, D, offset, part: float = 0.2) -> tuple[float, float]:
    """Mean D (half-width, px) over the first and the last ``part`` of ``curve`` (frame px; D of the
    box at ``offset``)."""
    k = max(2, int(part * len(curve)))
    ij = np.round(curve - offset).astype(int)
    ij[:, 0] = np.clip(ij[:, 0], 0, D.shape[1] - 1)
    ij[:, 1] = np.clip(ij[:, 1], 0, D.shape[0] - 1)
    width = D[ij[:, 1], ij[:, 0]]
    return float(width[:k].mean()), float(width[-k:].mean())


def vote(curve, D, offset) -> int:
    """+1: the basal end (curve[0]) is the thicker, -1: the tip end is, 0: no telling."""
    basal, tip = end_widths(curve, D, offset)
    if basal > RATIO * tip:
        return 1
    return -1 if tip > RATIO * basal else 0


def turned_round(result) -> None:
    """Swap the ends of the one curve of ``result`` (basal <-> tip, the points reversed)."""
    result.points[0] = result.points[0][::-1].copy()
    result.basal, result.tips[0] = result.tips[0].copy(), np.array(result.basal, float)
    result.tracked = None  # a traced faint end is now the basal end, followed as it is


class Orientation:
    """Whether the orientation is being decided, and the votes of the stretch so far."""

    def __init__(self):
        self.votes = None  # None: decided
        self.first = []    # the votes of the first good frames, until the body is known
        self.thick_end = None  # the body has a thick end (None: not known yet)

    def restarted(self, told_by_position: bool, after_fold: bool) -> None:
        if self.thick_end and (not told_by_position or after_fold):
            self.votes = []

    def judge(self, result, D, offset) -> None:
        """During a stretch: this frame's vote; decided (and the curve turned round when the votes
        are for the tip end) once FRAMES votes in a row agree, else ``orientation_unsure``."""
        if not np.isfinite(result.points[0]).all():
            return
        if self.thick_end is None and not result.reasons[0]:
            self.first.append(vote(result.points[0], D, offset))
            if len(self.first) == FRAMES:
                self.thick_end = self.first[0] != 0 and len(set(self.first)) == 1
        if self.votes is None:
            return
        self.votes.append(vote(result.points[0], D, offset))
        last = self.votes[-FRAMES:]
        if len(last) == FRAMES and last[0] != 0 and all(v == last[0] for v in last):
            if last[0] < 0:
                turned_round(result)
            self.votes = None
        elif "orientation_unsure" not in result.reasons[0]:
            result.reasons[0].append("orientation_unsure")
