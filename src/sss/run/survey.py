"""The body of a recording, surveyed before any tracking: how large the animal is, from frames spread
over the whole recording, so that what the run learns comes from frames that hold it.

A run's first frames are not always the animal's: the camera starts before the animal is put in, the
lamp warms up, the view is blurred while the camera settles. On such frames the largest thing the
segmentation finds is a speck of the floor or a blurred smudge, and a start there outlives them (the
search window, the ends, the lengths stay on the speck while the animal swims elsewhere). The survey
gives the size a body of this recording has; the automatic start waits for a frame whose body is within
:data:`sss.track.start.START_RATIO` of it (``not_the_body``), so the run after an empty opening is the
run that starts where the body appears.
"""
from __future__ import annotations

import logging
import time
from dataclasses import replace

import numpy as np

from ..params import SkeletonParams
from ..segment.choose import DECISION_FRAMES, make_segmenter
from .sequential import frame_channel
from .temporal import spread_frames

#: frames spread over the recording that are segmented (each on its own, the whole frame): the frames
#: of the segmentation's decision, read once for both
SURVEY_FRAMES = DECISION_FRAMES
#: the body's area is this quantile of the largest body's area over the survey's frames that hold one:
#: the animal's, never a frame's outlier (a hand, a reflection) unless it is on most of them
BODY_QUANTILE = 0.75

log = logging.getLogger("sss")


def surveys(params: SkeletonParams) -> bool:
    """The run chooses its start points itself (one body, no points given, no annotated track)."""
    return params.basal is None and params.tips is None and params.resolved_mode() != "track" \
        and params.masks is None


def largest_area(frame, params: SkeletonParams, background=None) -> int:
    """The area (px) of the largest body a fresh segmenter finds in the whole ``frame``; 0 for none,
    or one that hardly stands out from the background (a blank frame's noise)."""
    segmenter = make_segmenter(params, background)
    gray, bgr = segmenter.grey(frame)
    seg = segmenter.segment(gray, bgr)
    return 0 if seg is None or seg.low_contrast else int(seg.area)


def survey_body(source, params: SkeletonParams, background=None, sample=None) -> tuple[SkeletonParams, dict]:
    """(``params`` with ``body_area`` set, a record for the written params): the BODY_QUANTILE of the
    largest body's area over SURVEY_FRAMES frames spread over the whole recording (not only the
    excerpt ``frames``, so that every excerpt and every chunk of a parallel run waits alike).
    ``sample``: (index, frame) of frames spread over the recording, read already
    (:func:`sss.run.choice.recording_sample`).
    Params that do not :func:`surveys`, or a recording with no body on any surveyed frame, are
    returned as they are."""
    if not surveys(params):
        return params, {}
    tick = time.perf_counter()
    if sample is None:
        sample = spread_frames(source, params, SURVEY_FRAMES, channel=frame_channel(params))
    areas = np.array([largest_area(frame, params, background) for _, frame in sample])
    if not areas.any():
        return params, {}
    body_area = float(np.quantile(areas[areas > 0], BODY_QUANTILE))
    record = {"body_area": round(body_area, 1), "areas": areas.tolist(),
              "seconds": round(time.perf_counter() - tick, 3)}
    log.info("survey: a body of %.0f px over %d frames, %.2f s", body_area, len(areas), record["seconds"])
    return replace(params, body_area=body_area), {"survey": record}
