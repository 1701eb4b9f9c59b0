"""The multi-animal driver: the arena found once, the animals counted (``animals: auto``), then the
frames streamed through one :class:`sss.track.animals.AnimalTracker`, each frame's records written as
they come (frames.csv with an ``animal`` column, skeleton.npz with an animal axis; docs/formats.md).

It runs in one process (the animals of a frame are tracked one after another); a stopped run keeps
what was computed, as the sequential driver does.
"""
from __future__ import annotations

import time
from dataclasses import asdict, replace
from pathlib import Path

from ..errors import InputError
from ..io.animal_output import AnimalWriter
from ..io.output import SkeletonWriter
from ..io.video import open_frames
from ..track.animals import AnimalTracker
from ..track.count import count_animals
from ..track.result import flagged_result
from .arena import arena_summary, find_run_arena, within_arena
from .choice import recording_sample, resolve
from .sequential import frame_channel, prefetch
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
    chosen, _, floor = resolve(source, replace(params, background="temporal"), floor, sample)
    counted = animals_counted(sample, chosen, floor)
    return counted if counted["certain"] else None


def track_animals(source, params, outdir, background=None, progress=True, preview=True, counted=None) -> Path:
    """Track the animals of ``source`` into ``outdir``; returns the skeleton.npz path.

    ``points`` has an animal axis ([frames, animals, arms, N, 2]) unless ``params.animals`` is 1 (the
    arena alone: the single body's format). ``counted``: the record of :func:`animals_counted` when the
    driver counted them (``animals: auto``)."""
    from tqdm import tqdm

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
    writer = AnimalWriter(outdir, count, params.arms, params.n_points) if axis else \
        SkeletonWriter(outdir, params.arms, params.n_points)
    first, complete = None, False
    try:
        bar = tqdm(frames.with_damaged(), total=len(frames), unit="frame", mininterval=1.0, desc="animals",
                   disable=not progress or len(frames) < 200)
        for index, gray in prefetch(bar):
            tick = time.perf_counter()
            if gray is None:
                results = [flagged_result(params.arms, params.n_points, ["decode_failed"]) for _ in range(count)]
            else:
                results = tracker(gray, index)
            ms = 1e3 * (time.perf_counter() - tick)
            for r in results:
                r.ms = ms
            writer.add(index, results if axis else results[0])
            if first is None and gray is not None:
                first = gray
                if preview:
                    from ..plots.animals import save_animals_preview
                    save_animals_preview(Path(outdir) / "preview.png", gray, arena, results)
        complete = True
    finally:
        used = asdict(params)
        used.update(animals=count, animals_asked="auto" if counted is not None else params.animals,
                    **({"animals_counted": counted} if counted is not None else {}), arena_found=arena_summary(arena),
                    basal_mode=params.resolved_mode(), polarity=tracker.polarity, source=str(source),
                    complete=complete and not frames.cut_short(), **frames.report(), **notes)
        path = writer.close(frames.fps, used)
    if first is None:
        raise InputError(f"no frame of {source} could be read")
    return path
