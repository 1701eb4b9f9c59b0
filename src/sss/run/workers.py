"""The machinery every chunked run shares (one body: :mod:`sss.run.parallel`; several animals:
:mod:`sss.run.animal_chunks`): the ``chunks-*`` work folder and its lock, the worker processes with
their progress counter and stop event, and the stitching loop that appends the chunks in order,
tracking on in the main process where a chunk cannot be used.

Workers ignore SIGINT (the main process decides), check their parent's pid before every frame
(:func:`chunk_hooks`), and on Linux are killed by the kernel when the parent dies
(PR_SET_PDEATHSIG), even while blocked.
"""
from __future__ import annotations

import os
import shutil
import signal
import sys
import tempfile
from pathlib import Path

import cv2

from .sequential import one_opencv_thread

try:
    import fcntl
except ImportError:  # not POSIX: stale chunk folders are left alone
    fcntl = None

_LOCK = ".lock"  # held (flock) by a live run in its chunks-* folder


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


def claim_work_dir(outdir: Path):
    """A new chunks-* folder in ``outdir`` and its lock file, held while this run and its workers live."""
    work = Path(tempfile.mkdtemp(prefix="chunks-", dir=outdir))
    lock = open(work / _LOCK, "w")
    if fcntl is not None:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
    return work, lock


# -- the workers --------------------------------------------------------------------------------

_COUNTER = None  # frames done, shared by the chunk workers of a parallel run (for the progress bar)
_STOP = None  # set by the main process: every worker stops at its next frame
_PARENT = None  # pid of the main process


def run_chunks(task, jobs, work, progress, total, desc="skeletonize"):
    """Run ``task(start, stop, folder, first)`` for every job (start, stop) in its own process
    (``task``: a picklable callable, e.g. a ``functools.partial`` of a module-level function, that
    returns a summary dict with ``records``, ``raw``, ``complete`` and ``error``).

    Returns (summaries, interrupt): one summary per job (with what was computed when it stopped or
    failed; no records when its process was lost), and the KeyboardInterrupt that stopped the run,
    or None.
    """
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, wait

    # fork where the platform has it: the workers start at once, with the library already loaded
    context = mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")
    counter, stop = context.Value("i", 0), context.Event()
    interrupt = None
    # OpenCV's thread pool stopped before the fork: a child inherits its locks but not its threads,
    # and hangs for good when it next resizes the pool (e.g. after a run in this process used it)
    threads = one_opencv_thread()
    try:
        with ProcessPoolExecutor(len(jobs), mp_context=context, initializer=_init_worker,
                                 initargs=(counter, stop, os.getpid())) as pool:
            futures = []
            try:
                futures += [pool.submit(task, a, b, work / f"chunk{k}", k == 0) for k, (a, b) in enumerate(jobs)]
                _show_progress(futures, counter, total, progress, desc)
            except KeyboardInterrupt as exc:
                interrupt = exc
                stop.set()
                wait(futures)
    finally:
        cv2.setNumThreads(threads)
    return [_summary_of(f) for f in futures], interrupt


def chunk_hooks():
    """(the shared frame counter, the should-stop function) a task passes to its frame loop (None,
    None outside a worker)."""
    return _COUNTER, (_should_stop if _STOP is not None else None)


def _show_progress(futures, counter, total, progress, desc) -> None:
    from concurrent.futures import wait

    from tqdm import tqdm

    with tqdm(total=total, unit="frame", desc=desc, disable=not progress, mininterval=1.0) as bar:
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


# -- stitching ------------------------------------------------------------------------------------

class Sequential(Exception):
    """A chunk can be neither matched nor tracked on from a good frame: run the video sequentially."""


def stitch(chunks, ranges, writer, match, append, retrack, identity, stopping: bool):
    """Append the chunks' frames to ``writer`` in order, each after the last frame written.

    Each chunk after the first is relabelled by ``match(chunk)`` (its mapping onto the frames
    already written, or None: no match) and written by ``append(chunk, mapping, unmatched)``. Where a
    chunk ends early or does not match, it is tracked on with ``retrack(k, stop)`` ((summary,
    mapping), or None when it cannot be), unless ``stopping`` (the run was interrupted, or a retrack
    failed too): then what is left is appended as it is (``identity``), its frames flagged unmatched
    from the first chunk that could not be matched on.

    Returns (complete, error, numbers of the retracked chunks); raises :class:`Sequential`.
    """
    complete, error, retracked, broken = not stopping, None, [], False
    for k, ((start, stop), chunk) in enumerate(zip(ranges, chunks)):
        mapping = identity if k == 0 else match(chunk)
        if stopping:
            broken = broken or mapping is None
            append(chunk, mapping or identity, broken)
            error = error or chunk["error"]
            continue
        if mapping is not None:
            append(chunk, mapping, False)
            if chunk["complete"]:
                continue
        tracked_on = retrack(k, stop)
        if tracked_on is None:
            raise Sequential
        retry, mapping = tracked_on
        if not len(retry["records"]) and not isinstance(retry["error"], KeyboardInterrupt):
            raise Sequential
        append(retry, mapping, False)
        retracked.append(k)
        if not retry["complete"]:
            complete, error, stopping = False, retry["error"], True
    return complete, error, retracked


def stitch_and_close(chunks, ranges, writer, match, append, retrack, identity, interrupt, fps, used: dict,
                     records, sequential):
    """:func:`stitch` the chunks into ``writer`` and write its file with the params ``used`` plus the
    frame report, ``complete`` and ``retracked_chunks``; its path.

    ``records``: the writer's Records of the frames stitched (for several animals the first animal's:
    each has a row per frame), whose length tells a whole run; ``sequential()``: the run without
    chunks, where :class:`Sequential` is raised. A run stopped (``interrupt``, the KeyboardInterrupt
    the chunks were stopped by) or failed is written first, then its interrupt or error raised; a
    second Ctrl-C while stitching keeps what is stitched."""
    try:
        complete, error, retracked = stitch(chunks, ranges, writer, match, append, retrack, identity,
                                            stopping=interrupt is not None)
    except Sequential:
        writer.close_files()
        return sequential()
    except BaseException:
        writer.close(fps, used)
        raise
    whole = complete and len(records) == ranges[-1][1] - ranges[0][0]  # e.g. not a cut file
    path = writer.close(fps, {**used, **frame_report(records), "complete": whole, "retracked_chunks": retracked})
    if interrupt is not None or error is not None:
        raise interrupt or error
    return path


def frame_report(records) -> dict:
    """frames_decoded and frames_damaged (decode_failed rows) of the frames stitched."""
    damaged = sum("decode_failed" in reasons[0] for reasons in records.reasons)
    return {"frames_decoded": len(records) - damaged, "frames_damaged": damaged}
