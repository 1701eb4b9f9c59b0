"""Several animals over a long video in chunks of frames tracked in worker processes, stitched by
animal identity across every seam (issue 28, "Scale").

Every chunk gets the arena, the count, the resolved parameters and the background object the main
process made once; each tracks its frames with an :class:`sss.track.animals.AnimalTracker` of its own,
which numbers the animals afresh on its first frame. Each chunk after the first starts
:data:`sss.run.parallel.OVERLAP` frames early: on those frames its animals are matched to the animals
already stitched by their curves (a permutation of the animals and, per animal, its arms' mapping or
its head-tail flip, as the one-body run matches arms), relabelled and appended. An animal not ok in
both chunks on any shared frame (touching another, or missing, there) is matched by where it was
last ok before the seam and is first ok after it. A chunk whose first frame holds animals that touch
is not used from the seam on: a fresh tracker takes two animals in contact for one body. The rest
is the one-body run's machinery (:mod:`sss.run.workers`): a chunk that cannot be used is tracked on
in the main process (from at least OVERLAP frames before the last frame stitched, on a frame where
no animals touch, and matched the same way), when even that fails the video runs in one process,
and a stopped run keeps every frame computed, ``complete: false``.

Memory: the main process holds each frame's small records once (a chunk's are let go of as they are
stitched, about 63 bytes a frame, animal and arm: some 190 MB for 30 animals over 100,000 frames);
the curves stay on disk until the npz is written in pieces.
"""
from __future__ import annotations

import bisect
import shutil
import time
from functools import partial
from pathlib import Path

import cv2
import numpy as np

from ..errors import InputError
from ..io.animal_output import AnimalWriter, open_animal_raw
from ..io.video import open_frames
from ..track.animals import TOUCH, AnimalTracker
from ..track.contact import boxes_overlap
from ..track.result import flagged_result
from . import parallel
from .parallel import all_ok, arm_match, relabel
from .sequential import frame_channel, one_opencv_thread, prefetch
from .workers import chunk_hooks, claim_work_dir, run_chunks, stitch_and_close

_IDENTITY_ARMS = (None, False)  # one animal's (arm permutation, flipped)


def stream_animals(frames, tracker, writer, axis=True, progress=False, preview=None, counter=None,
                   should_stop=None):
    """Track every frame of ``frames`` (a :class:`sss.io.video.FrameSource`) with ``tracker`` into
    ``writer`` (the one body's SkeletonWriter when not ``axis``); the first frame's picture goes to
    ``preview`` (a path, or None). Returns (the first frame that decoded or None, whether every frame
    was tracked: False when ``should_stop()`` said stop)."""
    from tqdm import tqdm

    p, count, first, done = tracker.p, len(tracker.animals), None, 0
    bar = tqdm(frames.with_damaged(), total=len(frames), unit="frame", mininterval=1.0, desc="animals",
               disable=not progress or len(frames) < 200)
    for index, gray in prefetch(bar):
        if should_stop is not None and should_stop():
            return first, False
        tick = time.perf_counter()
        if gray is None:
            results = [flagged_result(p.arms, p.n_points, ["decode_failed"]) for _ in range(count)]
        else:
            results = tracker(gray, index)
        ms = 1e3 * (time.perf_counter() - tick)
        for r in results:
            r.ms = ms
        writer.add(index, results if axis else results[0])
        if first is None and gray is not None:
            first = gray
            if preview is not None:
                from ..plots.animals import save_animals_preview
                save_animals_preview(preview, gray, tracker.arena, results)
        done += 1
        if counter is not None and done % 25 == 0:
            with counter.get_lock():
                counter.value += 25
    return first, True


def track_animal_range(source, params, arena, count, background, start, stop, outdir, preview=False,
                       counter=None, should_stop=None) -> dict:
    """Frames [start, stop) of ``source`` tracked by a fresh AnimalTracker into ``outdir`` (frames.csv
    and the raw curves, no npz); the summary as :func:`sss.run.sequential.track_range` returns it:
    ``records`` (one :class:`sss.io.output.Records` per animal), ``raw``, ``complete``, ``error`` (the
    exception that stopped it), and the ``polarity`` the tracker used."""
    frames = open_frames(source, params.roi, (start, stop), frame_channel(params))
    tracker = AnimalTracker(params, arena, count, background)
    writer = AnimalWriter(outdir, len(tracker.animals), params.arms, params.n_points)
    first, complete, error = None, False, None
    threads = one_opencv_thread()
    try:
        first, complete = stream_animals(frames, tracker, writer, preview=Path(outdir) / "preview.png"
                                         if preview else None, counter=counter, should_stop=should_stop)
    except BaseException as exc:
        error = exc
    finally:
        cv2.setNumThreads(threads)
        writer.close_files()
    if first is None and complete:
        complete, error = False, InputError(f"no frame of {source} could be read in the range {start}:{stop}")
    return {"records": writer.records, "raw": writer.raw_path, "complete": complete, "error": error,
            "polarity": tracker.polarity}


def _animal_chunk(source, params, arena, count, background, start, stop, outdir, first):
    """One chunk of a several-animal run, in its own process."""
    counter, should_stop = chunk_hooks()
    return track_animal_range(source, params, arena, count, background, start, stop, outdir, preview=first,
                              counter=counter, should_stop=should_stop)


def track_animals_parallel(source, params, arena, count, background, ranges, outdir, progress, preview, fps,
                           used_of, sequential) -> Path:
    """Track the chunks ``ranges`` [(start, stop), ...] of ``count`` animals in parallel; write
    skeleton.npz with an animal axis and return its path.

    ``used_of(polarity, complete)``: the written params, as the one-process run writes them (plus
    ``workers``, ``frames`` and ``retracked_chunks`` here); ``sequential()``: the one-process run, for
    a video whose chunks cannot be stitched. A stopped run (KeyboardInterrupt) or a failed one writes
    every frame computed with ``complete: false``, then raises.
    """
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    work, lock = claim_work_dir(outdir)
    overlap, first, total = parallel.OVERLAP, ranges[0][0], ranges[-1][1] - ranges[0][0]
    try:
        jobs = [(start if k == 0 else start - overlap, stop) for k, (start, stop) in enumerate(ranges)]
        task = partial(_animal_chunk, source, params, arena, count, background)
        chunks, interrupt = run_chunks(task, jobs, work, progress, total, desc="animals")
        if preview and (work / "chunk0" / "preview.png").exists():
            shutil.move(work / "chunk0" / "preview.png", outdir / "preview.png")
        writer = AnimalWriter(outdir, count, params.arms, params.n_points)
        identity = (list(range(count)), [_IDENTITY_ARMS] * count)
        mode = params.resolved_mode()

        def retrack(k, stop):
            """Chunk k tracked on in this process, from a frame at least OVERLAP frames before the last
            one stitched on which no animals touch (a fresh tracker's start is then safe)."""
            since = _clean_before(writer.records, len(writer) - overlap) if len(writer) else first
            if since is None:
                return None
            retry = track_animal_range(source, params, arena, count, background, since, stop, work / f"retry{k}")
            mapping = match_animals(writer.records, retry["records"], mode, cold_start=False) if len(writer) \
                else identity
            if mapping is not None:
                return retry, mapping
            if isinstance(retry["error"], KeyboardInterrupt):  # stopped before it could be matched
                return {**retry, "records": ()}, identity
            return None

        used = {**used_of(chunks[0].get("polarity", params.polarity), False),
                "frames": [first, ranges[-1][1]], "workers": len(ranges)}
        return stitch_and_close(
            chunks, ranges, writer, lambda chunk: match_animals(writer.records, chunk["records"], mode),
            partial(_append, writer), retrack, identity, interrupt, fps, used, writer.records[0], sequential)
    finally:
        lock.close()
        shutil.rmtree(work, ignore_errors=True)


def _append(writer, chunk, mapping, unmatched: bool = False) -> None:
    """Write the frames of ``chunk`` after the last frame of ``writer``, its animals put in the order
    and their arms relabelled by ``mapping`` (see :func:`match_animals`); the chunk's records are
    let go of once written (the main process holds each frame once)."""
    records = chunk["records"]
    n = min((len(r) for r in records), default=0)
    if not n:
        return
    order, arms = mapping
    curves = open_animal_raw(chunk["raw"], writer.animals, writer.arms, writer.n_points, n)
    last, index = writer.last, records[0].index
    for f in range(n):
        if index[f] > last:
            writer.add(index[f], [relabel(records[j][f], curves[f, j], arm, unmatched) for j, arm in zip(order, arms)])
    chunk["records"] = ()


def match_animals(written, records, mode: str, tolerance: float = 3.0, cold_start: bool = True):
    """(order, arm mappings) putting the animals of a chunk's ``records`` (one Records per animal) in
    the order of those ``written`` so far (already relabelled): written animal i is the chunk's animal
    ``order[i]``, its arms mapped by ``arm mappings[i]`` ((arm permutation, flipped), as
    :func:`sss.run.parallel.arm_match` gives them).

    Two animals are the same when their curves agree within ``tolerance`` px on the frames both
    chunks hold (the median frame's cost); the animals left over (not ok on those frames) are paired
    by where each was last ok before the seam and is first ok after it. None when no animal could be
    matched by its curves (no frame shared, or none ok in both), or, for a chunk's ``cold_start``,
    when written animals touch on its first frame: a fresh tracker takes two animals in contact for
    one body (it cannot know how many the blob holds), so it is tracked on from before the contact.
    """
    from scipy.optimize import linear_sum_assignment

    count, overlap = len(written), parallel.OVERLAP
    if not count or not len(written[0]) or not min((len(r) for r in records), default=0):
        return None
    since = bisect.bisect_left(written[0].index, records[0].index[0])  # the first frame both hold
    if cold_start and since < len(written[0]) and _in_contact(written, since):
        return None
    before = [{r[0]: r for r in w[since:since + 3 * overlap] if all_ok(r)} for w in written]
    after = [[r for r in rec[:overlap] if all_ok(r)] for rec in records]
    cost, maps = np.full((count, count), np.inf), {}
    for i in range(count):
        for j in range(len(after)):
            pairs = sorted((arm_match(before[i][r[0]], r, mode) for r in after[j] if r[0] in before[i]),
                           key=lambda pair: pair[0])
            if pairs:
                cost[i, j], maps[i, j] = pairs[len(pairs) // 2]
    close = np.isfinite(cost) & (cost <= tolerance)
    if not close.any():  # no frame shared, or none the chunks agree on: the seam cannot be trusted
        return None
    rows, cols = linear_sum_assignment(np.where(close, cost, 1e6))
    order, arms = [None] * count, [_IDENTITY_ARMS] * count
    for i, j in zip(rows, cols):
        if close[i, j]:
            order[i], arms[i] = int(j), maps[i, j]
    left = [i for i in range(count) if order[i] is None]
    free = [j for j in range(count) if j not in order]
    for i, j in _by_position(written, records, left, free):
        order[i] = j
    return order, arms


def _clean_before(written, position):
    """The frame index of the last written frame at or before ``position`` (at least the first) on
    which no animals are in contact; None when there is none."""
    for k in range(min(max(position, 0), len(written[0]) - 1), -1, -1):
        if not _in_contact(written, k):
            return written[0].index[k]
    return None


def _in_contact(written, k) -> bool:
    """On the ``k``-th written frame some animal is flagged touching another, or two animals' ends lie
    within a body width of each other's (their boxes grown by it overlap): a contact tracked through
    (:mod:`sss.track.contact`) is ok, and a fresh tracker there would take the two for one body."""
    if any(TOUCH in reasons for w in written for reasons in w.reasons[k]):
        return True
    boxes = []
    for w in written:
        _, basal, tips, _, lengths, area, _ = w[k]
        ends = np.vstack((basal[None], tips))
        if np.isfinite(ends).all() and np.nanmax(lengths) > 0:
            width = area / np.nanmax(lengths)
            boxes.append((*(ends.min(axis=0) - width), *(ends.max(axis=0) + width)))
    return any(boxes_overlap(a, b) for i, a in enumerate(boxes) for b in boxes[i + 1:])


def _by_position(written, records, left, free):
    """(written animal, chunk animal) pairs of the animals ``left`` and ``free`` by the distance from
    where each written one was last ok to where each chunk one is first ok (animals never ok: any)."""
    from scipy.optimize import linear_sum_assignment

    if not left:
        return []
    was = [_centre(written[i], reversed(range(len(written[i])))) for i in left]
    now = [_centre(records[j], range(len(records[j]))) for j in free]
    distance = np.array([[np.hypot(*(a - b)) if a is not None and b is not None else 1e6 for b in now]
                         for a in was]).reshape(len(left), len(free))
    rows, cols = linear_sum_assignment(distance)
    return [(left[r], free[c]) for r, c in zip(rows, cols)]


def _centre(records, positions):
    """The middle of basal point and first tip on the first of ``positions`` of ``records`` where every
    arm is ok; None when there is none."""
    for k in positions:
        if not any(records.reasons[k]):
            _, basal, tips, *_ = records[k]
            return (basal + tips[0]) / 2
    return None
