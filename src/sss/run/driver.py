"""Skeletonize a video: the one entry point, which runs the sequential driver or, for a long video
and several workers, the parallel one."""
from __future__ import annotations

import logging
from dataclasses import replace
from pathlib import Path

from ..io import prefetch
from ..io.tracks import read_track
from ..io.video import open_frames
from ..params import SkeletonParams
from ..segment.choose import chooses
from .arena import resolve_arena
from .choice import recording_sample, resolve, resolve_channel
from .parallel import chunk_ranges, track_parallel
from .sequential import background_model, track_range
from .survey import survey_body, surveys
from .temporal import resolve_faint_ends
from .warm import warm_compiled
from .workers import remove_stale_chunks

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
    orientation kept across every seam (see :mod:`sss.run.parallel`); several animals so too, stitched
    by animal identity (:mod:`sss.run.animal_chunks`).
    """
    params = params or SkeletonParams()
    frames = open_frames(source, params.roi, params.frames, params.channel)
    if params.resolved_mode() == "track":
        read_track(params.basal_track, params.track_point, params.track_min_confidence)  # fail early
    params, channel, colour_sample = resolve_channel(source, params)
    background = background_model(params, source)
    remove_stale_chunks(outdir)
    if params.animals == "auto" and params.one_body_given():
        params = replace(params, animals=1)
    if params.several_animals():  # an arena, N bodies and their identities (sss.run.animals)
        from .animals import track_animals
        return track_animals(source, params, outdir, background, progress=progress, preview=preview,
                             workers=workers)
    asked, model = params, background  # as asked, and the background model before the threshold blurs it
    reads_sample = chooses(params) or surveys(params) or (params.arena == "auto" and not params.include) \
        or params.animals == "auto"
    if reads_sample and not prefetch.reading(source, params.roi):  # (``sss skeletonize`` started it already)
        prefetch.start(source, params)
    if reads_sample:  # the compiled functions loaded while the sample is decoded in another thread
        warm_compiled()
    sample = recording_sample(source, params, colour_sample) if reads_sample else None
    params, arena = resolve_arena(replace(params, animals=1), sample)
    in_arena = params
    params, notes, background = resolve(source, params, background, sample)
    if asked.animals == "auto" and sample:  # several animals when their count is certain, else one body
        from .animals import animals_counted, counted_on_floor, counted_on_light, track_animals
        counted = animals_counted(sample, params, background)
        if counted["certain"] and counted["count"] > 1:
            log.info("animals auto: %d, counted on %d frames spread over the recording", counted["count"],
                     len(sample))
            prefetch.wait()  # done reading before any worker forks; its floor frames kept for the animals' floor
            try:
                return track_animals(source, replace(asked, animals=counted["count"]), outdir, model,
                                     progress=progress, preview=preview, counted=counted, workers=workers)
            finally:
                prefetch.forget()
        per_frame = counted["per_frame"]
        if asked.background == "none" and (len(set(per_frame)) > 1 or max(per_frame, default=0) == 0):
            # the frames' count changes from frame to frame, or finds none: uneven light may hide animals
            on_light = counted_on_light(source, in_arena, sample)
            if on_light is not None and light_counts_more(counted, on_light):
                log.warning(light_line(per_frame, on_light))
                prefetch.forget()
                return skeletonize_video(source, outdir, replace(asked, background="light"), progress, preview,
                                         workers)
        if max(per_frame, default=0) > 1:
            on_floor = counted_on_floor(source, in_arena, sample)
            log.warning(uncertain_count_line(per_frame, on_floor))
            counted = {**counted, "on_floor": on_floor}
        arena = {**arena, "animals_requested": "auto", "animals_counted": counted}
    notes = {**channel, **arena, **notes}
    params, notes = resolve_faint_ends(source, params, notes, outdir)
    params, survey = survey_body(source, params, background, sample)
    prefetch.forget()  # the frames read ahead for the start's samples
    notes = {**notes, **survey}
    ranges = chunk_ranges(frames, workers)
    if len(ranges) == 1:
        return track_range(source, params, frames.start, frames.stop, outdir, background,
                           progress=progress, preview=preview, final=True, notes=notes)["path"]
    return track_parallel(source, params, ranges, outdir, background, progress, preview, frames.fps, notes)


def light_line(per_frame, on_light) -> str:
    """The one line of a run whose frames less their light (``on_light``: that count's record) are
    counted where the frames themselves (``per_frame``: the counts on the sample frames) were not."""
    return (f"animals auto: {_bodies_on(per_frame)}; {on_light['count']} on three quarters of them or more less their "
            "uneven light: tracked so (background: light)")


def light_counts_more(counted, on_light) -> bool:
    """Whether the certain count on the frames less their light (record ``on_light``) finds what the
    frames' own count (record ``counted``) misses: a body where the frames show none, or several
    animals where the frames' count is lower or not certain. A recording whose frames show its one
    body is tracked on them as before (a faint tail, a blur, an empty opening change the frames'
    count from frame to frame, not the light)."""
    if max(counted["per_frame"], default=0) == 0:
        return True
    return on_light["count"] > 1 and (not counted["certain"] or on_light["count"] > counted["count"])


def uncertain_count_line(per_frame, on_floor) -> str:
    """The one line of a run whose animals' count is not certain (``per_frame``: the counts on the
    sample frames; ``on_floor``: the certain count record on the floor seen through them, or None)."""
    line = f"animals auto: {_bodies_on(per_frame)}, not the same on three quarters of them"
    if on_floor is None:
        return line + ": tracked as one body (give --animals N for several)"
    line += f"; {on_floor['count']} on the floor seen through them: tracked as one body"
    return line + (f" (give --animals {on_floor['count']} --background temporal for several)"
                   if on_floor["count"] > 1 else "")


def _bodies_on(per_frame) -> str:
    """"2-5 bodies on the 16 frames spread over the recording" (one number when they are all alike)."""
    low, high = min(per_frame), max(per_frame)
    return f"{low if low == high else f'{low}-{high}'} bodies on the {len(per_frame)} frames spread over the recording"
