"""The first frame's points with no clicks (automatic start), the user's points checked, and the
restart that finds both ends of a body afresh when tracking slipped."""
from __future__ import annotations

import numpy as np

from .. import backtrack as bt
from ..errors import InputError
from ..fields import extend_outside, travel_time
from ..params import SkeletonParams
from ..endpoints import argmax_in, farthest_tips, snap_inside
from .flags import body_length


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
    # the ends by unit speed (alpha 0: geodesic length inside the body), so that a thin side branch
    # such as a fin, slow at speed exp(alpha D), is not taken for an end of the body
    end_a = argmax_in(travel_time(mask, D, deepest, 0.0), mask)
    end_b = argmax_in(travel_time(mask, D, end_a, 0.0), mask)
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
    """The minimal path [n, 2] (x, y) from ``start`` to ``source`` through the body (eq. 3).

    The speed exp(alpha D) spans exp(alpha D.max()): 1e8 across a body 37 px in half-width (a fish
    filmed close), whose travel time from one end is then so flat over the wide body that the
    descent from the other end stalls on it, and a path stopped there and joined straight to the
    source put the start's ends and middle anywhere (the sunfish's first frame). Where the descent
    stops more than 3 px short, the path is the two descents from the ends to the body's deepest
    point in its travel time, joined there: the source the tracker itself uses in mode "end", from
    which the front fills the wide body first and each descent runs down a steep slope."""
    T = extend_outside(travel_time(mask, D, source, alpha), mask)
    path, reached = _descent(T, start, source, mask.shape)
    if not reached:
        middle = argmax_in(D, mask)
        T = extend_outside(travel_time(mask, D, middle, alpha), mask)
        (first, first_reached), (second, second_reached) = (_descent(T, end, middle, mask.shape)
                                                            for end in (start, source))
        if first_reached and second_reached:
            return np.vstack((first, middle, second[::-1]))
    return np.vstack((path, source))


def _descent(T, start, goal, shape) -> tuple[np.ndarray, bool]:
    """(the descent of ``T`` from ``start`` towards ``goal``, goal not included; whether it came within
    3 px of it, as :func:`sss.track.curves.backtracked_path` takes a stalled descent)."""
    path, status = bt.descend(T, start[0], start[1], goal[0], goal[1], 0.5, 1.0, int(8 * sum(shape)), 40)
    return path, status == bt.REACHED or bool(np.hypot(*(path[-1] - goal)) <= 3.0)


def anchor_point(D, curve):
    """A point on ``curve`` [n, 2] a little way in from its first end, where the ridge is well defined."""
    j, _ = bt._ridge_join(D, np.ascontiguousarray(curve))
    return curve[max(j, 1)] if j >= 0 else curve[len(curve) // 10]


def first_points(mask, D, offset, frame_shape, params, mode, basal, tips, guessed_polarity: bool):
    """(basal [2], anchor [2] or None, tips [arms, 2]) in frame pixels for the first frame with a
    body: the user's points checked against the body, the missing ones chosen
    (:func:`automatic_start`). The anchor (the seed of the next frames' masks and, in mode "end",
    the source of T) is None when both points were given in another mode: the tracker keeps its own.

    ``mask`` and ``D`` cover the box at ``offset`` (x0, y0) of a frame of ``frame_shape``; ``basal``
    and ``tips`` are the user's points in frame pixels or None; ``guessed_polarity``: the polarity
    was chosen automatically (a body filling the frame then means it chose the background).
    """
    x0, y0 = offset.astype(int)
    if guessed_polarity and x0 == 0 and y0 == 0 and mask.shape == tuple(frame_shape):
        raise InputError("the body fills the first frame from edge to edge: the automatic polarity may have "
                         "taken the background for the body (is the basal point on the body?), or the largest "
                         "thing the threshold holds is the scene (chamber lines, walls, a rim): set --polarity "
                         "dark or bright if the body really fills the frame, else a --threshold; for several "
                         "animals --animals N with --background temporal, for one --include X Y W H")
    for name, point in [("basal", basal)] + [(f"tip {i + 1}", t) for i, t in enumerate([] if tips is None else tips)]:
        if point is not None and mode != "track" and snap_inside(D, point - offset, 3.0) is None:
            raise InputError(f"the {name} point ({point[0]:.1f}, {point[1]:.1f}) is outside the body in the "
                             f"first frame; pick a point on the body or leave it out for the automatic start")
    if tips is None or basal is None:
        given = None if basal is None else basal - offset
        try:
            chosen_basal, anchor, chosen_tips = automatic_start(mask, D, params.arms, params.alpha, mode, given)
        except InputError:  # (one of ValueError's: its own message, as it is)
            raise
        except ValueError:  # the fast-marching front found no body at the given basal point
            raise InputError(f"the basal point ({basal[0]:.1f}, {basal[1]:.1f}) is not on the body "
                             "in the first frame; pick a point on the body or leave it out") from None
        if tips is not None:  # tips given, basal chosen: keep the user's tips
            chosen_tips = tips - offset
        return chosen_basal + offset, anchor + offset, chosen_tips + offset
    if mode != "end":
        return basal, None, tips
    path = geodesic(mask, D, snap_inside(D, basal - offset, 3.0), snap_inside(D, tips[0] - offset, 3.0),
                    params.alpha)
    return basal, path[len(path) // 2] + offset, tips


def restart_ends(mask, D, offset, alpha, last_basal, last_tip):
    """Mode "end", middle lost: both ends found afresh, (basal [2], tip [2]) in frame pixels, the
    anchor [2] in the coordinates of ``mask`` and whether the last ends told the orientation, or None. The last frame's orientation is kept where
    it tells (one assignment of the new ends to the last ones nearer by 10 %), else the automatic
    start's own (the thicker end basal, as on the first frame)."""
    try:
        basal, anchor, tips = automatic_start(mask, D, 1, alpha, "end")
    except (InputError, ValueError):
        return None
    basal, tip = basal + offset, tips[0] + offset
    straight = np.hypot(*(basal - last_basal)) + np.hypot(*(tip - last_tip))
    swapped = np.hypot(*(tip - last_basal)) + np.hypot(*(basal - last_tip))
    told = abs(swapped - straight) >= 0.1 * max(straight, swapped, 1.0)
    if told and swapped < straight:  # else no telling by position: the thicker end is basal, as on the
        basal, tip = tip, basal      # first frame, to be confirmed over the next frames (sss.track.orientation)
    return basal, tip, anchor, told


#: the automatic start waits for a body within this ratio of the recording's area (``params.body_area``):
#: a speck of the floor is a few percent of it, the animal half out of view (whose ends would be wrong)
#: less than half, the smudge of a blurred opening more than twice
START_RATIO = 2.0
#: frames in a row with a body shorter than the user's epsilon before that is an error
TOO_SHORT_FRAMES = 3


class StartGate:
    """Whether the automatic start may start on a frame's body, for the parameters ``params``."""

    def __init__(self, params):
        self.p = params
        self.too_short = 0  # frames in a row with a body shorter than epsilon

    def __call__(self, seg, D, mode: str) -> list[str]:
        """The reasons (empty: none) the start refuses the body ``seg`` (its distance field ``D``):
        ``not_the_body`` when its area is not within START_RATIO of the recording's (a speck of the
        floor, a blurred opening's smudge); mode "end", ``body_too_short`` when it is shorter than
        epsilon (both its ends would fall in one search disc). With an epsilon the user set,
        TOO_SHORT_FRAMES such frames in a row mean the body is known and epsilon is wrong for it."""
        p = self.p
        if p.body_area is not None and abs(np.log(seg.area / p.body_area)) > np.log(START_RATIO):
            return ["not_the_body"]
        length = body_length(seg.mask.sum(), D)
        if mode != "end" or p.epsilon < length:
            return []
        self.too_short += 1
        if p.epsilon != SkeletonParams.epsilon and self.too_short >= TOO_SHORT_FRAMES:
            raise InputError(f"epsilon = {p.epsilon:g} px is longer than the body (about {length:.0f} px in "
                             f"{self.too_short} frames): both ends would fall in one search disc; give a smaller "
                             "--epsilon")
        return ["body_too_short"]
