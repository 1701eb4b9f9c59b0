"""Skeletonize a video: the one entry point, which runs the sequential driver or, for a long video
and several workers, the parallel one."""
from __future__ import annotations

import logging
import time
from pathlib import Path

from ..io.tracks import read_track
from ..io.video import open_frames
from ..params import SkeletonParams
from ..segment.choose import DECISION_FRAMES, DECISION_STEP, DECISION_WINDOW, choose, frame_evidence
from .parallel import chunk_ranges, remove_stale_chunks, track_parallel
from .sequential import background_model, frame_channel, track_range

log = logging.getLogger("sss")


def skeletonize_video(source, outdir, params: SkeletonParams | None = None, progress: bool = True,
                      preview: bool = True, workers: int = 1) -> Path:
    """Skeletonize every frame of ``source`` (video, image folder, TIFF, image) into ``outdir``.

    Writes skeleton.npz, frames.csv and preview.png (docs/formats.md) and returns the npz path.
    If a frame raises an unexpected error, what was computed so far is still written.

    A KeyboardInterrupt (Ctrl-C; ``sss`` turns SIGTERM into one) also ends with skeleton.npz holding
    every frame computed, marked ``complete: false``, and is then raised again.

    With ``workers`` > 1 a long video is cut into that many consecutive chunks tracked in parallel
    processes (the fast-marching solver holds the GIL) and stitched with arm identity and
    orientation kept across every seam (see :mod:`sss.run.parallel`).
    """
    params = params or SkeletonParams()
    frames = open_frames(source, params.roi, params.frames, params.channel)
    if params.resolved_mode() == "track":
        read_track(params.basal_track, params.track_point, params.track_min_confidence)  # fail early
    background = background_model(params, source)
    params, notes = resolve_threshold(source, params, background)
    remove_stale_chunks(outdir)
    if params.several_animals():  # an arena, N bodies and their identities (sss.run.animals; one process)
        from .animals import track_animals
        return track_animals(source, params, outdir, background, progress=progress, preview=preview)
    ranges = chunk_ranges(frames, workers)
    if len(ranges) == 1:
        return track_range(source, params, frames.start, frames.stop, outdir, background,
                           progress=progress, preview=preview, final=True, notes=notes)["path"]
    return track_parallel(source, params, ranges, outdir, background, progress, preview, frames.fps, notes)


def resolve_threshold(source, params: SkeletonParams, background=None) -> tuple[SkeletonParams, dict]:
    """(params with ``threshold: auto`` resolved, notes for the written params) by the rule of
    :mod:`sss.segment.choose`, on the first DECISION_FRAMES frames with a body among every
    DECISION_STEP-th of the first DECISION_WINDOW frames of the range (frames that do not decode are
    skipped). Other thresholds
    are returned as they are, with no notes. The choice is logged and recorded with its evidence
    under ``segmentation`` (and ``threshold_requested: auto``)."""
    if params.threshold != "auto":
        return params, {}
    tick = time.perf_counter()
    frames = open_frames(source, params.roi, params.frames, frame_channel(params))
    evidence = []
    for k, (index, frame) in enumerate(frames.with_damaged()):
        if k >= DECISION_WINDOW or len(evidence) >= DECISION_FRAMES:
            break
        if k % DECISION_STEP or frame is None:
            continue
        if (found := frame_evidence(frame, index, params, background)) is not None:
            evidence.append(found)
    chosen, record = choose(params, evidence)
    record["seconds"] = round(time.perf_counter() - tick, 3)
    log.info("threshold auto: %s (sensitive mask continues the body on %d of %d frames with a body), %.2f s",
             record["chosen"], sum(e.misses_body for e in evidence), len(evidence), record["seconds"])
    return chosen, {"threshold_requested": "auto", "segmentation": record}
