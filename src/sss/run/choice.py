"""``threshold: auto`` resolved for a whole video, once, before any tracking: the rule of
:mod:`sss.segment.choose` on frames with a body spread over the whole recording, so that every chunk of a parallel
run and every animal use one segmentation, and ``sss inspect`` recommends what the run will use.

With a background model (``background: median``, ``temporal`` or an image), each candidate sees the
background blurred as its own frames are (the sensitive candidate blurs more than the strict one)."""
from __future__ import annotations

import logging
import time
from dataclasses import replace

import numpy as np

from ..io.video import in_channel, open_frames
from ..params import SkeletonParams
from ..segment.channel import choose_channel, is_colour
from ..segment.choose import DECISION_FRAMES, SpreadMasks, choose, chooses, decided, frame_evidence, matched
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


def resolve_channel(source, params: SkeletonParams) -> tuple[SkeletonParams, dict, list | None]:
    """(params with ``channel: auto`` resolved, notes for the written params, the (index, BGR frame)
    it was judged on or None): the grey level, or the colour channel in which the body stands out
    (:mod:`sss.segment.channel`), judged on DECISION_FRAMES frames spread over a colour recording; the
    grey level at once for grey frames, a colour range (which reads the colours themselves) and
    external masks."""
    if params.channel != "auto":
        return params, {}, None
    first = [frame for _, frame in open_frames(source, params.roi, (0, 1), "bgr")]
    if params.colour_range or params.masks or not is_colour(first):
        return replace(params, channel="gray"), {}, None
    sample = spread_frames(source, params, DECISION_FRAMES, None, "bgr")
    channel, record = choose_channel([frame for _, frame in sample], params)
    log.info("channel auto: %s", channel)
    return replace(params, channel=channel), {"channel_requested": "auto", "channel_choice": record}, sample


def recording_sample(source, params, colour=None) -> list:
    """(index, frame) of the DECISION_FRAMES frames spread over the whole recording, in the channel the
    run reads (what the decision and the survey of the body look at); from ``colour``, the same frames
    in BGR, when :func:`resolve_channel` read them already."""
    if colour is not None:
        return [(index, in_channel(frame, frame_channel(params))) for index, frame in colour]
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
    spread = SpreadMasks(spread_over(frames), params, background)
    for k, (index, frame) in enumerate(frames):
        if decided(evidence, len(frames) - k):
            break
        if (found := frame_evidence(frame, index, params, background, spread)) is not None:
            evidence.append(found)
    return evidence


def spread_over(frames, count: int = 4) -> list:
    """``count`` of the sample's (index, frame) pairs spread over it (what a static shape of the scene
    looks the same on and an animal does not: :class:`sss.segment.choose.SpreadMasks`)."""
    return [frames[j] for j in sorted({int(round(x)) for x in np.linspace(0, len(frames) - 1, count)})]
