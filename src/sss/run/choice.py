"""``threshold: auto`` resolved for a whole video, once, before any tracking: the rule of
:mod:`sss.segment.choose` on frames with a body spread over the whole recording, so that every chunk of a parallel
run and every animal use one segmentation, and ``sss inspect`` recommends what the run will use.

With a background model (``background: median``, ``temporal`` or an image), each candidate sees the
background blurred as its own frames are (the sensitive candidate blurs more than the strict one)."""
from __future__ import annotations

import logging
import time

from ..params import SkeletonParams
from ..segment.choose import DECISION_FRAMES, choose, chooses, decided, frame_evidence, matched
from .sequential import frame_channel
from .temporal import spread_frames

log = logging.getLogger("sss")


def resolve_threshold(source, params: SkeletonParams, background=None) -> tuple[SkeletonParams, dict]:
    """(params with ``threshold: auto`` resolved, notes for the written params): :func:`resolve`
    without the background model."""
    chosen, notes, _ = resolve(source, params, background)
    return chosen, notes


def resolve(source, params: SkeletonParams, background=None, sample=None) -> tuple[SkeletonParams, dict, object]:
    """(params with ``threshold: auto`` resolved, notes for the written params, the background model
    blurred as the chosen params blur) by the rule of :mod:`sss.segment.choose`, on the frames with a
    body among DECISION_FRAMES spread over the whole recording, so that every excerpt of it
    (``frames``) is segmented alike; of the excerpt when those frames hold no body (frames that do
    not decode are skipped; it stops as soon as the frames left could not change the outcome).
    ``sample``: those frames of the whole recording, when the caller has read them already
    (:func:`recording_sample`). Other thresholds are returned as they are, with no notes. The choice is logged and recorded with its evidence under
    ``segmentation`` (and ``threshold_requested: auto``)."""
    if not chooses(params):
        return params, {}, background
    tick = time.perf_counter()
    evidence = decision_evidence(source, params, None, background, sample)  # the recording's, for every excerpt
    if not evidence and params.frames is not None:  # no body there: the excerpt's own first frames
        evidence = decision_evidence(source, params, params.frames, background)
    chosen, record = choose(params, evidence)
    record["seconds"] = round(time.perf_counter() - tick, 3)
    log.info("threshold auto: %s (sensitive mask continues the body on %d of %d frames with a body), %.2f s",
             record["chosen"], sum(e.misses_body for e in evidence), len(evidence), record["seconds"])
    return chosen, {"threshold_requested": "auto", "segmentation": record}, matched(background, chosen)


def recording_sample(source, params) -> list:
    """(index, frame) of the DECISION_FRAMES frames spread over the whole recording, in the channel the
    run reads (what the decision and the survey of the body look at)."""
    return spread_frames(source, params, DECISION_FRAMES, None, frame_channel(params))


def decision_evidence(source, params, frame_range, background=None, sample=None) -> list:
    """The :class:`sss.segment.choose.Evidence` of the DECISION_FRAMES frames spread evenly over
    ``frame_range`` (None: the whole recording), those with a body, in order, until the outcome is
    settled. Spread, not the opening's: a strict mask that loses a tail only where a moving pattern
    or a band of light crosses it, a body that appears late, an opening that is blurred or empty are
    all seen as the whole recording shows them. ``sample``: those frames, read already."""
    frames = sample if sample is not None else spread_frames(source, params, DECISION_FRAMES, frame_range,
                                                             frame_channel(params))
    evidence = []
    for k, (index, frame) in enumerate(frames):
        if decided(evidence, len(frames) - k):
            break
        if (found := frame_evidence(frame, index, params, background)) is not None:
            evidence.append(found)
    return evidence
