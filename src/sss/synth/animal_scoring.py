"""A several-animal run scored against the generator's truth (issue 28's "Done when"): each output
animal's ok curve matched on each frame to the true animal it lies on, and counted: animal-frames ok
(outside contacts), ok-but-wrong, ok head to tail, identity switches (outside contacts and at them).

The truth is per frame the list of every true animal's (centreline [M, 2] head first, half-width
[M]), as :func:`sss.synth.several.swimmers` gives it (:func:`scene_truth` for a
:func:`sss.synth.several.scene`); a curve is judged by the one-body grid's
:func:`sss.synth.variations.scoring.frame_score`.
"""
from __future__ import annotations

import numpy as np

from .several import scene_bodies, swimmers
from .variations.scoring import MAX_ERROR, frame_score

#: two true bodies closer than the sum of their half-widths plus this (px) anywhere are in contact
CONTACT_MARGIN = 2.0


def scene_truth(arena: str, count: int, length: float = 60.0, frames: int = 30, touching: bool = False):
    """The truth of :func:`sss.synth.several.scene`'s recording (frame k is the bodies at t = k): per
    frame the (centreline, radius) of every animal, in the order the scene draws them."""
    return swimmers(scene_bodies(arena, count, length, frames, touching), frames)


def _bodies_touch(a, b, margin: float = CONTACT_MARGIN) -> bool:
    """Whether two true bodies (centreline, radius) come closer than their half-widths + ``margin``."""
    (ca, ra), (cb, rb) = a, b
    reach = ra.max() + rb.max() + margin
    if np.any(ca.min(axis=0) - reach > cb.max(axis=0)) or np.any(cb.min(axis=0) - reach > ca.max(axis=0)):
        return False
    gap = np.hypot(ca[:, None, 0] - cb[None, :, 0], ca[:, None, 1] - cb[None, :, 1])
    return bool(np.any(gap < ra[:, None] + rb[None, :] + margin))


def contacts(truth, margin: float = CONTACT_MARGIN) -> tuple[np.ndarray, int]:
    """(bool [frames, animals]: the true animal touches another on the frame, the number of contacts:
    per pair of animals, the stretches of consecutive frames on which the two touch)."""
    frames, animals = len(truth), len(truth[0]) if len(truth) else 0
    touching = np.zeros((frames, animals), bool)
    events, before = 0, set()
    for k, tubes in enumerate(truth):
        now = {(a, b) for a in range(animals) for b in range(a + 1, animals)
               if _bodies_touch(tubes[a], tubes[b], margin)}
        for a, b in now:
            touching[k, [a, b]] = True
        events += len(now - before)
        before = now
    return touching, events


def _candidates(curve: np.ndarray, tubes, slack: float) -> list[int]:
    """The true animals whose bounding box, grown by ``slack`` px, meets the curve's."""
    low, high = curve.min(axis=0), curve.max(axis=0)
    return [a for a, (c, _) in enumerate(tubes)
            if np.all(c.min(axis=0) - slack <= high) and np.all(c.max(axis=0) + slack >= low)]


def match_curve(curve: np.ndarray, tubes) -> tuple[int | None, dict | None]:
    """(the true animal a curve [N, 2] lies on, its :func:`frame_score` against it): the true animal
    nearest by mean distance, if that is within frame_score's bar (MAX_ERROR px); (None, None) for a
    curve on no true animal (also one with points that are not finite)."""
    curve = np.asarray(curve, float)
    if not np.isfinite(curve).all() or len(curve) < 2:
        return None, None
    best, best_score = None, None
    for a in _candidates(curve, tubes, slack=MAX_ERROR + max(float(r.max()) for _, r in tubes)):
        score = frame_score(curve, *tubes[a])
        if best_score is None or score["mean_error"] < best_score["mean_error"]:
            best, best_score = a, score
    if best_score is None or not best_score["mean_error"] <= MAX_ERROR:
        return None, None
    return best, best_score


def _switches(matched: list[list], touching: np.ndarray) -> list[tuple]:
    """(output animal, frame, next ok frame, true animal before, after, at a contact) of every change of
    an output animal's true animal between two of its consecutive matched ok frames; at a contact: one
    of the two true animals touches another on a frame from the one to the next."""
    out = []
    for animal, track in enumerate(matched):
        for (k0, a0), (k1, a1) in zip(track, track[1:]):
            if a0 != a1:
                out.append((animal, k0, k1, a0, a1, bool(touching[k0:k1 + 1, [a0, a1]].any())))
    return out


def score_animals(points: np.ndarray, ok: np.ndarray, truth, frame_index=None) -> dict:
    """Score a several-animal run against the truth.

    Parameters
    ----------
    points : float [R, animals, N, 2] the run's curves (one arm: the arm axis squeezed), px.
    ok : bool [R, animals].  truth : per clip frame, the (centreline, radius) of every true animal.
    frame_index : int [R] the clip frame of each row (skeleton.npz ``frame``; None: row r is frame r).

    Returns
    -------
    dict: ``animal_frames`` (true animal-frames), ``ok`` (ok output curves), ``outside`` (true
    animal-frames whose animal touches no other), ``ok_outside`` (of these, those an ok right curve
    lies on), ``fraction_ok_outside``; ``ok_but_wrong`` (ok curves on no true animal or wrong against
    the one they lie on, :func:`frame_score`), ``wrong_reasons`` {what: curves} ("on_none", "error",
    "short", "end"), ``wrong`` [(frame, animal)]; ``head_to_tail`` (ok curves lying on a true animal
    whose first point is nearer its tail, the thin end, than its head) and ``head_to_tail_at``;
    ``switches``, ``switches_outside`` (neither true animal in a contact from the one ok frame to the
    next), ``switch_list`` (:func:`_switches`); ``contacts`` (:func:`contacts`' count) and
    ``contact_frames`` (frames on which some two true animals touch).
    """
    points, ok = np.asarray(points), np.asarray(ok, bool)
    index = np.arange(len(ok)) if frame_index is None else np.asarray(frame_index, int)
    touching, events = contacts(truth)
    matched = [[] for _ in range(ok.shape[1])]
    wrong, reasons, flipped, right = [], {}, [], set()
    for row, k in enumerate(index):
        for animal in np.flatnonzero(ok[row]):
            a, score = match_curve(points[row, animal], truth[k])
            whys = ["on_none"] if a is None else score["wrong"]
            for why in whys:
                reasons[why] = reasons.get(why, 0) + 1
            if whys:
                wrong.append((int(k), int(animal)))
            if a is None:
                continue
            matched[animal].append((int(k), a))
            if score["reversed"]:
                flipped.append((int(k), int(animal)))
            if not whys and not touching[k, a]:
                right.add((int(k), a))
    switch_list = _switches(matched, touching)
    outside = int((~touching).sum())
    return {"animal_frames": int(touching.size), "ok": int(ok.sum()), "outside": outside,
            "ok_outside": len(right), "fraction_ok_outside": len(right) / outside if outside else np.nan,
            "ok_but_wrong": len(wrong), "wrong_reasons": reasons, "wrong": wrong,
            "head_to_tail": len(flipped), "head_to_tail_at": flipped,
            "switches": len(switch_list), "switches_outside": sum(not s[-1] for s in switch_list),
            "switch_list": switch_list, "contacts": events, "contact_frames": int(touching.any(axis=1).sum())}
