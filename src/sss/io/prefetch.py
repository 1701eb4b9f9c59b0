"""The frames a run's start reads, decoded ahead in a thread while the library loads.

Before tracking, a run reads frames spread over the whole recording: the automatic decision's
(:data:`DECISION_FRAMES`) and, for one end-to-end curve, the floor's a faint tail is checked or traced
against (:data:`TEMPORAL_SAMPLE`, fewer for large frames). Decoding releases the GIL, so
:func:`start` reads them (grey, in the run's region of interest) in one thread while the command
imports the library and loads its compiled functions in the other; :func:`grey_frames` gives them
to :func:`sss.run.temporal.spread_frames`, which reads whatever is not there itself. The frames are
the ones a read of the same picks gives (the same decoder, the same conversion); only the grey
channel is read ahead (a recording resolved to a colour channel reads its own). Light: NumPy,
OpenCV and :mod:`sss.io.video` only.
"""
from __future__ import annotations

import threading
import time
from pathlib import Path

import numpy as np

from ..params import IMAGE_SUFFIXES
from .video import _prepare, _raw_frames, open_frames

#: the automatic decision's frames (sss.segment.choose.DECISION_FRAMES, checked by a test)
DECISION_FRAMES = 16
#: the floor's frames (sss.run.temporal: TEMPORAL_SAMPLE, at most TEMPORAL_BYTES of them, MIN_FRAMES at least)
TEMPORAL_SAMPLE, TEMPORAL_BYTES, MIN_FRAMES = 60, 64 * 2**20, 10


def sample_count(shape, count: int | None) -> int:
    """``count``, or for None the floor's: TEMPORAL_SAMPLE, fewer for frames of ``shape`` so large that
    they would hold more than TEMPORAL_BYTES (MIN_FRAMES at least)."""
    if count is not None:
        return count
    return int(np.clip(TEMPORAL_BYTES // max(shape[0] * shape[1], 1), MIN_FRAMES, TEMPORAL_SAMPLE))


def picks(start: int, n: int, count: int) -> np.ndarray:
    """The indices of ``count`` frames spread evenly over ``n`` frames from ``start``."""
    return np.unique(np.linspace(start, start + max(n, 1) - 1, count).astype(int))


def traces_or_checks(params) -> bool:
    """Whether the run's start will likely make the floor for a faint end (one end-to-end curve on
    frames as read; :func:`sss.run.temporal.resolve_faint_ends` decides)."""
    return params.faint_ends in ("auto", "floor") and params.arms == 1 and params.resolved_mode() == "end" \
        and params.remove_colour is None and params.colour_range is None and params.masks is None


class _Ahead:
    """The frames read ahead for one recording: {index: grey frame}, and the thread reading them."""

    def __init__(self):
        self.key, self.frames, self.thread = None, {}, None

    def wait(self):
        if self.thread is not None:
            self.thread.join()
            self.thread = None


_AHEAD = _Ahead()


def _key(path, roi):
    path = Path(path)
    try:
        modified = path.stat().st_mtime
    except OSError:
        modified = 0.0
    return str(path), modified, tuple(roi or ())


def start(path, params) -> None:
    """Read ahead, in a thread, the grey frames of the run's start samples of video ``path`` (the
    decision's, and the floor's when :func:`traces_or_checks`) for ``params``' region of interest;
    nothing for image folders, single images and TIFFs, other channels or a frame range's own sample."""
    forget()
    path = Path(path)
    if not path.is_file() or path.suffix.lower() in IMAGE_SUFFIXES or params.channel not in ("gray", "auto"):
        return
    counts = [DECISION_FRAMES] + ([None] if traces_or_checks(params) else [])
    _AHEAD.key = _key(path, params.roi)
    store = _AHEAD.frames

    def run():
        try:
            frames = open_frames(path, params.roi, None, "gray")
            n = min(len(frames), 10**6)
            wanted = sorted({int(i) for c in counts for i in picks(frames.start, n, sample_count(frames.shape, c))})
            for index, gray in _read(path, params.roi, frames, n, wanted, len(picks(frames.start, n, DECISION_FRAMES))):
                if gray is not None:  # (a damaged frame: not decoded, as a read of it says)
                    store[index] = gray
        except Exception:  # noqa: BLE001 - the run reads what is missing itself, and says what is wrong
            store.clear()

    _AHEAD.thread = threading.Thread(target=run, name="sss-read-ahead", daemon=True)
    _AHEAD.thread.start()


def _read(path, roi, frames, n, wanted, asked):
    """(index, grey frame) at the sorted ``wanted`` indices: the way sss.run.temporal reads a sample of
    ``asked`` frames (one pass when that is most of the frames, else seeks until the seeks left would
    cost more than one pass over the frames left; a pass only decodes the frames it does not keep)."""
    if asked >= n / 2:
        yield from frames.picked(set(wanted))
        return
    per_frame = _seconds_per_frame(frames)
    for k, pick in enumerate(wanted):
        tick = time.perf_counter()
        for index, raw in _raw_frames(Path(path), pick, pick + 1):
            yield index, _prepare(raw, roi, "gray")
        left = wanted[k + 1:]
        end = frames.start + n
        if left and (time.perf_counter() - tick) * len(left) > (end - pick) * per_frame:
            yield from open_frames(path, roi, (pick + 1, end), "gray").picked(set(left))
            return


def _seconds_per_frame(frames, probe: int = 3) -> float:
    times = []
    for _, _ in zip(range(probe), frames.with_damaged()):
        times.append(time.perf_counter())
    return (times[-1] - times[0]) / (len(times) - 1) if len(times) > 1 else 0.0


def reading(path, roi) -> bool:
    """Whether the frames of ``path`` in ``roi`` are read ahead (or were)."""
    return _AHEAD.key is not None and _AHEAD.key == _key(path, roi)


def grey_frames(path, roi, channel: str) -> dict:
    """{index: grey frame} read ahead for ``path`` and ``roi`` (after the thread is done); empty for
    another recording or a channel other than grey. The caller must not change the frames."""
    if _AHEAD.key is None or channel != "gray":
        return {}
    _AHEAD.wait()
    return _AHEAD.frames if _key(path, roi) == _AHEAD.key else {}


def wait() -> None:
    """Wait for the reading ahead to finish (before a worker process forks), keeping its frames."""
    _AHEAD.wait()


def forget() -> None:
    """Drop the frames read ahead (the run's start is over)."""
    _AHEAD.wait()
    _AHEAD.key, _AHEAD.frames = None, {}
