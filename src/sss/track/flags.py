"""Every quality check of a frame: one small function per check, each with the reason it raises.

A frame reported ok is a promise, so each check that can tell a wrong curve from a right one lives
here. :data:`REASONS` is the table of every reason a frame or arm can be flagged with and what it
means (docs/reference/flags.md prints it); the tracker calls the checks, the checks keep no state.
"""
from __future__ import annotations

import statistics

import numpy as np
from scipy.spatial import cKDTree

from ..curve import arc_length, count_near, curve_length
from ..segment import faint_extension
from ..segment.levels import quick_median
from .curves import bilinear

#: reason -> what it means (the guide's table of quality flags, docs/reference/flags.md)
REASONS = {
    "empty_mask": "no body in the frame",
    "low_contrast": "the \"body\" hardly stands out from the background around it (`noise_sigmas` robust "
                    "standard deviations): a noise blob or a blank frame. The automatic start waits for a "
                    "frame without it",
    "decode_failed": "the frame is in the file but cannot be decoded (the row keeps the frame's true index)",
    "mask_missing": "the external masks have no mask for this frame",
    "body_too_short": "before the start: the body is shorter than the search radius epsilon (a speck, a body "
                      "coming into view), so both ends would fall in one disc; the start waits for a longer body "
                      "(a default epsilon is at most half the surveyed body's length; a smaller --epsilon for a body "
                      "this small)",
    "not_the_body": "before the start: the frame's largest body is not the recording's, under half or over "
                    "twice the area of the body surveyed over frames spread across the whole recording (a speck "
                    "of the floor while the animal is out of view, the animal half in view, the smudge of a "
                    "blurred opening); the start waits for the body",
    "basal_lost": "the basal point rule found no body pixel (or the annotated track has no entry)",
    "tip_lost": "no tip within the search disc around the previous one",
    "tip_at_search_edge": "the tip sits on the search disc's rim (the end moved farther than its disc: epsilon, "
                          "or twice the end's median step over its last 5 frames, up to half the body's length)",
    "tip_jump": "a tip moved farther than `max_tip_jump` (default: half the body's recent length, at least "
                "epsilon; the whole length for the free end of a body whose basal third held still) since the "
                "last good frame (also across a restart after lost ends)",
    "basal_jump": "the basal end moved farther than `max_tip_jump` (as for `tip_jump`); or, in mode `end`, it "
                  "hopped sideways by more than 6 % of the length while the body stayed put (between a larva's two eyes)",
    "folded": "both ends found on the same end of the body: they lie within a tenth of the recent length, "
              "or the curve is under half of it",
    "retraced": "mode `end`: the curve runs back along itself inside the body (down a tight curl and out "
                "again): two of its points, more than half a turn of the tightest bend apart along it, lie closer "
                "together than three quarters of the body's half-width there and run opposite ways (two parts of a "
                "body that touch lie their two half-widths apart)",
    "orientation_unsure": "mode `end`, after a restart the last ends could not orient (or out of a fold): which "
                          "end is basal is not yet decided (a body with a thick end: the thicker end the same on 3 "
                          "frames in a row; a worm that crawls towards one end on most frames: the end it moves "
                          "towards, the same on 3 frames in a row)",
    "length_change": "the curve is more than `max_length_change` (25 %) longer or shorter than the median "
                     "of recent good frames; for a body whose ends are alike (a worm, which keeps its length), "
                     "more than its own variation (three robust standard deviations of those lengths) or "
                     "`max_extension` (10 %), whichever is larger",
    "area_change": "the mask's area differs from the recent median by more than `max_area_change` (35 %): "
                   "two bodies merged, a body half lost",
    "faint_extension": "a faint part of the body continues beyond an end by more than `max_extension` (10 %) "
                       "of the curve's length (a tail the threshold dropped): connected to the mask under a "
                       "lenient hysteresis of the frame, whatever the threshold; on a mask whose tail is not "
                       "traced also a faint tail found beyond the tip of a body that tapers to it, against the "
                       "video's floor (`faint_ends: auto`, mode end), or on most of the recent frames of such a "
                       "body where this one is no longer than they are",
    "self_contact": "the body touches itself (a coiled worm: hole filling closed a hole much larger than the "
                    "body is wide) and could not be tracked through the contact from its last good curve; or "
                    "it was, but both ends lie at the contact or one far off the body's length",
    "touches_border": "the body reaches the frame's edge, so an end may be cut off (several arms: only the arms "
                      "whose own curve reaches it)",
    "partial_body": "with a background model: the frame itself shows a body over 1.5 times the mask "
                    "around it (the median image holds part of the body)",
    "backtrack_stalled": "the descent along grad T stopped making progress",
    "backtrack_step_cap": "the descent along grad T took too many steps",
    "end_unrefined": "the walk along the ridge to the end's extreme point failed, so the end would be the "
                     "raw maximum of T, anywhere on a round cap's rim",
    "arms_share_tip": "two arms ended on one tip (tentacles touching)",
    "arms_share_path": "an arm lies along another arm's curve (most of its points within 2 px of it): it took "
                       "the other's tentacle where two touch; the worse match is searched for afresh",
    "travel_time_failed": "no fast-marching front could start at the source (it fell off the body)",
    "start_failed": "`sss inspect` only: the tracker refused to start on this frame (no body, a point off it)",
    "animals_touch": "several animals: this animal's body touches or crosses another's (their masks merge) "
                     "and the trackers could not tell the bodies apart: an end at the contact that its body's "
                     "length does not place (the curve is shown, not trusted), or no curve of each animal on its own side of the merged mask that "
                     "passes its checks; where that lasts, both are tracked afresh once the bodies part, "
                     "identities assigned from the motion before the contact",
    "animal_missing": "several animals: no body of this animal's size in its window or well (it left the "
                      "arena or the frame, or vanished); a gap in its track until a body no other animal holds "
                      "turns up",
    "chunk_unmatched": "a parallel run was stopped before this chunk's arms could be matched to the "
                       "previous chunk's",
    "dropped_by_user": "the frame lies in a `drop:` range of the run's corrections (`--corrections`); its "
                       "curves are NaN",
}

#: reasons that mean an end was lost, not just that the frame looks unusual
LOST = {"tip_lost", "tip_jump", "basal_jump", "tip_at_search_edge", "backtrack_stalled", "backtrack_step_cap",
        "folded", "end_unrefined"}


def body_length(area: float, D: np.ndarray) -> float:
    """A lower bound of a long body's length, px: its area over its greatest width (2 max D)."""
    return float(area) / max(2.0 * float(D.max()), 1.0)


def mask_flags(seg, recent_areas, max_area_change: float) -> list[str]:
    """touches_border, self_contact, low_contrast, partial_body (from the mask ``seg``) and
    area_change (its area against the median of ``recent_areas``, the good frames' areas)."""
    why = [name for name, bad in (("touches_border", seg.touches_border), ("self_contact", seg.self_contact),
                                  ("low_contrast", seg.low_contrast), ("partial_body", seg.partial)) if bad]
    if recent_areas and changed(seg.area, recent_areas, max_area_change):
        why.append("area_change")
    return why


#: the recent good frames (of the longer memory the tracker keeps) a sudden change is judged against
RECENT = 9


def changed(value: float, good, max_change: float) -> bool:
    """``value`` differs by more than the fraction ``max_change`` both from the median of the last
    :data:`RECENT` of the ``good`` frames' values and from the median of all of them (the tracker keeps
    the good frames of a long stretch of the run): a sudden change. Slow growth follows the recent
    median; a run of odd frames that passed cannot drag both references away from the body's own."""
    recent = list(good)[-RECENT:]
    return all(abs(value - ref) > max_change * ref
               for ref in (float(statistics.median(recent)), float(statistics.median(good))))


def moved_farther(point, previous, limit: float) -> bool:
    """tip_jump / basal_jump: an end moved farther than ``limit`` px (max_tip_jump, else epsilon)."""
    return bool(np.hypot(*(np.asarray(point) - previous)) > limit)


def jumps(basal, tip, last_basal, last_tip, limit: float) -> list[str]:
    """basal_jump / tip_jump of both ends of a curve against the last good ends."""
    return [name for name, now, last in (("basal_jump", basal, last_basal), ("tip_jump", tip, last_tip[0]))
            if moved_farther(now, last, limit)]


def length_changed(length: float, recent, max_change: float, steady: float | None = None) -> bool:
    """length_change: ``length`` differs from the good lengths ``recent`` (3 or more) by more than the
    fraction ``max_change`` (:func:`changed`; a sudden change: an end lost or a coil). ``steady``: a
    body that keeps its length (a worm) may differ from them only by its own variation, three robust
    standard deviations of the recent lengths, or this fraction where they hardly vary."""
    if steady is not None and len(recent) >= 3:
        recent = np.asarray(recent, float)
        median = float(np.median(recent))
        own = 3 * 1.4826 * float(np.median(np.abs(recent - median))) / median
        max_change = min(max_change, max(own, steady))
    return len(recent) >= 3 and changed(length, recent, max_change)


def at_search_edge(end, previous, epsilon: float) -> bool:
    """tip_at_search_edge: the refined end lies on the rim of the search disc, so the body's end may
    lie beyond it. Tested on the refined end, not on the raw maximum of T, which on a thick round end
    slides along the cap's rim to the disc's edge even when the end has hardly moved."""
    return bool(np.hypot(*(end - previous)) > epsilon - 1.5)


#: the body stayed put between two frames: its points moved less than this, px (median)
STILL = 1.5


def held_still(curve, last_curve) -> bool:
    """The basal third of ``curve`` [N, 2] moved less than STILL px (median) since the last good
    frame's curve ``last_curve``: the body is held at its basal end (a head-fixed larva), and what
    moves is its free end."""
    if last_curve is None:
        return False
    third = max(len(curve) // 3, 1)  # (a curve of two points: its basal point)
    return bool(quick_median(np.hypot(*(curve[:third] - last_curve[:third]).T)) < STILL)


def basal_hops(curve, last_curve) -> bool:
    """basal_jump: the basal end hops sideways between candidate ends (e.g. between a larva's two
    eyes) while the body stays put: since the last good frame's curve ``last_curve``, relative to
    the body next to it (the point a tenth of the way along), it moved across the body's axis by
    more than 6 % of the body's length (and 3 px), while the curve as a whole moved less than STILL
    px (median). Where the body itself moves between frames, a head swinging sideways is ordinary
    motion and only the epsilon jump test applies."""
    if last_curve is None or quick_median(np.hypot(*(curve - last_curve).T)) >= STILL:
        return False
    k = len(curve) // 10
    axis = curve[k] - curve[0]
    axis = axis / max(float(np.hypot(*axis)), 1e-9)
    relative = (curve[0] - last_curve[0]) - (curve[k] - last_curve[k])
    sideways = abs(relative[0] * axis[1] - relative[1] * axis[0])
    return bool(sideways > max(3.0, 0.06 * curve_length(curve)))


def folded(basal, tip, length: float, recent_lengths, area: float, D) -> bool:
    """folded: both ends found on the same end of the body: they lie within a few px (a tenth of the
    recent length), or the curve is under half the recent length or half the body's length estimated
    from its mask (area over its greatest width: a lower bound for a tapered body)."""
    reference = float(statistics.median(list(recent_lengths)[-RECENT:])) if recent_lengths else length
    return bool(np.hypot(*(basal - tip)) < max(3.0, 0.1 * reference) or length < 0.5 * reference
                or length < 0.5 * body_length(area, D))


#: two stretches of a curve run opposite ways where their directions differ by more than RETRACE_ANGLE
RETRACE_ANGLE = np.deg2rad(120)
#: ... and one runs back along the other where they lie closer than RETRACE_GAP of the larger
#: half-width at them: two parts of a body that touch lie their two half-widths apart, and even a thin
#: tip pressed against the body's side (a half-width near 0) lies the side's half-width off it
RETRACE_GAP = 0.75
#: the most points of a curve :func:`retraced` compares pairwise
MOST_POINTS = 400
#: px: the body's half-width at a point of its curve is the deepest D within this many px of it (a
#: curve may run a pixel or two off the ridge of a thin curled end, where D falls to the edge)
RIDGE_PX = 2


def retraced(curve, D, offset) -> bool:
    """retraced: the ``curve`` [N, 2] (frame px) runs back along itself inside the body whose distance
    field ``D`` has its pixel (0, 0) at frame pixel ``offset``: two of its points lie closer together
    than RETRACE_GAP of the body's half-width at them (the deepest D within RIDGE_PX), more than pi
    such half-widths apart along it (half a turn of the tightest bend a body of that width can make),
    and run opposite ways. Two parts of a body that touch lie farther apart, so a curve that does this
    went down a stretch of the body and back up it (the path folded into a curled end)."""
    curve = np.asarray(curve, float)
    length = curve_length(curve)
    typical = bilinear(D, curve[::max(1, len(curve) // 50)] - offset)  # the half-width, from 50 points or so
    if not len(curve) > 2 or not length > 0 or not np.nanmax(typical, initial=0.0) > 0:
        return False
    # about four points a half-width (the curve's points are about equally spaced: the nearest point
    # of the other stretch then lies within an eighth of one along it), and no more than MOST_POINTS
    step = max(0.25 * float(np.nanmedian(typical)), length / MOST_POINTS)
    points = curve[::max(1, int(step / (length / (len(curve) - 1))))]
    heading = np.gradient(points, axis=0)
    direction = np.unwrap(np.arctan2(heading[:, 1], heading[:, 0]))
    if np.ptp(direction) <= RETRACE_ANGLE:  # it never turns so far: no two stretches run opposite ways
        return False
    along, half = arc_length(points), deepest_near(D, points - offset, RIDGE_PX)
    pairs = cKDTree(points).query_pairs(RETRACE_GAP * float(half.max()), output_type="ndarray")
    if not len(pairs):
        return False
    i, j = pairs.T
    wider = np.maximum(half[i], half[j])
    back = (np.hypot(*(points[i] - points[j]).T) < RETRACE_GAP * wider) & \
        (np.abs(along[i] - along[j]) > np.pi * wider) & (np.cos(direction[i] - direction[j]) < np.cos(RETRACE_ANGLE))
    return bool(back.any())


def deepest_near(D, points, radius: int) -> np.ndarray:
    """[n]: the largest value of ``D`` within the square of ``radius`` px round each of ``points``
    [n, 2] (x, y, D's pixels; 0 for a point whose square lies outside D)."""
    h, w = D.shape
    x, y = np.rint(points).astype(int).T
    offsets = np.arange(-radius, radius + 1)
    xs, ys = x[None, None, :] + offsets[None, :, None], y[None, None, :] + offsets[:, None, None]
    inside = (xs >= 0) & (xs < w) & (ys >= 0) & (ys < h)
    return np.where(inside, D[ys.clip(0, h - 1), xs.clip(0, w - 1)], 0.0).max(axis=(0, 1))


def share_tips(tips, reasons, distance: float) -> None:
    """arms_share_tip: add it to both arms of every pair whose tips lie within ``distance`` px
    (two arms refined onto one tip: tentacles touching)."""
    for a, b in zip(*np.triu_indices(len(tips), 1)):
        if np.hypot(*(tips[a] - tips[b])) < distance:
            for arm in (a, b):
                if "arms_share_tip" not in reasons[arm]:
                    reasons[arm].append("arms_share_tip")


def share_paths(points, reasons, tol: float = 2.0, fraction: float = 0.6, stride: int = 10) -> None:
    """arms_share_path: add it to every arm whose curve (every ``stride``-th point) lies within ``tol``
    px of one other arm's curve along more than ``fraction`` of it (an arm on another's tentacle; a
    hydra's tentacles share about 0.4 of their curves up the body column). The distance to a curve is
    to its nearest point (the curves are densely resampled: N points)."""
    good = [a for a in range(len(points)) if np.isfinite(points[a]).all()]
    for a in good:
        probe = np.ascontiguousarray(points[a][::stride], float)
        for b in good:
            if b != a and count_near(probe, np.ascontiguousarray(points[b], float), tol) / len(probe) > fraction:
                if "arms_share_path" not in reasons[a]:
                    reasons[a].append("arms_share_path")
                break


def border_arms(reasons, points, frame_shape, margin: float = 2.0) -> None:
    """Several arms: ``touches_border`` stays only on the arms whose own curve comes within ``margin``
    px of the frame's edge (the arm that may be cut off), not on every arm of the body."""
    h, w = frame_shape[:2]
    for arm, why in enumerate(reasons):
        if "touches_border" in why and np.isfinite(points[arm]).all():
            x, y = points[arm][:, 0], points[arm][:, 1]
            if min(x.min(), y.min(), w - 1 - x.max(), h - 1 - y.max()) > margin:
                why.remove("touches_border")


def faint_extensions(result, gray, seg, ends, reach: float, polarity: str, noise_sigmas: float,
                     floor=None) -> None:
    """faint_extension: add it to each ok arm of ``result`` whose curve a faint part of the body
    continues beyond: the region a lenient, smoother hysteresis of the frame ``gray`` connects to
    the mask reaches farther than ``reach`` (a fraction of the curve's length) ahead of an end
    (``ends``: per arm, the indices of the curve's points that are body ends). A tip end is judged
    from the curve's own end where its faint tail was traced against the ``floor``
    (:class:`sss.track.faint_end.FaintFloor`: the trace found it), else from the mask's end, the tip
    the tracker follows: a tip completed from the frame (:func:`sss.track.faint_end.complete_tip`)
    must not hide a longer miss beyond it. A floor that only checks then judges the frame with the
    recent ones (:meth:`sss.track.faint_end.FaintFloor.judge_with_the_recent`)."""
    traced = floor is not None and floor.trace
    for arm, why in enumerate(result.reasons):
        if set(why) - {"length_change"} or result.lengths[arm] <= 0:
            continue
        curve = result.points[arm]
        k = max(1, len(curve) // 20)
        for i in ends[arm]:
            outward = curve[i] - curve[k if i == 0 else -1 - k]
            outward = outward / max(float(np.hypot(*outward)), 1e-9)
            end = curve[i] if i == 0 or traced else result.followed[arm]
            if faint_extension(gray, seg, end, outward, result.lengths[arm] * reach, polarity, noise_sigmas):
                why.append("faint_extension")
                break
    if floor is not None and not traced:
        floor.judge_with_the_recent(result, reach)


def reasons_table() -> str:
    """:data:`REASONS` as a markdown table (docs/gen_reference.py writes it into docs/reference/flags.md; tests/test_docs.py keeps that page in step)."""
    return "\n".join(["| reason | meaning |", "|---|---|"] + [f"| `{k}` | {v} |" for k, v in REASONS.items()])

