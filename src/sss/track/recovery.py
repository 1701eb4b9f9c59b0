"""Recovery of lost arms (several-armed bodies): an arm that was lost, jumped, or shared a tip or a
path with another arm is searched for again on every frame, wider than epsilon, among the
well-separated maxima of T that no held arm has taken; identity by assignment against the arms'
last good tips and directions (from the basal point). The tracker holds one :class:`Recovery`."""
from __future__ import annotations

import numpy as np

from ..fields import subpixel_peak
from . import flags

#: reasons of the mask or its surroundings, after which an arm is tracked on as it was; after any
#: other reason (a lost or jumped tip, a length change, a shared tip or path) it is searched afresh
KEEP = {"touches_border", "self_contact", "low_contrast", "partial_body", "area_change", "faint_extension"}
#: a candidate farther than this many times max(max_tip_jump, epsilon) from the last good tip is not
#: that arm; the reach grows by epsilon per frame since that good frame, up to MAX_REACH times
REACH, MAX_REACH = 2.0, 4.0
#: the weight of a pi/4 turn of the arm's direction, in units of the reach
TURN = 0.5


def candidates(T, mask, size: float) -> np.ndarray:
    """float [k, 2] (x, y, sub-pixel): the maxima of T on the body that are the maximum of their own
    ``size`` x ``size`` square (well separated: one per tentacle, not the bumps along its side)."""
    from scipy.ndimage import maximum_filter  # only when an arm is searched for: not at start-up

    filled = np.where(mask, T, -np.inf)
    k = max(3, int(size) | 1)
    peaks = (filled == maximum_filter(filled, size=k, mode="constant", cval=-np.inf)) & mask & np.isfinite(filled)
    rows, cols = np.nonzero(peaks)
    field = np.where(mask, T, np.nan)
    return np.array([subpixel_peak(field, r, c) for r, c in zip(rows, cols)], float).reshape(-1, 2)


def _angle(a, b) -> np.ndarray:
    """Absolute angle (rad) between the vectors a [..., 2] and b [..., 2]."""
    cross = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return np.abs(np.arctan2(cross, (a * b).sum(-1)))


def assign(cands, searched, good_tips, good_dirs, basal, held_tips, reach: float, separation: float):
    """{arm: candidate (x, y)} for the ``searched`` arms: candidates within ``separation`` of a held
    arm's tip are taken; the rest go by one linear assignment on the distance to each arm's last
    good tip (at most ``reach``, per arm) plus its turn about the basal point since then."""
    if not len(cands) or not searched:
        return {}
    held = np.asarray(held_tips, float).reshape(-1, 2)
    if len(held):
        free = np.hypot(*(cands[:, None] - held[None]).transpose(2, 0, 1)).min(1) >= separation
        cands = cands[free]
    if not len(cands):
        return {}
    arms = list(searched)
    dist = np.hypot(*(cands[None] - good_tips[arms][:, None]).transpose(2, 0, 1))
    turn = _angle(cands[None] - basal, good_dirs[arms][:, None])
    reach = np.broadcast_to(np.asarray(reach, float), (len(arms),))[:, None]
    cost = np.where(dist <= reach, dist / reach + TURN * turn / (np.pi / 4), 1e6)
    from scipy.optimize import linear_sum_assignment

    rows, cols = linear_sum_assignment(cost)
    return {arms[r]: cands[c] for r, c in zip(rows, cols) if cost[r, c] < 1e6}


class Recovery:
    """The arms' last good tips and directions, and which arms are searched for on the next frame."""

    def __init__(self, params):
        self.p = params
        self.good_tips = None   # [arms, 2] frame coordinates
        self.good_dirs = None   # [arms, 2] tip - basal at that frame
        self.good_basal = None
        self.search = set()
        self.since = None       # [arms] frames since each arm's last good frame
        self.recovered = set()  # arms placed by the search on this frame

    def reach(self, arms) -> np.ndarray:
        step = max(self.p.max_tip_jump or 0.0, self.p.epsilon)
        return np.minimum(REACH * step + self.p.epsilon * (self.since[arms] - 1), MAX_REACH * step)

    def tips(self, T, mask, tips, offset, basal, references) -> np.ndarray:
        """``tips`` (box coordinates, from the epsilon search) with the searched arms placed afresh;
        also the arms whose tips coincide (within 5 px): the one farther from its last good tip is
        searched for. An arm searched for and not found keeps its epsilon tip. A recovered arm's tip
        (frame coordinates) is written into ``references``, the tracker's previous tips, against
        which the search-edge and jump checks then judge it (its assignment was the check)."""
        self.recovered = set()
        if self.good_tips is None:
            return tips
        tips = tips.copy()
        search = set(self.search)
        for a, b in zip(*np.triu_indices(len(tips), 1)):
            if np.hypot(*(tips[a] - tips[b])) < 5.0:
                far = [np.hypot(*(tips[k] + offset - self.good_tips[k])) for k in (a, b)]
                search.add(int((a, b)[int(np.argmax(far))]))
        if not search:
            return tips
        held = [tips[k] for k in range(len(tips)) if k not in search and np.isfinite(tips[k]).all()]
        found = assign(candidates(T, mask, self.p.epsilon), sorted(search), self.good_tips - offset,
                       self.good_dirs, basal - offset, held, self.reach(sorted(search)), max(4.0, self.p.epsilon / 2))
        for arm, xy in found.items():
            tips[arm] = xy
            references[arm] = xy + offset
            self.recovered.add(arm)
        return tips

    def moved(self, point, previous, arm, limit: float) -> bool:
        """tip_jump / basal_jump (``arm`` "basal"): ``point`` moved farther than ``limit`` from the
        previous frame's ``previous`` and from the last good frame's (an end back where it was before
        a few frames that cut it short has not jumped)."""
        good = self.good_basal if arm == "basal" else None if self.good_tips is None else self.good_tips[arm]
        return flags.moved_farther(point, previous, limit) and (good is None or flags.moved_farther(point, good, limit))

    def jumps(self, result, before, motion, held_still: bool) -> list[str]:
        """Mode "end", after a restart: basal_jump / tip_jump against the ends ``before`` it and the last
        good ones, as far as ``motion`` (:class:`sss.track.motion.EndMotion`) lets each end move (the tip
        of a body ``held_still`` at its basal end swings); those ``result`` does not carry yet."""
        (basal, tips), tip = before, result.followed[0]
        return [name for name, hit in (("basal_jump", self.moved(result.basal, basal, "basal", motion.jump(0))),
                                       ("tip_jump", self.moved(tip, tips[0], 0, motion.jump(1, held_still))))
                if hit and name not in result.reasons[0]]

    def update(self, result, start_tips, start_basal) -> None:
        """Record the good arms of ``result`` and choose the arms to search for on the next frame
        (``start_tips``, ``start_basal``: the ends before the first good frame)."""
        if self.good_tips is None:
            self.good_tips, self.good_basal = np.array(start_tips, float), np.array(start_basal, float)
            self.good_dirs = self.good_tips - self.good_basal
            self.since = np.zeros(len(self.good_tips), int)
        self.since += 1
        self.search = set()
        if not any(result.reasons) and np.isfinite(result.basal).all():
            self.good_basal = np.array(result.basal, float)
        tips = result.followed
        for arm, why in enumerate(result.reasons):
            if not why and np.isfinite(tips[arm]).all():
                self.good_tips[arm] = tips[arm]
                self.good_dirs[arm] = tips[arm] - result.basal
                self.since[arm] = 0
            elif set(why) - KEEP or not np.isfinite(tips[arm]).all():
                self.search.add(arm)
