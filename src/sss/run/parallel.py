"""Parallel tracking of a long video: consecutive chunks tracked in worker processes, then stitched
into one run with arm identity and orientation carried across every seam.

Each chunk after the first starts ``OVERLAP`` frames early with the automatic start. On the
overlapping frames its arms are matched to the frames already stitched, which are relabelled, so
permutations and flips compose along a chain of any length. A chunk that cannot be used from some
frame on (it could not start, failed, lost its process, or does not match) is tracked again in the
main process from the last good frame stitched before it; when even that cannot start, the whole
video runs sequentially.

Stopping part-way: Ctrl-C, or SIGTERM (which ``sss`` turns into Ctrl-C), in the main process
asks every worker to stop at its next frame; every frame computed is stitched and written with
``complete: false``. Workers ignore SIGINT (the main process decides), check their parent's pid
before every frame, and on Linux are killed by the kernel when the parent dies (PR_SET_PDEATHSIG),
even while blocked (:mod:`sss.run.workers`, shared with the several-animal run). A run killed
outright leaves its ``chunks-*`` folder, which the next run into the same output directory removes.
"""
from __future__ import annotations

import shutil
from dataclasses import asdict
from functools import partial
from pathlib import Path

import numpy as np

from ..io.output import SkeletonWriter, open_raw
from ..params import SkeletonParams
from ..track import FrameResult
from .sequential import track_range
from .workers import chunk_hooks, claim_work_dir, run_chunks, stitch_and_close

#: frames tracked twice at a chunk boundary, to match the arms of neighbouring chunks
OVERLAP = 12
#: shortest chunk, frames
MIN_CHUNK = 400
#: reason added to the frames of a stopped run that could not be matched to the frames before them
UNMATCHED = "chunk_unmatched"
_IDENTITY = (None, False)  # (arm permutation, flipped)


def chunk_ranges(frames, workers: int):
    """[(start, stop), ...] consecutive ranges; stop of chunk k is the start of chunk k+1."""
    n = len(frames)
    if workers <= 1 or n > 10**9 or n < 2 * MIN_CHUNK:
        return [(frames.start, frames.start + n if n < 10**9 else frames.stop)]
    workers = min(workers, n // MIN_CHUNK)
    edges = [int(e) for e in np.linspace(frames.start, frames.start + n, workers + 1).round()]
    return list(zip(edges[:-1], edges[1:]))


def track_parallel(source, params, ranges, outdir, background, progress, preview, fps, notes=None) -> Path:
    """Track the chunks ``ranges`` [(start, stop), ...] in parallel and write skeleton.npz.

    The npz holds every frame computed, also when the run is stopped (KeyboardInterrupt) or a chunk
    fails; it then says ``complete: false`` and the interrupt or error is raised after writing it.
    ``notes``: what else the written ``params`` record (see :func:`sss.run.sequential.track_range`).
    """
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    work, lock = claim_work_dir(outdir)
    try:
        params, used = _probe_start(source, params, ranges[0][0], work / "probe", background)
        jobs = [(start if k == 0 else start - OVERLAP, stop) for k, (start, stop) in enumerate(ranges)]
        chunks, interrupt = run_chunks(partial(_chunk_worker, source, params, background), jobs, work, progress,
                                       ranges[-1][1] - ranges[0][0])
        if preview and (work / "chunk0" / "preview.png").exists():
            shutil.move(work / "chunk0" / "preview.png", outdir / "preview.png")

        def retrack(k, stop):
            """Chunk k tracked on to ``stop`` from the last good frame written, with no relabelling;
            None if there is none."""
            good = _last_good(writer.records)
            if good is None:
                return None
            record = writer.records[good]
            return track_range(source, SkeletonParams.from_dict({**asdict(params), **_points_of(record)}),
                               record[0], stop, work / f"retry{k}", background, progress=False,
                               preview=False), _IDENTITY

        used.update(frames=[ranges[0][0], ranges[-1][1]], workers=len(ranges), complete=False, **(notes or {}))
        writer = SkeletonWriter(outdir, params.arms, params.n_points)
        return stitch_and_close(
            chunks, ranges, writer, lambda chunk: _identity(writer.records, chunk["records"], params),
            partial(_append, writer), retrack, _IDENTITY, interrupt, fps, used, writer.records,
            lambda: track_range(source, params, ranges[0][0], ranges[-1][1], outdir, background,
                                progress=progress, preview=preview, final=True, notes=notes)["path"])
    finally:
        lock.close()
        shutil.rmtree(work, ignore_errors=True)


def _probe_start(source, params, start, folder, background):
    """Track the first frame alone: it fixes the start points, basal mode and polarity every chunk
    must agree with (and bad start points fail here, before any worker starts).
    Returns (the params with those fixed, the params used as written to the npz)."""
    probe = track_range(source, params, start, start + 1, folder, background, progress=False, preview=False)
    if probe["error"] is not None:
        raise probe["error"]
    used = probe["params"]
    fixed = {k: used[k] for k in ("basal", "tips") if used.get(k) is not None}
    fixed.update(basal_mode=used["basal_mode"], polarity=used["polarity"])
    return SkeletonParams.from_dict({**asdict(params), **fixed}), dict(used)


# -- the workers and the stitching --------------------------------------------------------------

def _chunk_worker(source, params, background, start, stop, outdir, first):
    """One chunk of a parallel run, in its own process. The first chunk keeps the start points;
    the others start afresh (keeping the fixed row or column of the basal point)."""
    if not first:
        keep_basal = params.resolved_mode() in ("fixed-row", "fixed-column")
        params = SkeletonParams.from_dict({**asdict(params), "tips": None,
                                           "basal": params.basal if keep_basal else None})
    counter, should_stop = chunk_hooks()
    return track_range(source, params, start, stop, outdir, background, progress=False,
                       preview=first, counter=counter, should_stop=should_stop)


def _append(writer, chunk, mapping, unmatched: bool = False) -> None:
    """Write the frames of ``chunk`` that come after the last frame of ``writer``, relabelled."""
    records = chunk["records"]
    if not len(records):
        return
    last = writer.records.index[-1] if len(writer.records) else -1
    curves = open_raw(chunk["raw"], writer.arms, writer.n_points, len(records))
    for i, record in enumerate(records):
        if record[0] > last:
            writer.add(record[0], relabel(record, curves[i], mapping, unmatched))


def _last_good(records):
    """Position of the last record with every arm ok, or None."""
    for k in range(len(records) - 1, -1, -1):
        if not any(records.reasons[k]):
            return k
    return None


def _points_of(record):
    """First-frame points (for SkeletonParams) from a record."""
    _, basal, tips, *_ = record
    return {"basal": tuple(map(float, basal)), "tips": [tuple(map(float, t)) for t in tips]}


def _identity(previous, records, params, tolerance: float = 3.0):
    """(arm permutation, flipped) that maps the arms of ``records`` onto those of ``previous`` (the
    records written so far, already relabelled) on the first frame they share ok in both.

    Returns None when no shared frame is ok in both, or the match is worse than ``tolerance`` px.
    """
    before = {r[0]: r for r in previous[-3 * OVERLAP:]}
    for record in records[:OVERLAP]:
        old = before.get(record[0])
        if old is None or not all_ok(old) or not all_ok(record):
            continue
        cost, mapping = arm_match(old, record, params.resolved_mode())
        return None if cost > tolerance else mapping
    return None


def all_ok(record) -> bool:
    """Every arm of the record (a :class:`sss.io.output.Records` item) ok."""
    return all(not w for w in record[3])


def arm_match(old, record, mode: str):
    """(cost px, (arm permutation, flipped)) mapping the arms of ``record`` onto those of ``old``
    (two records of the same frame): in basal mode ``end`` whether the body is flipped end to end
    (cost: the mean distance of its two ends), else the tips' assignment (cost: the worst tip)."""
    cost = np.hypot(*(old[2][:, None] - record[2][None]).transpose(2, 0, 1))
    if cost.shape == (1, 1):  # one arm: nothing to assign (and SciPy's import is not paid for it)
        rows, perm = np.zeros(1, np.intp), np.zeros(1, np.intp)
    else:
        from scipy.optimize import linear_sum_assignment

        rows, perm = linear_sum_assignment(cost)
    if mode == "end":
        straight = np.hypot(*(old[1] - record[1])) + cost[0, 0]
        flipped = np.hypot(*(old[1] - record[2][0])) + np.hypot(*(old[2][0] - record[1]))
        return min(straight, flipped) / 2, (None, flipped < straight)
    return cost[rows, perm].max(), (perm, False)


def relabel(record, curves, mapping, unmatched: bool = False):
    """A FrameResult from a chunk's record and curves [arms, N, 2], its arms permuted / its
    orientation flipped by ``mapping``, flagged :data:`UNMATCHED` when ``unmatched``."""
    index, basal, tips, reasons, lengths, area, ms = record
    perm, flipped = mapping
    curves = np.asarray(curves)
    if perm is not None:
        curves, tips, lengths = curves[perm], tips[perm], lengths[perm]
        reasons = [reasons[a] for a in perm]
    if flipped:
        curves, basal, tips = curves[:, ::-1], tips[0].copy(), basal[None].copy()
    if unmatched:
        reasons = [list(r) + [UNMATCHED] for r in reasons]
    return FrameResult(curves, basal, tips, reasons, lengths, area, ms)
