"""Several animals in one frame (DESIGN.md, "Animals, then arms"): each animal a body of its own with
its own :class:`~sss.track.tracker.Tracker`, restricted to its own window, and its identity kept from
frame to frame.

The arena (:mod:`sss.segment.arena`) bounds where bodies may be. On the first frame the bodies are
found all at once (:func:`sss.segment.windows.find_bodies`) and numbered (by x, or one per well). On
every frame each tracked animal's Tracker segments only its window: the arena (its well), around its
last body, without the other animals' last bodies. Two animals whose masks overlap or touch are
tracked through the contact where their trackers can tell the bodies apart (:mod:`sss.track.contact`);
else they are flagged ``animals_touch`` and suspended together (a group) until the bodies part: the group's region
is searched on each frame, and once it holds as many separate bodies of the right size as it has
members, they are assigned to them (scipy's linear_sum_assignment on the position predicted from
the motion before the contact, the body axis and the size) and tracked afresh. An animal whose
window holds no body is ``animal_missing`` (a gap) until a body of its size turns up that no other
animal holds; a body is never taken from another animal.
"""
from __future__ import annotations

from dataclasses import asdict, replace

import cv2
import numpy as np

from ..errors import InputError
from ..segment.choose import candidates, chooses
from ..segment.regions import region_mask
from ..segment.windows import Body, WindowSegmenter, body_of, find_bodies, masks_touch
from .animal import Animal
from .contact import (TOUCH, boxes_overlap, greatest_half_width, may_wait, moved, restore, snapshot, track_through,
                      union_of)
from .faint_end import FaintFloor
from .result import FrameResult, flagged_result
from .tracker import Tracker

MISSING = "animal_missing"
#: a body between these fractions of an animal's recent area can be that animal
SIZE_RANGE = (0.4, 1.7)
#: while an animal is missing, the arena is searched for it every this many frames
SEARCH_EVERY = 5


class AnimalTracker:
    """Tracks ``count`` animals in the ``arena`` (an :class:`sss.segment.arena.Arena`) with ``params``
    (a :class:`sss.params.SkeletonParams`; its ``arms`` are each animal's). Calling it with a frame
    returns one :class:`FrameResult` per animal, in the animals' order."""

    def __init__(self, params, arena, count: int, background=None):
        if chooses(params):  # the driver resolves threshold auto on the video's first frames
            params = candidates(params)["hysteresis"]  # used alone: the strict candidate
        self.p, self.arena, self.background = params, arena, background
        colour = params.colour_range is not None or params.remove_colour is not None
        self.presmooth = 0.0 if colour else params.presmooth  # blurred once per frame, not per animal
        single = {**asdict(params), "animals": 1, "arena": "none", "include": None, "exclude": None,
                  "presmooth": params.presmooth if colour else 0.0}
        self.single = type(params).from_dict(single)
        # one for the animals' trackers, which get the frames blurred by presmooth already
        self.floor = FaintFloor.of(params, params.presmooth)
        self.wells = len(arena.regions) > 1
        if self.wells and count != len(arena.regions):
            count = len(arena.regions)
        self.animals = [Animal(k + 1, k if self.wells else 0) for k in range(count)]
        self.groups: list[list[int]] = []  # animals suspended together while they touch
        self.before: dict[int, tuple] = {}  # this frame: (window, tracker state before it) of animals near another
        self.grow = int(2 * params.epsilon) + 20
        self.labels = None
        self.started = False
        self.polarity = params.polarity

    # -- where a body may be ---------------------------------------------------------------------

    def _static(self, shape):
        if self.labels is None or self.labels.shape != tuple(shape[:2]):
            labels = self.arena.labels(shape)
            user = region_mask(shape, self.p.include, self.p.exclude) if self.arena.kind != "include" else \
                region_mask(shape, None, self.p.exclude)
            self.labels = np.where(user, labels, 0) if user is not None else labels
        return self.labels

    def _window(self, box, shape, grow=None):
        g = self.grow if grow is None else grow
        H, W = shape[:2]
        return max(box[0] - g, 0), max(box[1] - g, 0), min(box[2] + g, W), min(box[3] + g, H)

    def _region_box(self, region, shape):
        """(x0, y0, x1, y1) of the region's pixels (the frame when the arena is one region)."""
        if not self.wells:
            return 0, 0, shape[1], shape[0]
        x, y, w, h = self.arena.regions[region].bbox
        return max(int(x), 0), max(int(y), 0), min(int(x + w) + 1, shape[1]), min(int(y + h) + 1, shape[0])

    def allowed(self, region, window, shape, others=()) -> np.ndarray:
        """Bool [H, W]: True inside ``window`` (x0, y0, x1, y1) where the region ``region`` of the
        arena is, except on the masks ``others`` ((mask, box) pairs)."""
        labels = self._static(shape)
        out = np.zeros(tuple(shape[:2]), bool)
        x0, y0, x1, y1 = window
        out[y0:y1, x0:x1] = labels[y0:y1, x0:x1] == region + 1
        for mask, box in others:
            bx0, by0 = max(box[0], x0), max(box[1], y0)
            bx1, by1 = min(box[2], x1), min(box[3], y1)
            if bx1 > bx0 and by1 > by0:
                out[by0:by1, bx0:bx1] &= ~mask[by0 - box[1]:by1 - box[1], bx0 - box[0]:bx1 - box[0]]
        return out

    # -- one frame -------------------------------------------------------------------------------

    def grey(self, frame: np.ndarray) -> np.ndarray:
        if self.presmooth and frame.ndim == 2:
            return cv2.GaussianBlur(frame, (0, 0), self.presmooth)
        return frame

    def __call__(self, frame: np.ndarray, index: int) -> list[FrameResult]:
        gray = self.grey(frame)
        results: list[FrameResult | None] = [None] * len(self.animals)
        if not self.started:
            self.started = True
            self._recover(gray, index, results, first=True)
        else:
            self._track(gray, index, results)
            self._touches(gray, index, results)
            if any(a.state != "tracking" for a in self.animals):
                searching = bool(self.groups) or index % SEARCH_EVERY == 0
                if searching:
                    self._recover(gray, index, results)
        for k, a in enumerate(self.animals):
            if results[k] is None:
                results[k] = self._flagged([TOUCH if a.state == "touch" else MISSING])
            elif a.state == "tracking" and results[k].mask is not None:
                self._remember(a, results[k], index)
        return results

    def _flagged(self, reasons) -> FrameResult:
        return flagged_result(self.p.arms, self.p.n_points, reasons)

    def _others(self, k):
        """The last masks of the other animals tracked, but those it is in a contact with (its body
        may lie on theirs: the contact is tracked on the merged mask, :meth:`_through`)."""
        return [(a.mask, a.box) for j, a in enumerate(self.animals)
                if j != k and j not in self.animals[k].partners and a.state == "tracking" and a.mask is not None]

    def _track(self, gray, index, results):
        live = {k: self._window(a.box, gray.shape) for k, a in enumerate(self.animals) if a.state == "tracking"}
        self.before = {k: (window, snapshot(self.animals[k].tracker)) for k, window in live.items()
                       if any(boxes_overlap(window, other) for j, other in live.items() if j != k)}
        for k, window in live.items():
            a = self.animals[k]
            a.tracker.segmenter.restrict(self.allowed(a.region, window, gray.shape, self._others(k)))
            result = a.tracker(gray, index)
            if result.mask is None or (a.area and result.mask_area < SIZE_RANGE[0] * a.area):
                # nothing of its size in its window: it left (or vanished)
                a.state, a.tracker = "missing", None
                results[k] = self._flagged([MISSING] + [r for r in result.reasons[0] if r != MISSING])
                continue
            results[k] = result

    def _touches(self, gray, index, results):
        """Animals whose masks touch this frame are tracked through the contact where they can be
        (:meth:`_through`), else suspended together, flagged animals_touch."""
        live = [k for k, r in enumerate(results) if r is not None and r.mask is not None]
        parent = {k: k for k in live}
        for a in self.animals:
            a.partners = ()

        def root(k):
            while parent[k] != k:
                k = parent[k]
            return k

        for i, a in enumerate(live):
            for b in live[i + 1:]:
                if masks_touch(results[a].mask, results[a].box, results[b].mask, results[b].box):
                    parent[root(b)] = root(a)
        for k in live:  # a tracked animal that runs into a suspended group joins it
            for group in self.groups:
                blob = self.animals[group[0]]
                if blob.mask is not None and masks_touch(results[k].mask, results[k].box, blob.mask, blob.box):
                    group.append(k)
                    self._suspend(k, "touch", results)
                    break
        clusters = {}
        for k in live:
            if self.animals[k].state == "tracking":
                clusters.setdefault(root(k), []).append(k)
        for members in clusters.values():
            if len(members) < 2 or self._through(members, gray, index, results) or self._wait(members, results):
                continue
            union = union_of([(results[k].mask, results[k].box) for k in members])
            for k in members:
                self._suspend(k, "touch", results)
                self.animals[k].mask, self.animals[k].box = union
            self.groups.append(members)

    def _through(self, members, gray, index, results) -> bool:
        """Whether the touching ``members`` are tracked through this frame (:mod:`sss.track.contact`):
        as bodies that cross, each on its side of their merged mask; else as bodies that touch, each
        kept out of the others' last masks moved on by their motion. Their results then replace the
        first ones in ``results``; where an end is at the contact they are shown flagged, and the
        trackers held (:meth:`_wait`) while they may be, else carried on from them."""
        if any(k not in self.before for k in members):
            return False
        others = [(a.mask, a.box) for j, a in enumerate(self.animals)
                  if j not in members and a.state == "tracking" and a.mask is not None]
        animals = [self.animals[k] for k in members]
        for crossing in (True, False):
            allowed = [self.allowed(a.region, self.before[k][0], gray.shape,
                                    others + ([] if crossing else [b.ahead() for b in animals if b is not a]))
                       for k, a in zip(members, animals)]
            through = track_through([a.tracker for a in animals], [self.before[k][1] for k in members], allowed,
                                    [moved(a.waited, a.speed(), a.tracker.motion.radius(0)) for a in animals],
                                    [greatest_half_width(a.mask) for a in animals], gray, index, crossing,
                                    [a.waited * (a.velocity() if a.velocity() is not None else 0.0) for a in animals])
            if through is not None:
                through, held = through
                if (held or any(through[0].reasons)) and self._wait(members, results):  # shown, not carried on
                    through = [replace(r, mask=None, box=None) for r in through]
                for k, result in zip(members, through):
                    results[k], self.animals[k].partners = result, tuple(members)
                return True
        return False

    def _wait(self, members, results) -> bool:
        """Whether the touching ``members`` are held through this frame, flagged animals_touch, each
        tracker put back to its state before it (:func:`sss.track.contact.may_wait`): the next frame
        tries the contact again from there, the state moved on by the animal's motion."""
        animals = [self.animals[k] for k in members]
        if any(k not in self.before for k in members) or \
                not all(may_wait(a.waited, a.speed(), a.tracker.motion.radius(0), a.length) for a in animals):
            return False
        for k, a in zip(members, animals):
            restore(a.tracker, self.before[k][1])
            a.waited, a.partners = a.waited + 1, tuple(members)
            results[k] = self._flagged([TOUCH])
        return True

    def _suspend(self, k, state, results):
        a = self.animals[k]
        a.state, a.tracker = state, None
        results[k] = self._flagged([TOUCH if state == "touch" else MISSING])

    def _remember(self, a: Animal, result: FrameResult, index: int):
        body, a.waited = body_of(result.mask, result.box), 0
        a.mask, a.box, a.centre, a.axis = result.mask, result.box, body.centre, body.axis
        if not any(result.reasons):
            a.areas.append(body.area)
            a.length = float(np.nanmax(result.lengths)) if np.isfinite(result.lengths).any() else body.length
            a.history.append((index, body.centre))

    # -- finding animals again -------------------------------------------------------------------

    def _search_box(self, region, shape, index, first):
        """Where to look for the region's suspended animals this frame: the whole region when one is
        missing (every SEARCH_EVERY frames), else around the blobs of its touching groups."""
        waiting = [a for a in self.animals if a.region == region and a.state != "tracking"]
        if first or any(a.state == "missing" for a in waiting) and index % SEARCH_EVERY == 0:
            return self._region_box(region, shape)
        blobs = [self._window(self.animals[g[0]].box, shape) for g in self.groups
                 if self.animals[g[0]].region == region]
        if not blobs:
            return None
        return (min(b[0] for b in blobs), min(b[1] for b in blobs), max(b[2] for b in blobs),
                max(b[3] for b in blobs))

    def _recover(self, gray, index, results, first=False):
        """Assign the bodies no animal holds to the suspended animals (all of a group at once)."""
        shape = gray.shape[:2]
        taken = [(a.mask, a.box) for a in self.animals if a.state == "tracking" and a.mask is not None]
        regions = sorted({a.region for a in self.animals if a.state != "tracking"})
        for region in regions:
            box = self._search_box(region, shape, index, first)
            if box is None:
                continue
            bodies, used = find_bodies(gray, self.p, self.allowed(region, box, shape, taken), box,
                                       self.polarity, self.background)
            if self.polarity == "auto" and bodies:
                self.polarity = used
            bodies = [b for b in bodies if not any(masks_touch(b.mask, b.box, m, bx) for m, bx in taken)]
            waiting = [k for k, a in enumerate(self.animals) if a.region == region and a.state != "tracking"]
            if first:
                self._number(waiting, bodies)
            pairs = self._assign(waiting, bodies, index)
            for k, j in pairs:
                others = taken + [(b.mask, b.box) for i, b in enumerate(bodies) if i != j]
                result = self._start(k, bodies[j], gray, index, others)
                if result is not None:
                    results[k] = result
                    taken.append((result.mask, result.box))
        self._update_groups(gray)

    def _number(self, waiting, bodies):
        """First frame: the largest bodies, numbered by x (one per well: the well's largest)."""
        if not self.wells:
            keep = sorted(bodies[:len(waiting)], key=lambda b: (b.centre[0], b.centre[1]))
            bodies[:] = keep
        for k, b in zip(waiting, bodies):
            self.animals[k].centre, self.animals[k].axis = b.centre, b.axis
            self.animals[k].areas.append(b.area)

    def _assign(self, waiting, bodies, index) -> list[tuple[int, int]]:
        """(animal, body) pairs by linear_sum_assignment; a group's members only all together."""
        from scipy.optimize import linear_sum_assignment

        if not waiting or not bodies:
            return []
        big = 1e6
        cost = np.full((len(waiting), len(bodies)), big)
        for i, k in enumerate(waiting):
            a = self.animals[k]
            where = a.predicted(index)
            scale = max(a.length, np.sqrt(a.area) if a.area else 0.0, 10.0)
            for j, b in enumerate(bodies):
                if a.area and not (SIZE_RANGE[0] * a.area <= b.area <= SIZE_RANGE[1] * a.area):
                    continue
                if where is None:
                    cost[i, j] = j  # nothing known: the largest first
                    continue
                distance = float(np.hypot(*(b.centre - where))) / scale
                if a.state == "touch" and distance > 1.5:
                    continue
                turn = 1 - abs(float(np.dot(a.axis, b.axis))) if a.axis is not None else 0.0
                cost[i, j] = distance + 0.5 * turn + abs(np.log(b.area / a.area)) if a.area else distance
        rows, cols = linear_sum_assignment(cost)
        pairs = {waiting[i]: j for i, j in zip(rows, cols) if cost[i, j] < big}
        for group in list(self.groups):
            if not all(k in pairs for k in group):
                for k in group:
                    pairs.pop(k, None)
        return sorted(pairs.items())

    def _start(self, k, body: Body, gray, index, others):
        """A fresh Tracker for animal ``k`` on ``body`` (its window alone)."""
        a = self.animals[k]
        tracker = Tracker(replace(self.single, faint_ends="off", faint_check=None), background=self.background)
        tracker.segmenter, tracker.floor = WindowSegmenter(self.single, self.background), self.floor
        window = self._window(body.box, gray.shape, grow=8)
        tracker.segmenter.restrict(self.allowed(a.region, window, gray.shape, others))
        if self.polarity != "auto":
            # segmented first around the body found (a threshold's levels are then the local ones,
            # as on every later frame), with the polarity the search found
            tracker.segmenter.polarity, tracker.segmenter.last_box = self.polarity, body.box
        try:
            result = tracker(gray, index)
        except InputError:  # the automatic start refused this body (e.g. shorter than epsilon)
            return None
        if result.mask is None:
            return None
        for group in self.groups:
            if k in group:
                group.remove(k)
        self.groups = [g for g in self.groups if g]
        a.state, a.tracker = "tracking", tracker
        return result

    def _update_groups(self, gray):
        """A suspended group's blob follows the body that holds it (or the group breaks up as missing)."""
        shape = gray.shape[:2]
        for group in self.groups:
            blob = self.animals[group[0]]
            window = self._window(blob.box, shape)
            bodies, _ = find_bodies(gray, self.p, self.allowed(blob.region, window, shape), window,
                                    self.polarity, self.background)
            near = [b for b in bodies if masks_touch(b.mask, b.box, blob.mask, blob.box)]
            if not near:
                for k in group:
                    self.animals[k].state = "missing"
                group.clear()
                continue
            union = union_of([(b.mask, b.box) for b in near])
            for k in group:
                self.animals[k].mask, self.animals[k].box = union
        self.groups = [g for g in self.groups if g]
