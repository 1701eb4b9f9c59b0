"""Animals that touch or cross, tracked through the contact (:mod:`sss.track.animals`).

Where two animals' masks merge, the shortest path in the merged mask may run from one body into the
other, so they used to be suspended until they parted. But each animal's tracker knows where its
body was a frame before and how it moves. So each one is tracked again, from the state it had before
the frame (:func:`snapshot`, :func:`restore`), on its own part of the merged mask:

- *crossing*: its side of the merged mask, the pixels no farther from its last curve (continued
  ahead by its motion, :func:`continued`) than from the others' by more than half its width
  (:func:`own_side`). The overlap of two crossing bodies stays on both sides, and a geodesic goes
  through it from one arm of the X to the opposite one;
- *touching* (tried when the crossing fails): the frame without the others' last masks moved on by
  their motion.

The other bodies are painted out of the frame it sees (:func:`painted_outside`), so they are neither
its mask nor a faint part of it. The frame is tracked through when every animal passes every check of
its own tracker (length, area, jumps, folds), every pixel of the merged mask lies within the bodies'
greatest half-width of a curve (:func:`explained`), and every end at the contact (within the two
half-widths of another animal's way, :func:`at_the_contact`) lies where its own motion puts it.
An end at the contact (a head against the other's side, two heads that meet) has its cap hidden in
the other body, where the travel time's farthest point slides on into it: the curve is held to the
animal's recent length from its free end (:func:`held_to_length`) and the frame shown ok. Where that
cannot be (both ends at the contact, a curve more than a width off its length, an end so placed off
its own way or off the mask, part of the merged mask left over), which body the end lies in is not
sure, and the frame is shown flagged ``animals_touch``. Either way the trackers are held at their
state before it, moved on by their motion (:func:`dead_reckoned`), for as long as they move less than
half their length (:func:`may_wait`): carried on from an end placed so, they drift.
Each result's mask is then its own part of the merged mask, the pixels nearer its curve than the
others' (:func:`parted_by_curves`), which the next frame keeps the other animals out of.
"""
from __future__ import annotations

import copy
from dataclasses import replace

import cv2
import numpy as np
from scipy.spatial import cKDTree

from ..curve import of_length
from ..segment.segmenter import outside_neutral
from .flags import RECENT
from .second_look import SecondLook

TOUCH = "animals_touch"
#: a pixel of the merged mask is explained by a curve within the body's greatest half-width and this
#: (px: the pixel grid and the blurred edge)
EXPLAINED = 1.5
#: ... and, where a curve's end hidden at the contact was placed by the body's length, within this:
#: half a pixel, the grid (its end is then not seen, so the mask has to say where the bodies are)
GRID = 0.5



def track_through(trackers, states, allowed, reaches, thickness, gray, index, crossing: bool, shifts) -> list | None:
    """The FrameResults of ``trackers`` (the touching animals' Trackers) on frame ``gray``, each
    tracked again from its ``states`` (:func:`snapshot`) moved on by its ``shifts`` (px x, y:
    :func:`dead_reckoned`), inside its ``allowed`` region (bool [H, W]; ``crossing``: cut to its own
    side, :func:`own_side`), each mask then cut to its own part (the module's doc). ``reaches``: px
    each animal's ends may have moved since its last curve (:func:`moved`); ``thickness``: px, each
    body's greatest half-width.

    (results, held), or None (the trackers then unusable) where an animal has no last good curve, one
    is not ok, an end at the contact lies off its own way, or part of the merged mask is left
    unexplained. Where an end is at the contact every result is flagged ``animals_touch``, or ok and
    ``held`` where each such curve could be held to its length (:func:`held_to_length`): shown, its
    tracker not to be carried on from it (the caller holds it, moved on by its motion)."""
    if any(state[0]["last_curve"] is None for state in states) or any(not state[0]["recent_areas"] for state in states):
        return None
    lasts = [state[0]["last_curve"] + shift for state, shift in zip(states, shifts)]
    widths = [mean_width(state[0]["recent_areas"], state[0]["recent_lengths"][0]) for state in states]
    ahead = [continued(last, reach) for last, reach in zip(lasts, reaches)]
    results = []
    for i, (tracker, state, where) in enumerate(zip(trackers, states, allowed)):
        restore(tracker, state)
        dead_reckoned(tracker, shifts[i])
        where = own_side(where, ahead, i, 0.5 * widths[i]) if crossing else where
        tracker.segmenter.restrict(where)
        result = tracker(painted_outside(gray, where), index)
        if result.mask is None or any(result.reasons):
            return None
        results.append(result)
    at_contact = [at_the_contact(ends_of(r), ahead, i, widths) for i, r in enumerate(results)]
    if any(not near(ends_of(r)[at], ahead[i], 0.5 * widths[i]).all()
           for i, (r, at) in enumerate(zip(results, at_contact))):
        return None  # an end at the contact off its own way: drawn into the other body
    curves = [r.points for r in results]
    if not explained(results, curves, max(thickness) + EXPLAINED):
        return None
    clear = not any(at.any() for at in at_contact)
    held = False
    if not clear:  # an end against the other body: its cap hidden, the body held to its length
        lengthwise = [r if not at.any() else held_to_length(tracker, r, at, width, way)
                      for tracker, r, at, width, way in zip(trackers, results, at_contact, widths, ahead)]
        # held so, the merged mask explained to the pixel: an X of two ends that the curves both ran
        # into the middle of leaves its arms over
        if all(r is not None for r in lengthwise):
            curves_held = [r.points for r in lengthwise]
            if explained(lengthwise, curves_held, max(thickness) + GRID):
                results, curves, clear, held = lengthwise, curves_held, True, True
    return [replace(r, mask=part, mask_area=int(part.sum()), reasons=[[] if clear else [TOUCH] for _ in r.reasons])
            for i, r in enumerate(results) for part in [r.mask & (parted_by_curves(curves, r.box) == i)]], held


def held_to_length(tracker, result, at, width: float, way):
    """``result`` (one curve, mode "end") of ``tracker`` whose one end ``at`` (bool [2]: basal, tip)
    lies at the contact, where its cap is hidden and a farthest point of the travel time slides into
    the other body: its curve held to the body's recent length from its free end, and the tracker's
    last curve, ends and lengths with it; None where both ends are at the contact, the curve is more
    than a body ``width`` off that length, or so held it leaves the mask or its end lies off the inner
    half of its own ``way`` (the last curve continued ahead: within half its half-width, plus the
    pixel), where it has turned into the other body."""
    recent = list(tracker.recent_lengths[0])[:-1][-RECENT:]  # the good lengths before this frame
    held = None if len(result.points) != 1 else length_held(result.points[0], float(result.lengths[0]), recent,
                                                             at, width)
    if held is None:
        return None
    curve, usual = held
    if not on_the_body(curve, result.mask, np.asarray(result.box[:2], float)):
        return None
    if not near(curve[[0 if at[0] else -1]], way, 0.25 * width)[0]:
        return None
    tracker.last_curve, tracker.prior, tracker.recent_lengths[0][-1] = curve, (curve, 0), usual
    tracker.basal, tracker.tips[0], tracker.anchor = curve[0].copy(), curve[-1].copy(), curve[len(curve) // 2].copy()
    return replace(result, points=curve[None], basal=curve[0], tips=curve[-1:], lengths=np.array([usual]), tracked=None)


def length_held(curve, length: float, recent, at, width: float):
    """(``curve`` held to the median of the ``recent`` good lengths from its free end, that length)
    where one of its ends is hidden at a contact (``at``: bool [2], its first and last end), or None
    where both are, there are no recent lengths, or ``length`` is more than ``width`` off them: a
    body keeps its length, so a hidden cap lies that far along its path from the end that is seen."""
    if at.all() or not recent:
        return None
    usual = float(np.median(recent))
    if abs(length - usual) > width:
        return None
    return of_length(curve, usual, from_start=bool(at[1])), usual


def mean_width(areas, lengths) -> float:
    """A body's mean width, px: the median of its good ``areas`` over the median of its good
    ``lengths``."""
    return float(np.median(areas)) / max(float(np.median(lengths)), 1.0)


def on_the_body(curve, body, offset) -> bool:
    """Every point of ``curve`` (frame px) lies on or next to a pixel of ``body`` (bool, its box at
    ``offset``): an end refined onto the body's edge may round to the pixel beyond it."""
    x, y = np.round(np.asarray(curve, float) - offset).astype(int).T
    h, w = body.shape
    inside = (x >= 0) & (x < w) & (y >= 0) & (y < h)
    near_body = cv2.dilate(body.view(np.uint8), np.ones((3, 3), np.uint8)).view(bool)
    return bool(inside.all() and near_body[y, x].all())


def ends_of(result) -> np.ndarray:
    """[1 + arms, 2]: the basal end and the tips of a FrameResult."""
    return np.vstack((result.basal[None], result.tips))


def near(points, line, half_width: float) -> np.ndarray:
    """bool [n]: each of ``points`` lies within ``half_width`` + 1 px of the polyline points ``line``."""
    return cKDTree(line).query(points)[0] <= half_width + 1.0


def at_the_contact(ends, ahead, i, widths) -> np.ndarray:
    """bool [n]: each of the ``i``-th animal's ``ends`` lies within the two bodies' half-widths + 1 px
    of another animal's continued curve (``ahead``; ``widths`` the bodies' mean widths): at the
    contact, where it may lie in either body and a farthest point of the travel time slides into the
    other one (two heads that meet, a head against another's side). An end clear of it is its own."""
    out = np.zeros(len(ends), bool)
    for j, line in enumerate(ahead):
        if j != i:
            out |= near(ends, line, 0.5 * (widths[i] + widths[j]))
    return out


def explained(results, curves, reach: float) -> bool:
    """Every pixel of the merged mask (the union of ``results``' masks) lies within ``reach`` px of one
    of the ``curves``: no part of a body is left without its curve (a head that turned off the
    straight way through the overlap, while the curve ran on)."""
    union, box = union_of([(r.mask, r.box) for r in results])
    return bool(curve_distances(curves, box).min(axis=0)[union].max() <= reach)


def union_of(parts):
    """(mask, box) of the union of (mask, box) pairs (bool masks, boxes x0, y0, x1, y1)."""
    x0, y0 = min(b[0] for _, b in parts), min(b[1] for _, b in parts)
    x1, y1 = max(b[2] for _, b in parts), max(b[3] for _, b in parts)
    out = np.zeros((y1 - y0, x1 - x0), bool)
    for m, b in parts:
        out[b[1] - y0:b[3] - y0, b[0] - x0:b[2] - x0] |= m
    return out, (x0, y0, x1, y1)


def greatest_half_width(mask) -> float:
    """px from the deepest point of ``mask`` (bool) to its edge: the body's greatest half-width."""
    padded = np.pad(np.asarray(mask, np.uint8), 1)
    return float(cv2.distanceTransform(padded, cv2.DIST_L2, cv2.DIST_MASK_PRECISE).max())


def continued(curve, reach: float) -> np.ndarray:
    """``curve`` [n, 2] with each end continued straight ahead (along its last few px) by ``reach``
    px, at 1 px steps: where its ends may be after moving that far."""
    curve = np.asarray(curve, float)
    steps = np.arange(1, int(np.ceil(reach)) + 1)[:, None]
    out = [curve]
    for end, inner in ((curve[0], curve[min(5, len(curve) - 1)]), (curve[-1], curve[max(len(curve) - 6, 0)])):
        heading = end - inner
        norm = float(np.hypot(*heading))
        if norm > 0:
            out.append(end + steps * heading / norm)
    return np.vstack(out)


def own_side(allowed, curves, i, width: float) -> np.ndarray:
    """``allowed`` (bool [H, W]) where it is no farther from ``curves[i]`` than from the nearest other
    curve by more than ``width`` px: the ``i``-th body moved less than that since those curves, so its
    pixels lie there (a crossing's overlap stays in, with stubs of the other body that long)."""
    return _sides(allowed, curves, width, [i])[0]


def own_sides(allowed, curves, width: float) -> list[np.ndarray]:
    """:func:`own_side` of every one of ``curves``, from one distance transform of each."""
    return _sides(allowed, curves, width, range(len(curves)))


def _sides(allowed, curves, width: float, which) -> list[np.ndarray]:
    """:func:`own_side` of the curves numbered ``which``, the distances to every curve computed once."""
    box = bounding_box(allowed)
    if box is None:
        return [allowed for _ in which]
    distances = curve_distances(curves, box)
    sides = []
    for i in which:
        side = allowed.copy()
        side[box[1]:box[3], box[0]:box[2]] &= distances[i] <= np.delete(distances, i, axis=0).min(axis=0) + width
        sides.append(side)
    return sides


def painted_outside(gray, where) -> np.ndarray:
    """``gray`` with the pixels of ``where``'s bounding box outside ``where`` painted the grey level of
    those inside (:func:`sss.segment.segmenter.outside_neutral`): the other bodies there are neither
    this body's mask nor a faint part of it."""
    box = bounding_box(where)
    if box is None:
        return gray
    cut = (slice(box[1], box[3]), slice(box[0], box[2]))
    view = gray.copy()
    view[cut] = outside_neutral(gray[cut], where[cut])
    return view


def bounding_box(mask):
    """(x0, y0, x1, y1) of the True pixels of ``mask`` (exclusive ends), or None."""
    rows, cols = np.nonzero(mask.any(axis=1))[0], np.nonzero(mask.any(axis=0))[0]
    return None if not len(rows) else (int(cols[0]), int(rows[0]), int(cols[-1]) + 1, int(rows[-1]) + 1)


def parted_by_curves(curves, box) -> np.ndarray:
    """int [h, w] over ``box`` (x0, y0, x1, y1, frame px, exclusive ends): for each pixel the index of
    the nearest of ``curves`` (each [n, 2] or one per arm [arms, n, 2], frame px, x y; parts outside
    the box count too)."""
    return np.argmin(curve_distances(curves, box), axis=0)


def curve_distances(curves, box) -> np.ndarray:
    """float32 [len(curves), h, w] over ``box``: each pixel's distance to each curve (as
    :func:`parted_by_curves`)."""
    x0, y0, x1, y1 = box
    distances = np.empty((len(curves), y1 - y0, x1 - x0), np.float32)
    for i, curve in enumerate(curves):
        canvas = np.full((y1 - y0, x1 - x0), 255, np.uint8)
        lines = np.asarray(curve, float).reshape(-1, np.shape(curve)[-2], 2)
        cv2.polylines(canvas, [np.round(line - (x0, y0)).astype(np.int32) for line in lines], False, 0, 1)
        distances[i] = cv2.distanceTransform(canvas, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    return distances


def snapshot(tracker) -> tuple:
    """What ``tracker`` (a :class:`sss.track.tracker.Tracker`) carries from frame to frame, and its
    segmenter's decisions, copied: :func:`restore` tracks a frame again from there."""
    seg = tracker.segmenter
    return SecondLook.state(tracker), (seg.polarity, seg.raw_polarity, seg.last_box)


def dead_reckoned(tracker, shift) -> None:
    """``tracker``'s ends, middle, last curve and search window moved on by ``shift`` px (x, y): where
    the body's motion has carried them over the frames of a contact it was held through."""
    shift = np.asarray(shift, float)
    if not shift.any():
        return
    tracker.basal, tracker.tips = tracker.basal + shift, tracker.tips + shift
    for name in ("anchor", "last_curve"):
        if getattr(tracker, name) is not None:
            setattr(tracker, name, getattr(tracker, name) + shift)
    for name in ("good_tips", "good_basal"):
        if getattr(tracker.recovery, name) is not None:
            setattr(tracker.recovery, name, getattr(tracker.recovery, name) + shift)
    box = tracker.segmenter.last_box
    if box is not None:
        dx, dy = (int(round(v)) for v in shift)
        tracker.segmenter.last_box = (box[0] + dx, box[1] + dy, box[2] + dx, box[3] + dy)


def restore(tracker, state: tuple) -> None:
    """``tracker`` put back to a :func:`snapshot` (a copy of it: the snapshot serves again)."""
    carried, (polarity, raw_polarity, last_box) = state
    SecondLook.restore(tracker, copy.deepcopy(carried))
    tracker.segmenter.polarity, tracker.segmenter.raw_polarity, tracker.segmenter.last_box = \
        polarity, raw_polarity, last_box


def moved(waited: int, speed: float | None, radius: float) -> float:
    """How far (px) an animal's ends may have moved since its last curve, ``waited`` frames of a
    contact ago (held through them without a curve) and this one: ``speed`` px a frame (None: not
    known, taken as a quarter of ``radius``, its tracker's search disc)."""
    return (waited + 1) * (0.25 * radius if speed is None else speed)


def may_wait(waited: int, speed: float | None, radius: float, length: float) -> bool:
    """Whether an animal held through ``waited`` frames of a contact already (its tracker kept at the
    state before it, moved on by its motion: :func:`dead_reckoned`) may be held through one more: it
    moves (:func:`moved`) less than half its ``length`` in all, as far as its own motion may be taken
    to carry on unchanged."""
    return moved(waited, speed, radius) <= 0.5 * length


def boxes_overlap(a, b) -> bool:
    """Two boxes (x0, y0, x1, y1, exclusive ends) share a pixel."""
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]
