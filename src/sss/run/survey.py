"""The body of a recording, surveyed before any tracking: how large the animal is, from frames spread
over the whole recording, so that what the run learns comes from frames that hold it.

A run's first frames are not always the animal's: the camera starts before the animal is put in, the
lamp warms up, the view is blurred while the camera settles. On such frames the largest thing the
segmentation finds is a speck of the floor or a blurred smudge, and a start there outlives them (the
search window, the ends, the lengths stay on the speck while the animal swims elsewhere). The survey
gives the size a body of this recording has; the automatic start waits for a frame whose body is within
:data:`sss.track.start.START_RATIO` of it (``not_the_body``), so the run after an empty opening is the
run that starts where the body appears.

The survey also gives the body's length, and a search radius ``epsilon`` left at its default is at most
half of it (:data:`sss.track.motion.JUMP_SHARE`, the share of its length an end may move in one frame):
a 20 px disc round each end of a 25 px larva holds both of its ends.
"""
from __future__ import annotations

import logging
import time
from dataclasses import replace

import cv2
import numpy as np

from ..params import SkeletonParams
from ..segment.choose import DECISION_FRAMES, in_frame, longest_path, make_segmenter
from ..track.motion import JUMP_SHARE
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


def largest_body(frame, params: SkeletonParams, background=None, longest: float = np.inf) -> tuple[int, float]:
    """(area px, length px) of the largest body a fresh segmenter finds in the whole ``frame``; (0, 0.0)
    for none, or one that hardly stands out from the background (a blank frame's noise). The length is
    the geodesic one up to ``longest``, and ``longest`` for a body whose half perimeter (the longest
    any path inside it can be) is longer: the travel times of a large body are not paid for."""
    segmenter = make_segmenter(params, background)
    gray, bgr = segmenter.grey(frame)
    seg = segmenter.segment(gray, bgr)
    if seg is None or seg.low_contrast:
        return 0, 0.0
    contours, _ = cv2.findContours(seg.mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if max((cv2.arcLength(c, True) for c in contours), default=0.0) / 2 >= longest:
        return int(seg.area), float(longest)
    return int(seg.area), min(longest_path(in_frame(seg, gray.shape))[0], float(longest))


def survey_body(source, params: SkeletonParams, background=None, sample=None) -> tuple[SkeletonParams, dict]:
    """(``params`` with ``body_area`` set, a record for the written params): the BODY_QUANTILE of the
    largest body's area over SURVEY_FRAMES frames spread over the whole recording (not only the
    excerpt ``frames``, so that every excerpt and every chunk of a parallel run waits alike), and a
    default ``epsilon`` at most JUMP_SHARE of that body's length (the same quantile of its lengths).
    ``sample``: (index, frame) of frames spread over the recording, read already
    (:func:`sss.run.choice.recording_sample`).
    Params that do not :func:`surveys`, or a recording with no body on any surveyed frame, are
    returned as they are."""
    if not surveys(params):
        return params, {}
    tick = time.perf_counter()
    if sample is None:
        sample = spread_frames(source, params, SURVEY_FRAMES, channel=frame_channel(params))
    # a body this long or longer keeps the default epsilon (a user's is the user's: no length needed)
    longest = params.epsilon / JUMP_SHARE if params.epsilon == SkeletonParams.epsilon else 0.0
    bodies = np.array([largest_body(frame, params, background, longest) for _, frame in sample],
                      float).reshape(-1, 2)
    found = bodies[:, 0] > 0
    if not found.any():
        return params, {}
    body_area, body_length = (float(np.quantile(bodies[found, k], BODY_QUANTILE)) for k in (0, 1))
    record = {"body_area": round(body_area, 1), "areas": bodies[:, 0].astype(int).tolist(),
              "seconds": round(time.perf_counter() - tick, 3)}
    params = replace(params, body_area=body_area)
    if params.epsilon == SkeletonParams.epsilon and body_length < longest:
        params = replace(params, epsilon=round(max(JUMP_SHARE * body_length, 1.0), 1))
        record.update(body_length=round(body_length, 1), epsilon_from_body=params.epsilon)
    log.info("survey: a body of %.0f px over %d frames, %.2f s", body_area, len(bodies), record["seconds"])
    return params, {"survey": record}
