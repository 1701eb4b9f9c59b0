"""Orientation kept over a stretch (mode "end"): after a restart whose new ends the last frame's
positions could not tell apart (or a restart out of a fold), which end is basal is decided over the
next frames, not by one, from what tells the ends apart:

- a body with a thick end (a larva, a fish): the thicker end, as the automatic start, must be the
  same end on :data:`FRAMES` frames in a row;
- a body whose ends are alike (a worm): the end it moves towards. A worm crawls in its own track,
  each point of its body moving along the body towards its head, and it crawls head first most of
  the time: before the restart, the run saw which of its ends led on most good frames (its habit,
  HABIT_FRAMES); after it, the ends must lead so, or the other way round, on FRAMES frames in a row,
  within HABIT_FRAMES frames. A body that never showed a habit (one that only wriggles in place), or
  whose motion does not decide in time, keeps the orientation the positions give, unflagged.

Until then every frame is flagged ``orientation_unsure``; a decision for the other end turns that
frame's curve round. Only a body with a thick end, or with a habit of motion, has a head to get
wrong: its first FRAMES good frames tell whether its ends differ (they all vote for one end), and
a body whose ends are alike also keeps its length (:attr:`Orientation.steady_length`)."""
from __future__ import annotations

import numpy as np

#: frames in a row whose thicker end, or whose leading end, must agree before the orientation counts as decided
FRAMES = 3
#: the ends' widths must differ by this factor for a frame to tell (else it does not vote)
RATIO = 1.15
#: the habit: the body moved along itself on HABIT_FRAMES good frames or more so far, towards the same
#: end on three quarters of them (a worm backs up for a few seconds before a turn, and crawls head
#: first over minutes); a stretch not decided within HABIT_FRAMES frames ends undecided (the
#: positions' orientation kept, as for a body with no habit)
HABIT_FRAMES = 25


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


def leading_end(previous, curve) -> int:
    """+1: from ``previous`` to ``curve`` (the same body's curves, basal end first, equally spaced)
    the body moved along itself towards its basal end (curve[0]), -1: towards its tip end, 0: it
    moved more across itself than along (a wriggle in place, noise)."""
    tangent = np.gradient(curve, axis=0)
    tangent /= np.maximum(np.hypot(*tangent.T), 1e-9)[:, None]
    step = curve - previous
    along = -(step * tangent).sum(axis=1)  # towards curve[0]
    across = step[:, 0] * tangent[:, 1] - step[:, 1] * tangent[:, 0]
    moved = float(np.median(along))
    return int(np.sign(moved)) if abs(moved) > float(np.median(np.abs(across))) else 0


def turned_round(result) -> None:
    """Swap the ends of the one curve of ``result`` (basal <-> tip, the points reversed)."""
    result.points[0] = result.points[0][::-1].copy()
    result.basal, result.tips[0] = result.tips[0].copy(), np.array(result.basal, float)
    result.tracked = None  # a traced faint end is now the basal end, followed as it is


class Orientation:
    """Whether the orientation is being decided, the votes of the stretch so far, and the body's
    habit of motion."""

    def __init__(self, steady: float | None = None):
        self.steady = steady  # the length change a body with ends alike may show (see steady_length)
        self.votes = None  # None: decided
        self.first = []    # the votes of the first good frames, until the body is known
        self.thick_end = None  # the body has a thick end (None: not known yet)
        self.leads = [0, 0]  # good frames so far on which the body moved towards its basal end, its tip end
        self.previous = None  # the last frame's curve, in this frame's orientation

    @property
    def steady_length(self) -> float | None:
        """For :func:`sss.track.flags.length_changed`: a body whose ends are alike (a worm) keeps its
        length, and may change it only by its own variation or ``steady`` of it; None for another body
        (a larva's traced tail, a fish bending out of the plane) or one not yet known."""
        return self.steady if self.thick_end is False else None

    def habit(self) -> int:
        """+1: the body moves towards its basal end (see HABIT_FRAMES), -1: towards its tip end, 0: no habit."""
        basal, tip = self.leads
        if basal + tip < HABIT_FRAMES or 4 * max(basal, tip) < 3 * (basal + tip):
            return 0
        return 1 if basal > tip else -1

    def restarted(self, told_by_position: bool, after_fold: bool) -> None:
        if (self.thick_end or (self.thick_end is False and self.habit())) and (not told_by_position or after_fold):
            self.votes = []
        self.previous = None  # the ends found afresh: the last curve may be the other way round

    def judge(self, result, D, offset) -> None:
        """This frame's votes; during a stretch, decided (and the curve turned round when the votes
        are for the other end) once FRAMES votes in a row agree, else ``orientation_unsure``."""
        if not np.isfinite(result.points[0]).all():
            return
        curve = result.points[0]
        lead = leading_end(self.previous, curve) if self.previous is not None else 0
        self.previous = curve.copy()
        if self.thick_end is None and not result.reasons[0]:
            self.first.append(vote(curve, D, offset))
            if len(self.first) == FRAMES:
                self.thick_end = self.first[0] != 0 and len(set(self.first)) == 1
        if self.votes is None:
            if not result.reasons[0] and lead:
                self.leads[lead < 0] += 1
            return
        self.votes.append(vote(curve, D, offset) if self.thick_end else lead * self.habit())
        last = self.votes[-FRAMES:]
        if len(last) == FRAMES and last[0] != 0 and all(v == last[0] for v in last):
            if last[0] < 0:
                turned_round(result)
                self.previous = result.points[0].copy()
            self.votes = None
        elif len(self.votes) >= HABIT_FRAMES and not self.thick_end:
            self.votes = None  # its motion does not tell: undecided, as for a body with no habit
        elif "orientation_unsure" not in result.reasons[0]:
            result.reasons[0].append("orientation_unsure")
