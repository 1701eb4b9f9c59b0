"""From a travel time to a curve: the backtracked path of one end (Algorithm 1, the end refined
onto the body's extreme point) and the smoothed, resampled curve (eq. 5)."""
from __future__ import annotations

import cv2
import numpy as np

from .. import backtrack as bt
from ..curve import arc_length, curve_length, moving_average, resample
from ..fields import BOUNDARY_D, travel_time
from ..segment.levels import robust_stats


def travel_time_from(mask, D, source, params):
    """T from ``source`` (box coordinates), or None when no front can start there."""
    try:
        T = travel_time(mask, D, source, params.alpha, params.fmm_order)
    except ValueError:  # the source is not on the body, or scikit-fmm found no front inside it
        return None
    return T if np.isfinite(T).any() else None


def backtracked_path(D, T, start, source, params):
    """(path [n, 2] from ``start`` (a tip) to ``source``, backtracked and end-refined, None),
    or (None, reason) when the descent failed."""
    p = params
    h, w = D.shape
    path, status = bt.descend(T, start[0], start[1], source[0], source[1], p.delta, p.stop_distance,
                              int(4 * (h + w) / p.delta), int(np.ceil(10.0 / p.delta)))
    if status != bt.REACHED and np.hypot(*(path[-1] - source)) > 3 * p.stop_distance:
        return None, "backtrack_stalled" if status == bt.STALLED else "backtrack_step_cap"
    path = np.vstack((path, source))
    if not p.refine_ends:
        return path, None
    refined = bt.refine_end(path, D, p.delta)
    if refined is path and len(path) > 2 * bt._bilinear(D, path[0, 0], path[0, 1]) / p.delta + 4:
        # a long path whose end cap could not be walked: the end is the raw maximum of T, which
        # can sit anywhere on a round cap's rim
        return None, "end_unrefined"
    return refined, None


def smooth_curve(path_from_basal, offset, params):
    """(curve [N, 2] in frame pixels, its length): eq. 5 smoothing, then the cubic curve through
    about one smoothed point per pixel, resampled to ``n_points`` equally spaced points."""
    smoothed = moving_average(path_from_basal, params.smooth, params.smooth_ends)
    step = max(1, int(round(1.0 / params.delta)))
    if step > 1 and len(smoothed) > 2 * step:
        smoothed = np.vstack((smoothed[:-1:step], smoothed[-1:]))
    curve = resample(smoothed, params.n_points) + offset
    return curve, curve_length(curve)


#: a path's end that turns this far from the trunk's axis within its last half-width hooks along the rim:
#: more than a body bent on a radius of three half-widths (a tight bend of a fish's trunk) turns there
HOOK_TURN = np.deg2rad(20)
#: a head is this many times as wide as the tail, each measured a fifth of the way to the middle
HEAD_RATIO = 2.0


def end_on_axis(path, D, tail=None, near: float = 0.2, far: float = 0.5):
    """``path`` [n, 2] (from a thick end, e.g. a fish's head, towards the body's middle) with its end
    moved onto the body's axis where the end splits into two lobes (a larva's eyes) and the path ran
    into one of them: the end is then the point between the lobes on the axis.

    The axis is the line through the path's points at ``far`` and ``near`` of its arc length (the
    trunk behind the head); along it from the ``near`` point, the last point inside the body
    (D > BOUNDARY_D). It is a notch between two lobes when, within a body half-width beyond it, there
    is body on both sides of the axis. The end of a head (at least HEAD_RATIO times as wide as the
    ``tail`` path, from the other end towards the middle, at its ``near`` point) is moved there too
    when the path hooks off the axis on the same round cap (its last half-width turns by more than
    HOOK_TURN and ends within a half-width of that point): the maximum of the travel time may lie
    anywhere on a blunt nose's rim. (The ends of a worm are alike, and its bent ends stay bent.) Then
    the stretch from the path's end to the ``near`` point is replaced by the straight run along the
    axis. Any other end is returned as it is.
    """
    head = _head(path, D, near, far)
    if head is None:
        return path
    i_near, i_far, length, half_width = head
    start, axis = path[i_near], path[i_near] - path[i_far]
    if np.hypot(*axis) < 1e-6:
        return path
    axis = axis / np.hypot(*axis)
    # the run along the axis: start, then steps of 0.5 px (summed one after another) while inside
    n_steps = max(int(np.ceil(4 * length)) - 1, 0)
    run = np.cumsum(np.vstack((start, np.tile(0.5 * axis, (n_steps, 1)))), axis=0)
    outside = np.flatnonzero(~_inside(D, run[1:]))
    run = run[:1 + (outside[0] if len(outside) else n_steps)]
    is_head = tail is not None and taper(path, tail, D, near, far) >= HEAD_RATIO
    if not _lobes_beyond(run[-1], axis, half_width, D) and not (is_head and _hooks(path, axis, run[-1], half_width)):
        return path
    return np.vstack((run[::-1], path[i_near + 1:]))


def taper(path, tail, D, near: float = 0.2, far: float = 0.5) -> float:
    """How many times as wide the body is near the end of ``path`` as near the end of ``tail`` (the
    paths from each end towards the middle, as :func:`end_on_axis`; each width at its ``near``
    point); NaN when either is under 8 px long."""
    head, other = _head(path, D, near, far), _head(tail, D, near, far)
    return head[3] / other[3] if head is not None and other is not None else float("nan")


def _hooks(path, axis, exit_point, half_width: float) -> bool:
    """The path's last half-width turns more than HOOK_TURN from the ``axis`` and ends within a
    half-width of where the axis leaves the body: it ran along the rim of the round cap there."""
    arc = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(path, axis=0).T))))
    back = path[min(int(np.searchsorted(arc, half_width)), len(path) - 1)]
    last = path[0] - back
    if np.hypot(*last) < 1e-6 or np.hypot(*(exit_point - path[0])) > half_width:
        return False
    return bool(last @ axis < np.cos(HOOK_TURN) * np.hypot(*last))


#: eyes: the head's most contrasted EYE_SHARE of pixels, two compact blobs holding EYE_HOLD of them
#: (a uniformly dark head's most contrasted pixels are its noise, in many specks), that also hold
#: EYE_HOLD of the whole body's most contrasted EYE_TOP (a larva's eyes are its darkest spots: all of
#: them on the shared dish; a worm's brightest pixels lie all along it: at most 0.26 and 0.83 of them)
EYE_SHARE, EYE_HOLD, EYE_TOP = 0.2, 0.9, 0.02


#: a larva's eyes lie side by side across its head: the line ahead between them points away from the
#: trunk (the body's middle) within 60 degrees (the head turns from the trunk by less than that; two
#: blobs along the head, an eye and the trunk's dark core of a small larva, point across it)
EYES_ACROSS = np.cos(np.deg2rad(60.0))


def end_between_eyes(path, D, frame, polarity: str, near: float = 0.2, far: float = 0.5):
    """``path`` [n, 2] (from a thick end, box coordinates, as :func:`end_on_axis`) with its end moved
    between two eyes when it lies on one of them: the head (the body within reach of the stretch
    from the end to the ``near`` point) holds two blobs of its most contrasted pixels in ``frame``
    (the box's grey image; a larva's eyes) side by side across the head (EYES_ACROSS), the end lies
    off the line that bisects them, and the end is then the body's farthest point on that line ahead
    of the eyes' midpoint (away from the trunk, the ``far`` point), within the eyes' distance of it:
    the snout between the eyes.
    Any other path is returned as it is.

    :func:`end_on_axis` moves an end into a notch ahead of the trunk's axis; where the front between
    the eyes is flat, or the head is turned from the trunk, only the eyes tell where the midline is.
    """
    head = _head(path, D, near, far)
    if head is None:
        return path
    i_near, i_far, _, half_width = head
    start, end, trunk = path[i_near], path[0], path[i_far]
    body = frame.astype(np.float32) if polarity == "bright" else 255.0 - frame.astype(np.float32)
    eyes = _two_eyes(D, body, (start + end) / 2, np.hypot(*(end - start)) / 2 + 2 * half_width, half_width)
    if eyes is None:
        return path
    middle, across = (eyes[0] + eyes[1]) / 2, eyes[1] - eyes[0]
    ahead = np.array([-across[1], across[0]]) / np.hypot(*across)
    ahead = ahead if (middle - trunk) @ ahead > 0 else -ahead
    if (middle - trunk) @ ahead < EYES_ACROSS * np.hypot(*(middle - trunk)):
        return path  # two blobs along the head (an eye and the trunk's dark core), not side by side across it
    if abs((end - middle) @ (across / np.hypot(*across))) <= half_width:
        return path  # the end is on the midline already
    run = middle + 0.5 * np.arange(int(2 * np.hypot(*across)) + 1)[:, None] * ahead
    inside = np.flatnonzero(_inside(D, run))
    if not len(inside):
        return path
    snout = run[inside[-1]]
    return np.vstack((_line(snout, middle)[:-1], _line(middle, start), path[i_near + 1:]))


#: a body tapers to its tip when its head end is TAPER times as wide as its tip end or more (a larva's fin
#: fold 1.8-2.5, a fish's tail 2.5-4; a worm's ends are alike, 0.9-1.0): a faint part may continue that tip
TAPER = 1.5
#: an end lies at most EDGE_SLACK px beyond the half-maximum of its contrast: the mask's extreme point
#: lies within a pixel of the edge it was thresholded at, on the pixel grid
EDGE_SLACK = 1.0
#: ... where the end's contrast stands 2 * EDGE_SIGMAS noise sigmas out (its half-maximum EDGE_SIGMAS)
EDGE_SIGMAS = 2.0


def end_at_edge(path, D, frame, polarity: str, near: float = 0.2, far: float = 0.5):
    """``path`` [n, 2] (from a thick end towards the middle, box coordinates, as :func:`end_on_axis`)
    with its end pulled back to EDGE_SLACK px beyond the body's edge where the mask reaches farther:
    the edge is where the contrast along the end's axis (from the point a half-width inside to the
    end, averaged over three lines a pixel apart) falls to half of the most it has between two and one
    half-widths inside. A threshold set low for a faint part holds the blurred halo around a dark
    head (blur spreads its contrast beyond its outline); the half-maximum of a blurred edge is where
    the edge lies, whatever the blur. Only where that most stands 2 EDGE_SIGMAS noise sigmas out (its
    half, EDGE_SIGMAS: a half-maximum the noise cannot move far). ``frame``: the box's grey image; the
    floor is the median grey level outside the mask, the noise its spread there. Any other path is
    returned as it is (the same object)."""
    head = _head(path, D, near, far)
    if head is None or polarity not in ("dark", "bright"):
        return path
    half_width = head[3]
    axis = path[0] - path[min(int(np.searchsorted(arc_length(path), half_width)), len(path) - 1)]
    if not np.hypot(*axis) > 0:
        return path
    axis = axis / np.hypot(*axis)
    level, spread = robust_stats(frame, D <= 0)
    s = np.arange(-2 * half_width, 1e-9, 0.25)
    lines = path[0] + s[:, None, None] * axis + np.array([-1.0, 0.0, 1.0])[None, :, None] * [-axis[1], axis[0]]
    samples = bilinear(frame, lines) - level  # (NaN off the box)
    if polarity == "dark":
        samples = -samples
    seen = np.isfinite(samples).sum(axis=1)
    profile = np.where(seen > 0, np.nansum(samples, axis=1) / np.maximum(seen, 1), np.nan)
    inside = s <= -half_width
    reference = np.nanmax(profile[inside]) if np.isfinite(profile[inside]).any() else np.nan
    if not reference >= 2 * EDGE_SIGMAS * spread:
        return path
    fallen = np.flatnonzero(~inside & (profile < reference / 2))
    if not len(fallen) or fallen[0] == 0:
        return path
    j = fallen[0]  # the half-maximum between samples j - 1 and j
    edge = s[j - 1] + 0.25 * (profile[j - 1] - reference / 2) / max(profile[j - 1] - profile[j], 1e-9)
    if edge + EDGE_SLACK >= 0:
        return path
    end = path[0] + (edge + EDGE_SLACK) * axis
    behind = np.flatnonzero((path - end) @ axis < 0)
    return np.vstack((end, path[behind[0]:])) if len(behind) else path


def ends_at_edges(halves, D, frame, polarity: str) -> list:
    """The two half paths [head end's, tip end's] (each from its end towards the middle, box coordinates)
    with their ends pulled back onto the body's edge (:func:`end_at_edge`): the head's, and the tip's
    where the body tapers to it less than TAPER (a worm's, an eel's end: as blunt as the head; a
    tapering tip may fade along the body, and its faint end is :mod:`sss.track.faint_end`'s to find)."""
    tip = halves[1] if taper(halves[0], halves[1], D) >= TAPER else end_at_edge(halves[1], D, frame, polarity)
    return [end_at_edge(halves[0], D, frame, polarity), tip]


def _head(path, D, near: float, far: float):
    """(index of the ``near`` point, of the ``far`` point, by arc length; the path's length; the
    body's half-width at the near point, 1 px or more) of a head-first ``path``, or None when it is
    under 8 px long."""
    arc = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(path, axis=0).T))))
    if arc[-1] < 8.0:
        return None
    i_near, i_far = (int(np.searchsorted(arc, f * arc[-1])) for f in (near, far))
    return i_near, i_far, float(arc[-1]), max(float(bt._bilinear(D, path[i_near, 0], path[i_near, 1])), 1.0)


def _line(a, b) -> np.ndarray:
    """Points [n, 2] from ``a`` to ``b`` (both included) about 0.5 px apart."""
    return np.linspace(a, b, max(int(np.hypot(*(b - a)) / 0.5), 2))


def _two_eyes(D, body, centre, radius: float, half_width: float):
    """The centroids (x, y) [2, 2] of two eye blobs among the body's pixels within ``radius`` of
    ``centre`` (of its most contrasted EYE_SHARE, the two largest blobs, holding EYE_HOLD of them and
    of the body's most contrasted EYE_TOP, each 3 px or more and at most 4 times the other's size,
    1.5 to 6 half-widths apart), or None."""
    h, w = D.shape
    x0, y0 = max(int(centre[0] - radius), 0), max(int(centre[1] - radius), 0)
    x1, y1 = min(int(centre[0] + radius) + 1, w), min(int(centre[1] + radius) + 1, h)
    if x1 <= x0 or y1 <= y0:  # (a centre off the box: no head there)
        return None
    yy, xx = np.mgrid[y0:y1, x0:x1]
    head = (D[y0:y1, x0:x1] > BOUNDARY_D) & (np.hypot(xx - centre[0], yy - centre[1]) <= radius)
    values = body[y0:y1, x0:x1][head]
    if values.size < 20:
        return None
    blobs = (head & (body[y0:y1, x0:x1] >= np.percentile(values, 100 * (1 - EYE_SHARE)))).astype(np.uint8)
    count, labels, stats, centroids = cv2.connectedComponentsWithStats(blobs, connectivity=8)
    if count < 3:
        return None
    big = 1 + np.argsort(stats[1:, cv2.CC_STAT_AREA])[::-1][:2]
    areas = stats[big, cv2.CC_STAT_AREA]
    eyes = centroids[big] + [x0, y0]
    apart = np.hypot(*(eyes[0] - eyes[1]))
    if areas.min() < 3 or areas.max() > 4 * areas.min() or areas.sum() < EYE_HOLD * stats[1:, cv2.CC_STAT_AREA].sum() \
            or not 1.5 * half_width <= apart <= 6 * half_width:
        return None
    darkest = body >= np.percentile(body[D > BOUNDARY_D], 100 * (1 - EYE_TOP))
    darkest &= D > BOUNDARY_D
    held = (darkest[y0:y1, x0:x1] & np.isin(labels, big)).sum()
    return eyes if held >= EYE_HOLD * darkest.sum() else None


def bilinear(image: np.ndarray, points: np.ndarray) -> np.ndarray:
    """``image`` at the points [..., 2] (x, y), bilinear (as :func:`sss.backtrack._bilinear`); NaN
    outside the image."""
    h, w = image.shape
    x, y = points[..., 0], points[..., 1]
    within = (x >= 0) & (x < w - 1) & (y >= 0) & (y < h - 1)
    xc, yc = np.clip(x, 0.0, w - 1.000001), np.clip(y, 0.0, h - 1.000001)
    c, r = xc.astype(int), yc.astype(int)
    fx, fy = xc - c, yc - r
    r1, c1 = np.minimum(r + 1, h - 1), np.minimum(c + 1, w - 1)
    value = ((1 - fy) * ((1 - fx) * image[r, c] + fx * image[r, c1])
             + fy * ((1 - fx) * image[r1, c] + fx * image[r1, c1]))
    return np.where(within, value, np.nan)


def _inside(D, points) -> np.ndarray:
    """bool [n]: the points [n, 2] (x, y) lie inside the box and on the body (bilinear D > BOUNDARY_D)."""
    return bilinear(D, points) > BOUNDARY_D


def _lobes_beyond(notch, axis, half_width: float, D) -> bool:
    """Body on both sides of the axis within a half-width ahead of ``notch``: two lobes round a gap."""
    normal = np.array([-axis[1], axis[0]])
    ahead = np.arange(1.0, half_width + 1.0, 1.0)
    across = np.arange(1.0, 2 * half_width + 1.0, 1.0)
    return all(_inside(D, (notch + ahead[:, None, None] * axis + side * across[None, :, None] * normal)
                       .reshape(-1, 2)).any() for side in (-1, 1))
