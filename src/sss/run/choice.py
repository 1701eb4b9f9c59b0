"""``threshold: auto`` resolved for a whole video, once, before any tracking: the rule of
:mod:`sss.segment.choose` on the video's first frames with a body, so that every chunk of a parallel
run and every animal use one segmentation, and ``sss inspect`` recommends what the run will use.

With no background asked for, the rule first asks whether subtracting the video's static floor (a
temporal background, :mod:`sss.segment.choose_floor`) lowers the noise without eating the body; when
it does, the strict / sensitive choice is then made on the subtracted frames."""
from __future__ import annotations

import logging
import time

from ..io.video import open_frames
from ..params import SkeletonParams
from ..segment.choose import (
    DECISION_FRAMES,
    DECISION_STEP,
    DECISION_WINDOW,
    choose,
    chooses,
    frame_evidence,
    matched,
)
from ..segment.choose_floor import body_polarity, choose_floor, floor_evidence, with_floor
from .sequential import frame_channel
from .temporal import MIN_FRAMES, temporal_background

log = logging.getLogger("sss")


def resolve_threshold(source, params: SkeletonParams, background=None) -> tuple[SkeletonParams, dict]:
    """(params with ``threshold: auto`` resolved, notes for the written params): :func:`resolve`
    without the background model it chose."""
    chosen, notes, _ = resolve(source, params, background)
    return chosen, notes


def resolve(source, params: SkeletonParams, background=None) -> tuple[SkeletonParams, dict, object]:
    """(params with ``threshold: auto`` resolved, notes for the written params, the background model
    to run with) by the rule of :mod:`sss.segment.choose`, on the first DECISION_FRAMES frames with a
    body among every DECISION_STEP-th of the first DECISION_WINDOW frames of the range (frames that do
    not decode are skipped). Other thresholds are returned as they are, with no notes. The choice is
    logged and recorded with its evidence under ``segmentation`` (and ``threshold_requested: auto``;
    the floor's decision under ``floor``, ``background_requested: none``)."""
    if not chooses(params):
        return params, {}, background
    tick = time.perf_counter()
    frames = open_frames(source, params.roi, params.frames, frame_channel(params))
    decision = []
    for k, (index, frame) in enumerate(frames.with_damaged()):
        if k >= DECISION_WINDOW or len(decision) >= DECISION_FRAMES:
            break
        if k % DECISION_STEP or frame is None:
            continue
        if (found := frame_evidence(frame, index, params, background)) is not None:
            decision.append((found, frame))
    notes = {}
    floor = _floor(source, params, decision, background, len(frames), notes)
    if floor is not None:
        params, background = with_floor(params, floor.fixed_polarity), floor
        decision = [(found, frame) for e, frame in decision
                    if (found := frame_evidence(frame, e.frame, params, floor)) is not None]
    evidence = [e for e, _ in decision]
    chosen, record = choose(params, evidence)
    record["seconds"] = round(time.perf_counter() - tick, 3)
    log.info("threshold auto: %s%s (sensitive mask continues the body on %d of %d frames with a body), %.2f s",
             record["chosen"], " on the frames less their static floor" if floor is not None else "",
             sum(e.misses_body for e in evidence), len(evidence), record["seconds"])
    notes.update(threshold_requested="auto", segmentation=record)
    return chosen, notes, matched(background, chosen)


def _floor(source, params, decision, background, length, notes):
    """The temporal floor to subtract (a :class:`sss.segment.background.TemporalBackground`), or None:
    when a background was asked for, the video is too short, no decision frame holds a body, or the
    floor's rule (:func:`sss.segment.choose_floor.choose_floor`) refuses it. ``notes`` gets the record."""
    if background is not None or params.background != "none" or params.colour_range is not None \
            or length < MIN_FRAMES or not decision:
        return None
    polarity = body_polarity(decision[0][1], params)
    floor = temporal_background(params, source, polarity)
    if floor is None:
        return None
    evidence = [e for e in (floor_evidence(frame, found.frame, params, floor) for found, frame in decision)
                if e is not None]
    use, record = choose_floor(evidence)
    notes.update(background_requested="none", floor=record)
    return floor if use else None
