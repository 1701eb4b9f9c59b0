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
even while blocked. A run killed outright leaves its ``chunks-*`` folder, which the next run into the
same output directory removes.
"""
from __future__ import annotations

import os
import shutil
import signal
import sys
import tempfile
from dataclasses import asdict
from pathlib import Path

import numpy as np

from ..io.output import SkeletonWriter, open_raw
from ..params import SkeletonParams
from ..track import FrameResult
from .sequential import track_range

try:
    import fcntl
except ImportError:  # not POSIX: stale chunk folders are left alone
    fcntl = None

#: frames tracked twice at a chunk boundary, to match the arms of neighbouring chunks
OVERLAP = 12
#: shortest chunk, frames
MIN_CHUNK = 400
#: reason added to the frames of a stopped run that could not be matched to the frames before them
UNMATCHED = "chunk_unmatched"
_LOCK = ".lock"  # held (flock) by a live run in its chunks-* folder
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
    work, lock = _claim_work_dir(outdir)
    try:
        params, used = _probe_start(source, params, ranges[0][0], work / "probe", background)
        jobs = [(start if k == 0 else start - OVERLAP, stop) for k, (start, stop) in enumerate(ranges)]
        chunks, interrupt = _run_chunks(source, params, jobs, work, background, progress,
                                        ranges[-1][1] - ranges[0][0])
        if preview and (work / "chunk0" / "preview.png").exists():
            shutil.move(work / "chunk0" / "preview.png", outdir / "preview.png")

        def retrack(k, stop, records):
            """Chunk k tracked on to ``stop`` from the last good frame of ``records``; None if there is none."""
            good = _last_good(records)
            if good is None:
                return None
            record = records[good]
            return track_range(source, SkeletonParams.from_dict({**asdict(params), **_points_of(record)}),
                               record[0], stop, work / f"retry{k}", background, progress=False, preview=False)

        used.update(frames=[ranges[0][0], ranges[-1][1]], workers=len(ranges), complete=False, **(notes or {}))
        writer = SkeletonWriter(outdir, params.arms, params.n_points)
        try:
            complete, error, retracked = _stitch(chunks, ranges, writer, params, retrack,
                                                 stopping=interrupt is not None)
        except _Sequential:
            writer.close_files()
            return track_range(source, params, ranges[0][0], ranges[-1][1], outdir, background,
                               progress=progress, preview=preview, final=True, notes=notes)["path"]
        except BaseException:  # e.g. a second Ctrl-C: keep what is stitched
            writer.close(fps, used)
            raise
        whole = complete and len(writer.records) == ranges[-1][1] - ranges[0][0]  # e.g. not a cut file
        path = writer.close(fps, {**used, **_frame_report(writer.records), "complete": whole,
                                  "retracked_chunks": retracked})
        if interrupt is not None or error is not None:
            raise interrupt or error
        return path
    finally:
        lock.close()
        shutil.rmtree(work, ignore_errors=True)


def _frame_report(records) -> dict:
    """frames_decoded and frames_damaged (decode_failed rows) of the frames stitched."""
    damaged = sum("decode_failed" in reasons[0] for reasons in records.reasons)
    return {"frames_decoded": len(records) - damaged, "frames_damaged": damaged}


def remove_stale_chunks(outdir) -> None:
    """Delete the ``chunks-*`` folders in ``outdir`` that no live run holds (left by a killed run)."""
    if fcntl is None:
        return
    for folder in Path(outdir).glob("chunks-*"):
        try:
            with open(folder / _LOCK, "a") as f:  # a folder with no lock file yet is stale too
                fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:  # held by a live run (or not a folder)
            continue
        shutil.rmtree(folder, ignore_errors=True)


def _claim_work_dir(outdir: Path):
    """A new chunks-* folder in ``outdir`` and its lock file, held while this run and its workers live."""
    work = Path(tempfile.mkdtemp(prefix="chunks-", dir=outdir))
    lock = open(work / _LOCK, "w")
    if fcntl is not None:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
    return work, lock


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


# -- the workers --------------------------------------------------------------------------------

_COUNTER = None  # frames done, shared by the chunk workers of a parallel run (for the progress bar)
_STOP = None  # set by the main process: every worker stops at its next frame
_PARENT = None  # pid of the main process


def _run_chunks(source, params, jobs, work, background, progress, total):
    """Track every job (start, stop) in its own process.

    Returns (summaries, interrupt): one summary per job as :func:`sss.run.sequential.track_range`
    returns it (with what was computed when it stopped or failed; no records when its process was
    lost), and the KeyboardInterrupt that stopped the run, or None.
    """
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, wait

    # fork where the platform has it: the workers start at once, with the library already loaded
    context = mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")
    counter, stop = context.Value("i", 0), context.Event()
    interrupt = None
    with ProcessPoolExecutor(len(jobs), mp_context=context, initializer=_init_worker,
                             initargs=(counter, stop, os.getpid())) as pool:
        futures = []
        try:
            futures += [pool.submit(_chunk_worker, source, params, a, b, work / f"chunk{k}", background, k == 0)
                        for k, (a, b) in enumerate(jobs)]
            _show_progress(futures, counter, total, progress)
        except KeyboardInterrupt as exc:
            interrupt = exc
            stop.set()
            wait(futures)
    return [_summary_of(f) for f in futures], interrupt


def _show_progress(futures, counter, total, progress) -> None:
    from concurrent.futures import wait

    from tqdm import tqdm

    with tqdm(total=total, unit="frame", desc="skeletonize", disable=not progress, mininterval=1.0) as bar:
        while wait(futures, timeout=0.5).not_done:
            bar.n = min(counter.value, total)
            bar.refresh()


def _summary_of(future) -> dict:
    try:
        return future.result()
    except Exception as exc:  # the worker raised outside the tracking, or its process was lost
        return {"records": (), "raw": None, "complete": False, "error": exc}


def _init_worker(counter, stop, parent: int) -> None:
    global _COUNTER, _STOP, _PARENT
    _COUNTER, _STOP, _PARENT = counter, stop, parent
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C reaches the whole group: the main process decides
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # not the handler of ``sss`` inherited through fork
    _die_with_parent(parent)


def _die_with_parent(parent: int) -> None:
    """Linux: the kernel kills this process when its parent dies, even while it is blocked (e.g.
    writing its result to a pipe nobody reads any more). Elsewhere :func:`_should_stop` checks."""
    if sys.platform.startswith("linux"):
        import ctypes

        try:
            ctypes.CDLL(None).prctl(1, int(signal.SIGKILL))  # 1: PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent:  # the parent died before that
        os._exit(1)


def _should_stop() -> bool:
    return _STOP.is_set() or os.getppid() != _PARENT


def _chunk_worker(source, params, start, stop, outdir, background, first):
    """One chunk of a parallel run, in its own process. The first chunk keeps the start points;
    the others start afresh (keeping the fixed row or column of the basal point)."""
    if not first:
        keep_basal = params.resolved_mode() in ("fixed-row", "fixed-column")
        params = SkeletonParams.from_dict({**asdict(params), "tips": None,
                                           "basal": params.basal if keep_basal else None})
    return track_range(source, params, start, stop, outdir, background, progress=False,
                       preview=first, counter=_COUNTER, should_stop=_should_stop)


# -- stitching ------------------------------------------------------------------------------------

class _Sequential(Exception):
    """A chunk can be neither matched nor tracked on from a good frame: run the video sequentially."""


def _stitch(chunks, ranges, writer, params, retrack, stopping: bool):
    """Append the chunks' frames to ``writer`` in order, each after the last frame written.

    Each chunk is relabelled by its match with the frames already written. Where a chunk ends early
    or does not match, it is tracked on with ``retrack``, unless ``stopping`` (the run was
    interrupted, or a retrack failed too): then what is left is appended as it is, and frames whose
    arms could not be matched are flagged :data:`UNMATCHED`.

    Returns (complete, error, numbers of the retracked chunks); raises :class:`_Sequential`.
    """
    complete, error, retracked, broken = not stopping, None, [], False
    for k, ((start, stop), chunk) in enumerate(zip(ranges, chunks)):
        mapping = _IDENTITY if k == 0 else _identity(writer.records, chunk["records"], params)
        if stopping:
            broken = broken or mapping is None
            _append(writer, chunk, mapping or _IDENTITY, unmatched=broken)
            error = error or chunk["error"]
            continue
        if mapping is not None:
            _append(writer, chunk, mapping)
            if chunk["complete"]:
                continue
        retry = retrack(k, stop, writer.records)
        if retry is None or (not len(retry["records"]) and not isinstance(retry["error"], KeyboardInterrupt)):
            raise _Sequential
        _append(writer, retry, _IDENTITY)
        retracked.append(k)
        if not retry["complete"]:
            complete, error, stopping = False, retry["error"], True
    return complete, error, retracked


def _append(writer, chunk, mapping, unmatched: bool = False) -> None:
    """Write the frames of ``chunk`` that come after the last frame of ``writer``, relabelled."""
    records = chunk["records"]
    if not len(records):
        return
    last = writer.records.index[-1] if len(writer.records) else -1
    curves = open_raw(chunk["raw"], writer.arms, writer.n_points, len(records))
    for i, record in enumerate(records):
        if record[0] > last:
            writer.add(record[0], _relabel(record, curves[i], mapping, unmatched))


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
    records written so far, already relabelled) on the frames they share.

    Returns None when no shared frame is ok in both, or the match is worse than ``tolerance`` px.
    """
    before = {r[0]: r for r in previous[-3 * OVERLAP:]}
    for record in records[:OVERLAP]:
        old = before.get(record[0])
        if old is None or not all(not w for w in old[3]) or not all(not w for w in record[3]):
            continue
        cost = np.hypot(*(old[2][:, None] - record[2][None]).transpose(2, 0, 1))
        if cost.shape == (1, 1):  # one arm: nothing to assign (and SciPy's import is not paid for it)
            rows, perm = np.zeros(1, np.intp), np.zeros(1, np.intp)
        else:
            from scipy.optimize import linear_sum_assignment

            rows, perm = linear_sum_assignment(cost)
        if params.resolved_mode() == "end":
            straight = np.hypot(*(old[1] - record[1])) + cost[0, 0]
            flipped = np.hypot(*(old[1] - record[2][0])) + np.hypot(*(old[2][0] - record[1]))
            if min(straight, flipped) / 2 > tolerance:
                return None
            return (None, flipped < straight)
        if cost[rows, perm].max() > tolerance:
            return None
        return (perm, False)
    return None


def _relabel(record, curves, mapping, unmatched: bool = False):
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
