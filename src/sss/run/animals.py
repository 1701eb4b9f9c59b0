"""The multi-animal driver: the arena found once, the animals counted (``animals: auto``), then the
frames streamed through one :class:`sss.track.animals.AnimalTracker`, each frame's records written as
they come (frames.csv with an ``animal`` column, skeleton.npz with an animal axis; docs/formats.md).

The animals of a frame are tracked one after another; with several workers a long video is cut into
chunks of frames tracked in parallel processes and stitched by animal identity
(:mod:`sss.run.animal_chunks`). A stopped run keeps what was computed, as the sequential driver does.
"""
from __future__ import annotations

from dataclasses import asdict, replace
from pathlib import Path

from ..errors import InputError
from ..io.animal_output import AnimalWriter
from ..io.output import SkeletonWriter
from ..io.video import open_frames
from ..segment.background import OFFSET, LightBackground
from ..segment.segmenter import Segmenter
from ..track.animals import AnimalTracker
from ..track.count import count_animals
from .animal_chunks import stream_animals, track_animals_parallel
from .arena import arena_summary, find_run_arena, within_arena
from .choice import recording_sample, resolve
from .parallel import chunk_ranges
from .sequential import frame_channel
from .temporal import recording_floor, resolve_faint_ends


def animals_counted(sample, params, background=None, arena=None) -> dict:
    """The count of :func:`sss.track.count.count_animals` on ``sample`` ((index, frame) spread over
    the recording) with resolved ``params`` (their include regions: where the bodies may be), or
    inside a found ``arena`` (a plate's wells hold one animal each), as recorded in the written
    params: ``count``, ``certain``, ``per_frame``, ``frames``."""
    frames = [int(i) for i, _ in sample]
    if arena is not None and arena.kind == "wells":
        return {"count": len(arena.regions), "certain": True, "per_frame": [], "frames": frames}
    inside = params if arena is None else within_arena(params, arena)
    count, certain, counts = count_animals([frame for _, frame in sample], inside, background)
    return {"count": count, "certain": certain, "per_frame": counts, "frames": frames}


def counted_on_floor(source, params, sample) -> dict | None:
    """The count record of :func:`animals_counted` on the floor seen through the animals
    (:class:`sss.segment.background.TemporalBackground`), for ``params`` (the arena resolved, the
    threshold not) whose frames' own count is not certain; None where no floor can be made (too few
    frames) or the count on it is not certain either.

    Static structure of the scene at the animals' contrast (chambers drawn on the background,
    scratches, a wall's shading) is segmented with them on every frame, in pieces that the frame's
    levels join or part, so their count changes from frame to frame; whatever stays where it is for
    nine tenths of the recording is floor there, the animals that move are not. The run does not
    track on it by itself (on the larvae in chambers the gel's dark edge still joins the larvae that
    dig into it, and ok curves follow it): the count is the user's hint."""
    if params.background != "none":
        return None
    try:
        floor = recording_floor(source, params).for_presmooth(params.presmooth)
    except InputError:  # too short a video for a floor
        return None
    return _certain_count(source, replace(params, background="temporal"), floor, sample)


def counted_on_light(source, params, sample) -> dict | None:
    """The count record of :func:`animals_counted` on the frames less their light
    (:class:`sss.segment.background.LightBackground` of the ``sample``'s frames), for ``params`` (the
    arena resolved, the threshold not, no background), when it is certain; else None.

    A lamp to one side or vignetting widens the grey levels of a frame until the animals on its dim
    side (or all of them) no longer stand out of them, and the frames' own count is then too low or
    changes from frame to frame; on the frames less their smooth light every animal stands out of
    the camera's noise, moving or resting."""
    if params.background != "none":
        return None
    unblurred = Segmenter(replace(params, presmooth=0.0))
    light = LightBackground([unblurred.grey(frame)[0] for _, frame in sample], params.presmooth, OFFSET)
    return _certain_count(source, replace(params, background="light"), light, sample)


def _certain_count(source, params, background, sample) -> dict | None:
    """The count record on ``sample`` with ``background`` (``params`` naming it), its threshold
    decided there, when the count is certain; else None."""
    chosen, _, background = resolve(source, params, background, sample)
    counted = animals_counted(sample, chosen, background)
    return counted if counted["certain"] else None


def track_animals(source, params, outdir, background=None, progress=True, preview=True, counted=None,
                  workers=1) -> Path:
    """Track the animals of ``source`` into ``outdir``; returns the skeleton.npz path.

    ``points`` has an animal axis ([frames, animals, arms, N, 2]) unless ``params.animals`` is 1 (the
    arena alone: the single body's format). ``counted``: the record of :func:`animals_counted` when the
    driver counted them (``animals: auto``). With ``workers`` > 1 a long video (at least twice
    :data:`sss.run.parallel.MIN_CHUNK` frames) is tracked in that many chunks in parallel processes
    and stitched by animal identity (:mod:`sss.run.animal_chunks`); the arena, count, parameters and
    background are decided here once, for every chunk."""
    frames = open_frames(source, params.roi, params.frames, frame_channel(params))
    arena = find_run_arena(params, source, frames)
    # threshold auto: decided on the bodies inside the arena (its rim and the dark outside are no body)
    chosen, notes, background = resolve(source, within_arena(params, arena), background)
    params, notes = resolve_faint_ends(source, replace(chosen, include=params.include), notes, outdir)
    if params.animals == "auto" and counted is None:  # arena: find
        counted = animals_counted(recording_sample(source, params), params, background, arena)
    count = counted["count"] if params.animals == "auto" else params.animals
    tracker = AnimalTracker(params, arena, count, background)
    count = len(tracker.animals)
    axis = params.animals != 1

    def used_of(polarity, complete):
        """The params written: those used, the count and the arena, what the run did."""
        used = asdict(params)
        used.update(animals=count, animals_asked="auto" if counted is not None else params.animals,
                    **({"animals_counted": counted} if counted is not None else {}), arena_found=arena_summary(arena),
                    basal_mode=params.resolved_mode(), polarity=polarity, source=str(source),
                    complete=complete and not frames.cut_short(), **frames.report(), **notes)
        return used

    def in_one_process():
        return _track_in_one_process(source, frames, tracker, outdir, axis, progress, preview, used_of)

    ranges = chunk_ranges(frames, workers) if axis else [(frames.start, frames.stop)]
    if len(ranges) == 1:
        return in_one_process()
    return track_animals_parallel(source, params, arena, count, background, ranges, outdir, progress, preview,
                                  frames.fps, used_of, in_one_process)


def _track_in_one_process(source, frames, tracker, outdir, axis, progress, preview, used_of) -> Path:
    """Every frame through ``tracker`` in this process, written as it comes (also when the run stops)."""
    p, count = tracker.p, len(tracker.animals)
    writer = AnimalWriter(outdir, count, p.arms, p.n_points) if axis else SkeletonWriter(outdir, p.arms, p.n_points)
    first, complete = None, False
    try:
        first, complete = stream_animals(frames, tracker, writer, axis, progress,
                                         Path(outdir) / "preview.png" if preview else None)
    finally:
        path = writer.close(frames.fps, used_of(tracker.polarity, complete))
    if first is None:
        raise InputError(f"no frame of {source} could be read")
    return path
