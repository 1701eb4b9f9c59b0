"""A body that touches or crosses itself (a worm's omega turn, a coil, a loop it crawls through),
tracked through the contact from its last good curve.

Where a body touches itself, the shortest path in its mask cuts across the contact and the curve
comes out short (``length_change``). But the last good curve says which parts of the body meet: two
points far apart along it (more than SEPARATION widths) that lie within their two half-widths plus
REACH widths of each other in the image. So the last curve is cut, at points clear of every contact, into
parts none of which touches itself (:func:`cut_points`), and each part is given its own side of the
mask (:func:`sss.track.contact.own_side`: no farther from it than from the other parts, by SLACK px;
a crossing's overlap stays on both sides). On its own side each part is one tube. Its geodesic runs
from the cut before it to the cut after it, the first and the last part's from the cut to the free
end found as every end is (the travel time's maximum near the end's last place); the parts' paths
joined make the body's curve (:func:`tracked_through`).

The frame is ok only where that curve passes the tracker's checks and explains the mask: its length
within the recent good lengths, its ends not jumped, every mask pixel within the body's greatest
half-width and GRID px of a part's path, and each part's own pixels (those no other side holds) of
its own path. The last good curve is held through flagged frames while the body moves less than half
its length (:func:`sss.track.contact.may_wait`). An end that lies at the contact (a head pressed
against the body's side) has its cap hidden: from a curve of the frame just before, the curve is held
to the body's recent length from its free end; else (both ends hidden, a path a width off that
length, a held curve off the mask) the frame is flagged ``self_contact``.
"""
from __future__ import annotations

import statistics
from dataclasses import replace

import cv2
import numpy as np

from ..curve import arc_length, curve_length
from ..endpoints import argmax_in_disc, track_tips
from ..fields import distance_field, extend_outside
from . import flags
from .contact import GRID, curve_distances, length_held, may_wait, mean_width, near, on_the_body, own_sides
from .curves import backtracked_path, smooth_curve, travel_time_from
from .result import FrameResult

#: two points of a curve closer than this many body widths along it are neighbours, not a contact
SEPARATION = 3.0
#: body widths beyond the two half-widths within which two parts of the last curve may touch now:
#: they may have come nearer in one frame, and the last curve's end may lie off in a tight bend
REACH = 1.0
#: px by which a pixel may lie farther from its own part than from another and still be its own: the
#: pixel grid (a 4-connected path through the middle of a crossing)
SLACK = 1.0


def contact_pairs(curve, half_width: float, reach: float = REACH) -> np.ndarray:
    """int [n, 2] (i < j): the index pairs of ``curve`` [N, 2] more than SEPARATION widths apart along
    it and within two ``half_width`` plus ``reach`` widths of each other in the image: those among the
    points a quarter of a half-width apart along it (a contact is a body width long or longer)."""
    curve = np.asarray(curve, float)
    s = arc_length(curve)
    stride = max(1, int(0.25 * half_width / max(s[-1] / max(len(curve) - 1, 1), 1e-9)))
    picked = np.arange(0, len(curve), stride)
    gaps = np.hypot(*(curve[picked, None] - curve[None, picked]).transpose(2, 0, 1))
    close = (gaps < 2 * half_width * (1 + reach)) & (s[None, picked] - s[picked, None] > SEPARATION * 2 * half_width)
    return picked[np.argwhere(close)]


def cut_points(curve, half_width: float, reach: float = REACH) -> list[int]:
    """Indices of ``curve`` at which to cut it so that no part holds a contact pair
    (:func:`contact_pairs`); [] where it touches nowhere.

    Each pair not yet parted is cut at its point farthest (along the curve) from every point of a
    contact, pairs taken in the order of their second point: a cut a width or more from any contact
    lies in one tube of the mask, where the parts join unambiguously."""
    pairs = contact_pairs(curve, half_width, reach)
    if not len(pairs):
        return []
    s = arc_length(np.asarray(curve, float))
    touching = np.zeros(len(s), bool)
    touching[pairs.ravel()] = True
    clearance = np.min(np.abs(s[:, None] - s[touching][None]), axis=1)  # along the curve to a contact
    cuts: list[int] = []
    for i, j in pairs[np.argsort(pairs[:, 1], kind="stable")]:
        if any(i < c < j for c in cuts):
            continue
        inside = np.arange(i + 1, j)
        best = inside[np.argmax(clearance[inside])]
        if clearance[best] < 2 * half_width:
            return []  # no point between them clear of the contact: where to part the body is not sure
        cuts.append(int(best))
    return sorted(cuts)


def pieces_of(curve, cuts, overlap: int) -> list[np.ndarray]:
    """The parts of ``curve`` between consecutive ``cuts`` (and its ends), each reaching ``overlap``
    points past its cuts, so that two parts share the tube around their cut."""
    bounds = [0, *cuts, len(curve) - 1]
    return [curve[max(a - overlap, 0):min(b + overlap, len(curve) - 1) + 1] for a, b in zip(bounds, bounds[1:])]


def carried_prior(prior, good_curve):
    """The (last good curve, frames since) a tracker carries on from ``prior`` after a frame whose curve
    was ``good_curve`` (None: flagged)."""
    if good_curve is not None:
        return good_curve, 0
    return None if prior is None else (prior[0], prior[1] + 1)


def through_contact(tracker, result, seg, offset):
    """``result`` (the frame's FrameResult, mode "end"), or where it is flagged the body tracked through
    a contact with itself (:func:`tracked_through`) when that is ok or only has an end at the contact."""
    if not result.reasons[0]:
        return result
    through = tracked_through(tracker, seg, offset)
    return through if through is not None and set(through.reasons[0]) <= {"self_contact"} else result


def tracked_through(tracker, seg, offset):
    """The FrameResult of the body of ``seg`` (the frame's mask, its box at ``offset``) tracked through
    its contact with itself from ``tracker``'s last good curve (mode "end"), or None where the last
    curve touches itself nowhere, a part has no path or the curve fails a check (the module's doc)."""
    p = tracker.p
    if tracker.prior is None or not tracker.recent_areas or not tracker.recent_lengths[0]:
        return None
    last, waited = tracker.prior
    length = float(statistics.median(tracker.recent_lengths[0]))
    if not np.isfinite(last).all() or not may_wait(waited, tracker.motion.step(0) or None,
                                                   tracker.motion.radius(0), length):
        return None  # the body has moved on too far since its last good curve to start from it
    half_width = 0.5 * mean_width(tracker.recent_areas, tracker.recent_lengths[0])
    local = last - offset
    cuts = cut_points(local, half_width)
    body = without_loops(seg, half_width)
    found = None if not cuts else _joined(tracker, body, seg.box, local, cuts, half_width)
    if found is None:
        return None
    curve, length, (basal, tip) = found
    why = [name for name in flags.mask_flags(seg, tracker.recent_areas, p.max_area_change)
           if name not in ("self_contact", "area_change")]  # the overlap hides part of the body
    if seg.area > (1 + p.max_area_change) * statistics.median(tracker.recent_areas):
        why.append("area_change")
    why += tracker._arm_flags(0, length, tip)
    if tracker.recovery.moved(basal, tracker.basal, "basal", tracker.motion.jump(0)):
        why.append("basal_jump")
    touching = ends_at_contact(curve, half_width)
    if touching.any():  # where an end lies against the body its cap is hidden: the body keeps its length
        held = None if waited else length_held(curve, length, list(tracker.recent_lengths[0])[-flags.RECENT:],
                                                touching, 2 * half_width)
        if held is None:
            # both ends hidden, one far off its length, or the last good curve that says where the
            # hidden part runs a frame or more old: which part is which?
            why.append("self_contact")
        else:
            curve, length = held
            basal, tip = curve[0], curve[-1]
            if not on_the_body(curve, body, offset):
                why.append("self_contact")  # continued to its length, it left the body: not a hidden cap
    return FrameResult(curve[None], basal, tip[None], [why], np.array([length]), seg.area, mask=seg.mask,
                       box=seg.box, contact_ends=tuple(i for i, t in zip((0, -1), touching) if t))


def without_loops(seg, half_width: float) -> np.ndarray:
    """``seg.mask`` without the holes that hole filling closed where a body makes a loop: those of a
    squared half-width or more (the floor seen through the loop, however tight; a smaller one is
    texture)."""
    if seg.holes is None:
        return seg.mask
    count, labels, stats, _ = cv2.connectedComponentsWithStats(seg.holes.view(np.uint8), connectivity=4)
    loops = np.flatnonzero(stats[:, cv2.CC_STAT_AREA] >= half_width ** 2)
    return seg.mask & ~np.isin(labels, loops[loops > 0])


def _joined(tracker, body, box, local, cuts, half_width):
    """(curve, length, [basal end, tip end]) from the parts' geodesics on their own sides of ``body``
    (the mask in ``box``; ``local`` the last curve there, cut at ``cuts``), or None where a part has
    no path or leaves part of its side unexplained."""
    p, offset = tracker.p, np.asarray(box[:2], float)
    spacing = curve_length(local) / (len(local) - 1)
    pieces = pieces_of(local, cuts, max(1, int(round(2 * half_width / spacing))))
    sides = own_sides(body, pieces, SLACK)
    fields = [distance_field(side) for side in sides]
    joints = []
    for k, c in enumerate(cuts):  # where each cut lies now: the deepest pixel both parts share near it
        shared = sides[k] & sides[k + 1]
        joint = argmax_in_disc(np.minimum(fields[k], fields[k + 1]).astype(np.float64), shared, local[c],
                               max(3.0, half_width))
        if joint is None:
            return None
        joints.append(joint)
    radii = tracker.motion.radii()
    ends = (tracker.basal - offset, tracker.tips[0] - offset)
    inner = replace(p, refine_ends=False)  # a joint is no end of the body
    paths = []
    for k, (side, D) in enumerate(zip(sides, fields)):
        source = joints[max(k - 1, 0)]
        T = travel_time_from(side, D, source, p)
        if T is None:
            return None
        free = k == 0 or k == len(sides) - 1
        if free:
            end = 0 if k == 0 else 1
            start = track_tips(T, side, ends[end][None], radii[end])[0]
            if np.isnan(start).any():
                return None
        else:
            start = joints[k]
        path, failure = backtracked_path(D, extend_outside(T, side), start, source, p if free else inner)
        if failure or not _inside(path, side.shape):
            return None
        paths.append(path if k == 0 else path[::-1])
    # the whole mask explained by the paths, and each part's side (where no other part's reaches) by its
    # own path: a head that came out of a crossing the other way than its path went is left over,
    # though another part's path runs beside it
    reach = max(float(D.max()) for D in fields) + GRID
    distances = curve_distances(paths, (0, 0, body.shape[1], body.shape[0]))
    if distances.min(axis=0)[body].max() > reach:
        return None
    claimed = np.sum(sides, axis=0)
    if any(distances[k][side & (claimed == 1)].max(initial=0) > reach for k, side in enumerate(sides)):
        return None
    joined = np.vstack([paths[0]] + [path[1:] for path in paths[1:]])
    curve, length = smooth_curve(joined, offset, p)
    return curve, length, np.array([paths[0][0], paths[-1][-1]]) + offset


def _inside(path, shape) -> bool:
    """Every point of ``path`` (x, y) lies in an array of ``shape`` (h, w): a descent that stayed on it."""
    h, w = shape
    return bool(np.isfinite(path).all() and (path >= 0).all() and (path[:, 0] <= w - 1).all()
                and (path[:, 1] <= h - 1).all())


def ends_at_contact(curve, half_width: float) -> np.ndarray:
    """bool [2]: each end of ``curve`` lies within two ``half_width`` + 1 px of a point of it more than
    SEPARATION widths away along it: pressed against another part of the body."""
    curve = np.asarray(curve, float)
    s = arc_length(curve)
    far = SEPARATION * 2 * half_width
    return np.array([bool(near(curve[[0]], curve[s > far], 2 * half_width)[0]) if (s > far).any() else False,
                     bool(near(curve[[-1]], curve[s < s[-1] - far], 2 * half_width)[0])
                     if (s < s[-1] - far).any() else False])
