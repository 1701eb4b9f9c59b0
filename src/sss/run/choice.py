"""``threshold: auto`` resolved for a whole video, once, before any tracking: the rule of
:mod:`sss.segment.choose` on the video's first frames with a body, so that every chunk of a parallel
run and every animal use one segmentation, and ``sss inspect`` recommends what the run will use.

When the rule chooses the sensitive candidate (the strict mask misses a faint part of the body) and
no background was asked for, it then asks whether the faint part is hidden by a static floor: a
temporal background (:mod:`sss.segment.choose_floor`) that lowers the floor's noise without eating
the body is subtracted from every frame before the sensitive threshold. With a background model
each candidate sees the background blurred as its own frames are."""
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
from ..segment.choose_floor import body_polarity, choose_floor, floor_evidence, on_floor
from .sequential import frame_channel
from .temporal import MIN_FRAMES, temporal_background

log = logging.getLogger("sss")


def resolve_threshold(source, params: SkeletonParams, background=None) -> tuple[SkeletonParams, dict]:
    """(params with ``threshold: auto`` resolved, notes for the written params): :func:`resolve`
    without the background model."""
    chosen, notes, _ = resolve(source, params, background)
    return chosen, notes


def resolve(source, params: SkeletonParams, background=None) -> tuple[SkeletonParams, dict, object]:
    """(params with ``threshold: auto`` resolved, notes for the written params, the background model
    to run with, blurred as the chosen params blur) by the rule of :mod:`sss.segment.choose`, on the
    first DECISION_FRAMES frames with a body among every DECISION_STEP-th of the first DECISION_WINDOW
    frames of the range (frames that do not decode are skipped); then, for the sensitive candidate,
    the floor's rule (:func:`_floor`). Other thresholds are returned as they are, with no notes. The
    choice is logged and recorded with its evidence under ``segmentation`` (and
    ``threshold_requested: auto``; the floor's under ``floor`` and ``background_requested``)."""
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
    evidence = [e for e, _ in decision]
    chosen, record = choose(params, evidence)
    notes = {"threshold_requested": "auto", "segmentation": record}
    floor = _floor(source, params, decision, background, notes) if record["chosen"] == "adaptive" else None
    if floor is not None:
        chosen, background = on_floor(chosen, floor.fixed_polarity), floor
    record["seconds"] = round(time.perf_counter() - tick, 3)
    log.info("threshold auto: %s%s (sensitive mask continues the body on %d of %d frames with a body), %.2f s",
             record["chosen"], ", on the frames less their static floor" if floor is not None else "",
             sum(e.misses_body for e in evidence), len(evidence), record["seconds"])
    return chosen, notes, matched(background, chosen)


def _floor(source, params, decision, background, notes):
    """The temporal floor to subtract (a :class:`sss.segment.background.TemporalBackground`), or None:
    when a background or a colour range was asked for, the recording has fewer than MIN_FRAMES
    frames, or the floor's rule (:func:`sss.segment.choose_floor.choose_floor`) refuses it (it does
    not lower the noise, or it eats the body: an animal that never moves). ``notes`` gets the record."""
    if background is not None or params.background != "none" or params.colour_range is not None or not decision:
        return None
    if len(open_frames(source, params.roi, None, params.channel)) < MIN_FRAMES:  # the floor is the recording's
        return None
    floor = temporal_background(params, source, body_polarity(decision[0][1], params))
    evidence = [e for e in (floor_evidence(frame, found.frame, params, floor) for found, frame in decision)
                if e is not None]
    use, record = choose_floor(evidence)
    notes.update(background_requested="none", floor=record)
    return floor if use else None
