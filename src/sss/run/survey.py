"""The body of a recording, surveyed before any tracking: how large the animal is, from frames spread
over the whole recording, so that what the run learns comes from frames that hold it.

A run's first frames are not always the animal's: the camera starts before the animal is put in, the
lamp warms up, the view is blurred while the camera settles. On such frames the largest thing the
segmentation finds is a speck of the floor or a blurred smudge, and a start there outlives them (the
search window, the ends, the lengths stay on the speck while the animal swims elsewhere). The survey
gives the size a body of this recording has; the automatic start waits for a frame whose body is within
:data:`sss.track.tracker.START_RATIO` of it (``not_the_body``), so the run after an empty opening is the
run that starts where the body appears.
"""
from __future__ import annotations

import logging
import time
from dataclasses import replace

import numpy as np

from ..params import SkeletonParams
from ..segment.choose import DECISION_FRAMES, longest_path, make_segmenter
from ..track.tracker import DEFAULT_EPSILON
from .sequential import frame_channel
from .temporal import spread_frames

#: frames spread over the recording that are segmented (each on its own, the whole frame): the frames
#: of the segmentation's decision, read once for both
SURVEY_FRAMES = DECISION_FRAMES
#: the body's area is this quantile of the largest body's area over the survey's frames: the animal's
#: when it is in view on a quarter of them or more, never a frame's outlier (a hand, a reflection)
BODY_QUANTILE = 0.75
#: one curve: the default search radius grows to this share of the body's length (the share that the
#: default 20 px is of the ~100 px larvae and worms it was set on), so that the ends of a long body,
#: which move farther per frame, stay inside their discs (the 456 px sunfish: tip_at_search_edge)
EPSILON_SHARE = 0.2
#: the body's length is the median over this many surveyed bodies nearest its area
LENGTH_FRAMES = 3

log = logging.getLogger("sss")


def surveys(params: SkeletonParams) -> bool:
    """The run chooses its start points itself (one body, no points given, no annotated track)."""
    return params.basal is None and params.tips is None and params.resolved_mode() != "track" \
        and params.masks is None


def largest_body(frame, params: SkeletonParams, background=None) -> np.ndarray | None:
    """The mask (bool, its box) of the largest body a fresh segmenter finds in the whole ``frame``;
    None for none, or one that hardly stands out from the background (a blank frame's noise)."""
    segmenter = make_segmenter(params, background)
    gray, bgr = segmenter.grey(frame)
    seg = segmenter.segment(gray, bgr)
    return None if seg is None or seg.low_contrast else seg.mask


def survey_body(source, params: SkeletonParams, background=None, sample=None) -> tuple[SkeletonParams, dict]:
    """(``params`` with ``body_area`` set, and a default ``epsilon`` scaled to the body; a record for
    the written params): the BODY_QUANTILE of the largest body's area over SURVEY_FRAMES frames spread
    over the whole recording (not only the excerpt ``frames``, so that every excerpt and every chunk of
    a parallel run waits alike). One curve with the default search radius: epsilon becomes
    EPSILON_SHARE of the body's length (the median over the LENGTH_FRAMES surveyed bodies nearest that
    area), when that is longer. ``sample``: (index, frame) of frames spread over the recording, read
    already (:func:`sss.run.choice.recording_sample`).
    Params that do not :func:`surveys`, or a recording with no body on any surveyed frame, are
    returned as they are."""
    if not surveys(params):
        return params, {}
    tick = time.perf_counter()
    if sample is None:
        sample = spread_frames(source, params, SURVEY_FRAMES, channel=frame_channel(params))
    masks = [largest_body(frame, params, background) for _, frame in sample]
    areas = np.array([0 if m is None else int(np.count_nonzero(m)) for m in masks])
    if not areas.any():
        return params, {}
    body_area = float(np.quantile(areas, BODY_QUANTILE))
    chosen = replace(params, body_area=body_area)
    # the length of the bodies nearest that area (a few: each costs two fast-marching solves)
    nearest = np.argsort(np.abs(np.log(np.maximum(areas, 1) / body_area)))[:LENGTH_FRAMES]
    body_length = float(np.median([longest_path(masks[k])[0] for k in nearest if masks[k] is not None]))
    record = {"body_area": round(body_area, 1), "areas": areas.tolist(), "body_length": round(body_length, 1)}
    if params.arms == 1 and params.epsilon == DEFAULT_EPSILON and EPSILON_SHARE * body_length > params.epsilon:
        chosen = replace(chosen, epsilon=round(EPSILON_SHARE * body_length, 1))
        record["epsilon_requested"] = params.epsilon
    record["seconds"] = round(time.perf_counter() - tick, 3)
    log.info("survey: a body of %.0f px, %.0f px long, over %d frames; epsilon %g px, %.2f s", body_area,
             body_length, len(areas), chosen.epsilon, record["seconds"])
    return chosen, {"survey": record}
