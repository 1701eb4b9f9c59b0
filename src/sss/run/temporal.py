"""The frames a background model is made from, and the temporal background of a run
(``background: temporal``): the floor seen through the animals, made from frames spread over the
whole recording (:class:`sss.segment.background.TemporalBackground`). The same floor is what a
faint tail tip is traced against (``faint_ends``, :func:`resolve_faint_ends`).

Memory stays bounded: a sample of frames is read (in one pass when it is most of the frames, else
each on its own, so a cut file gives the frames it holds), never the whole video. A video of fewer
than MIN_FRAMES frames (a single image, a short clip) has no temporal background: the floor cannot be
told from a resting animal there. Segmenting the frame less its floor is asked for explicitly
(``background: temporal``; the adaptive threshold on the subtracted frames overshoots tail ends); by
default the floor only serves the faint tail tip's trace.
"""
from __future__ import annotations

import itertools
import logging
import time
from dataclasses import replace
from functools import lru_cache
from pathlib import Path

import cv2
import numpy as np

from ..errors import InputError
from ..io import prefetch
from ..io.video import open_frames
from ..params import SkeletonParams
from ..segment.background import TemporalBackground
from ..segment.threshold import auto_polarity
from ..track.faint_end import read_floor

#: frames the temporal background is made from (spread over the video), at most TEMPORAL_BYTES of them;
#: fewer frames than MIN_FRAMES: no temporal background (the numbers live in sss.io.prefetch, which
#: reads a run's samples ahead)
TEMPORAL_SAMPLE, TEMPORAL_BYTES, MIN_FRAMES = prefetch.TEMPORAL_SAMPLE, prefetch.TEMPORAL_BYTES, prefetch.MIN_FRAMES
#: the floor image written beside the skeleton when a faint end is traced against it
FLOOR_FILE = "floor.png"

log = logging.getLogger("sss")


def sample_frames(source, params, count: int | None = None, frame_range=None, channel: str | None = None) \
        -> list[np.ndarray]:
    """The frames of :func:`spread_frames`, without their indices."""
    return [frame for _, frame in spread_frames(source, params, count, frame_range, channel)]


def spread_frames(source, params, count: int | None = None, frame_range=None, channel: str | None = None) \
        -> list[tuple[int, np.ndarray]]:
    """(index, frame) of up to ``count`` frames (grey, or in ``channel``: None for ``params.channel``)
    spread evenly over ``frame_range`` (None: the whole recording), those that decode: when a cut or
    damaged file holds fewer frames than its container says, every k-th of the frames it does hold.
    ``count`` None: TEMPORAL_SAMPLE, fewer for frames so large that they would hold more than
    TEMPORAL_BYTES."""
    channel = channel or params.channel
    frames = open_frames(source, params.roi, frame_range, channel)
    count = prefetch.sample_count(frames.shape, count)
    n = min(len(frames), 10**6)
    picks = prefetch.picks(frames.start, n, count)
    # the samples of the whole recording a run's start reads, read ahead (sss.io.prefetch)
    ahead = prefetch.grey_frames(source, params.roi, channel) if frame_range is None else {}
    todo = np.array([i for i in picks.tolist() if i not in ahead], int)
    out = sorted([(i, ahead[i].copy()) for i in picks.tolist() if i in ahead] +
                 _read_spread(source, params, frames, n, todo, channel, len(picks)), key=lambda item: item[0])
    if len(out) < len(picks) / 2:  # the file ends early: every k-th of the frames it holds
        step = max(1, n // count)
        out = [item for k, item in enumerate(frames) if k % step == 0][:count]
    return out


def _read_spread(source, params, frames, n, picks, channel, asked) -> list[tuple[int, np.ndarray]]:
    """(index, frame) of the frames at ``picks`` (sorted) of ``frames`` (``n`` of them) that decode: in
    one pass when the sample (``asked`` frames) is most of the frames, else by seeks, the rest in one
    pass once the seeks left would cost more."""
    if not len(picks):
        return []
    if asked >= n / 2:  # most of the frames: one pass reads them faster than a seek for each
        return _in_one_pass(frames, picks)
    # a seek decodes from the keyframe before it, which in some files is the file's start: when the
    # seeks left would cost more (at the last seek's cost) than one pass over the frames left, that
    # pass reads the rest
    per_frame, out = _seconds_per_frame(frames), []
    for k, pick in enumerate(picks):
        tick = time.perf_counter()
        try:
            out += list(open_frames(source, params.roi, (int(pick), int(pick) + 1), channel))
        except InputError:  # announced by the container, not held by the file
            pass
        left = picks[k + 1:]
        end = frames.start + n
        if len(left) and (time.perf_counter() - tick) * len(left) > (end - pick) * per_frame:
            try:
                out += _in_one_pass(open_frames(source, params.roi, (int(pick) + 1, end), channel), left)
            except InputError:  # a file cut short before the frames left (the caller reads every k-th)
                pass
            break
    return out


def _in_one_pass(frames, picks) -> list[tuple[int, np.ndarray]]:
    """(index, frame) of the frames of ``frames`` whose index is in ``picks``, read in one pass (the
    others decoded only)."""
    wanted = set(np.asarray(picks).tolist())
    return [(index, gray) for index, gray in frames.picked(wanted) if gray is not None]


def _seconds_per_frame(frames, probe: int = 3) -> float:
    """Seconds one frame of ``frames`` takes to decode in a pass: the time between the first
    ``probe`` frames read one after another (opening the file is not counted)."""
    times = []
    for _ in itertools.islice(frames.with_damaged(), probe):
        times.append(time.perf_counter())
    return (times[-1] - times[0]) / (len(times) - 1) if len(times) > 1 else 0.0


def temporal_background(params, source, polarity: str | None = None) -> TemporalBackground:
    """The temporal background of ``source`` for ``params`` (its presmooth; the body's polarity from
    ``polarity``, else ``params.polarity``, else the first frame's), from the whole recording, so an
    excerpt (``params.frames``) sees the same floor. An InputError when the video has fewer than
    MIN_FRAMES frames that decode."""
    frames = sample_frames(source, params)
    if len(frames) < MIN_FRAMES:
        raise InputError(f"a temporal background needs at least {MIN_FRAMES} frames that decode; {source} has "
                         f"{len(frames)} (use --background none or median, or a background image)")
    polarity = polarity if polarity in ("dark", "bright") else params.polarity
    if polarity not in ("dark", "bright"):
        polarity = auto_polarity(frames[0], None, "hysteresis")
    return TemporalBackground(frames, polarity, params.presmooth)


def resolve_faint_ends(source, params, notes: dict, outdir) -> tuple:
    """(params with ``faint_ends`` resolved to a floor image's path or "off", ``notes`` with a record).

    "auto" traces the faint end when the automatic segmentation found faint body beyond the strict
    mask (``threshold: auto`` chose the sensitive candidate: a larva's transparent tail) in a video
    of MIN_FRAMES frames or more, for a body with one end-to-end curve (in frames whose colours are
    neither removed nor selected: the floor is made of the frames as read); on any other mask (auto's
    strict choice, or a threshold the user gave) it sets ``faint_check`` instead: frames whose mask
    misses a faint tail are flagged. "floor" traces always (an InputError when the video is too
    short). The floor, the temporal background of the whole recording, is written to
    ``outdir``/FLOOR_FILE."""
    wanted = params.faint_ends
    if wanted == "off":
        return params, notes
    if wanted not in ("auto", "floor"):  # the user's image of the empty floor: checked before any work
        frames = open_frames(source, params.roi, None, params.channel)
        check_floor_image(wanted, frames.shape)
        return params, notes
    chosen = notes.get("segmentation", {}).get("chosen")
    # one end-to-end curve, on frames as the floor is made of (not with colours removed or selected)
    one_curve = params.arms == 1 and params.resolved_mode() == "end" and params.remove_colour is None \
        and params.colour_range is None
    # every threshold but the sensitive candidate auto chose (whose tail is traced) is checked
    check = wanted == "auto" and one_curve and chosen != "adaptive" and params.background == "none" \
        and params.masks is None
    if wanted == "auto" and not check and (chosen != "adaptive" or not one_curve):
        return replace(params, faint_ends="off"), notes
    tick = time.perf_counter()
    try:
        floor = np.clip(recording_floor(source, params).raw, 0, 255).astype(np.uint8)
    except InputError as error:  # too short a video
        if wanted == "floor":
            raise InputError(f"faint_ends: floor: {error}; or give an image of the empty floor") from None
        return replace(params, faint_ends="off"), notes
    path = Path(outdir) / FLOOR_FILE
    path.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(path), floor):
        raise InputError(f"cannot write {path}")
    seconds = round(time.perf_counter() - tick, 3)
    log.info("faint ends: %s the floor seen through the animals (%s), %.2f s", "checked against" if check else
             "traced against", path, seconds)
    if check:
        return replace(params, faint_ends="off", faint_check=str(path.resolve())), \
            {**notes, "faint_check_seconds": seconds}
    return replace(params, faint_ends=str(path.resolve())), \
        {**notes, "faint_ends_requested": wanted, "faint_ends_seconds": seconds}


def check_floor_image(path, shape) -> None:
    """An InputError unless ``path`` is a readable image of the frames' ``shape`` (H, W)."""
    floor = read_floor(str(path))
    if floor.shape != tuple(shape[:2]):
        raise InputError(f"the floor image {path} is {floor.shape[1]}x{floor.shape[0]} px but the frames (after "
                         f"the ROI) are {shape[1]}x{shape[0]}; crop it the same way")


def recording_floor(source, params) -> TemporalBackground:
    """The unblurred temporal background of the whole recording ``source`` for ``params``' roi, channel
    and polarity (its :meth:`~TemporalBackground.for_presmooth` blurs it as a run does): made once
    for the runs of one recording in a process (excerpts, reference frames, the cases of a workflow
    job) and for the steps of one run (the animals' count, the faint ends). An InputError for a video
    of fewer than MIN_FRAMES frames that decode."""
    return _floor(str(source), _modified(source), tuple(params.roi or ()) or None, params.channel, params.polarity)


@lru_cache(maxsize=2)
def _floor(source: str, modified: float, roi, channel: str, polarity: str) -> TemporalBackground:
    """:func:`recording_floor` of ``source`` as last ``modified`` (never changed by its users)."""
    return temporal_background(SkeletonParams(roi=roi, channel=channel, polarity=polarity), source)


def _modified(source) -> float:
    try:
        return Path(source).stat().st_mtime
    except OSError:
        return 0.0
