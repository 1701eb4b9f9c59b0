"""Writing results: frames.csv row by row, the curves streamed to disk, then skeleton.npz.

Memory stays bounded on long videos: only the small per-frame arrays are kept in memory; the curves
go to a raw file as they come and are copied into the npz in chunks at the end.
"""
from __future__ import annotations

import csv
import json
import signal
import threading
import zipfile
from array import array
from contextlib import contextmanager
from pathlib import Path

import numpy as np

CSV_COLUMNS = ["frame", "arm", "status", "reason", "length_px", "mask_area_px",
               "basal_x", "basal_y", "tip_x", "tip_y", "ms"]
RAW_NAME = "points.partial"


class Records:
    """The small per-frame results of a run, stored compactly (about 60 bytes a frame and arm).

    ``records[k]`` is the tuple (frame index, basal [2], tips [arms, 2], reasons [arms lists],
    lengths [arms], mask area, ms); slicing and iteration give such tuples too.
    """

    def __init__(self, arms: int):
        self.arms = arms
        self.index, self.area = array("q"), array("q")
        self.basal, self.tips, self.lengths, self.ms = array("f"), array("f"), array("d"), array("f")
        self.reasons: list[tuple] = []

    def append(self, index, basal, tips, reasons, lengths, area, ms) -> None:
        """Add one frame; it counts once its index is in (last: a run stopped half-way through this
        leaves longer arrays, cut to length by :meth:`arrays`)."""
        self.basal.extend(np.asarray(basal, np.float32).ravel())
        self.tips.extend(np.asarray(tips, np.float32).ravel())
        self.lengths.extend(np.asarray(lengths, float).ravel())
        self.area.append(int(area))
        self.ms.append(float(ms))
        self.reasons.append(tuple(tuple(r) for r in reasons) if any(reasons) else self._all_ok())
        self.index.append(int(index))

    def _all_ok(self):
        return ((),) * self.arms

    def __len__(self) -> int:
        return len(self.index)

    def __getitem__(self, k):
        if isinstance(k, slice):
            return [self[i] for i in range(*k.indices(len(self)))]
        k = range(len(self))[k]
        a = self.arms
        return (self.index[k], np.array(self.basal[2 * k:2 * k + 2], np.float32),
                np.array(self.tips[2 * a * k:2 * a * (k + 1)], np.float32).reshape(a, 2),
                [list(r) for r in self.reasons[k]], np.array(self.lengths[a * k:a * (k + 1)]),
                self.area[k], self.ms[k])

    def __iter__(self):
        return (self[k] for k in range(len(self)))

    def arrays(self) -> dict:
        n, a = len(self), self.arms
        return {"basal": np.frombuffer(self.basal, np.float32)[:2 * n].reshape(n, 2),
                "tips": np.frombuffer(self.tips, np.float32)[:2 * a * n].reshape(n, a, 2),
                "ok": np.array([[not r for r in why] for why in self.reasons[:n]], bool).reshape(n, a),
                "frame": np.frombuffer(self.index, np.int64).copy()}


@contextmanager
def signals_held():
    """SIGINT and SIGTERM held while the block runs, then handled as they would have been (a
    KeyboardInterrupt raised after it): a frame is written whole. Only in the main thread, the one
    Python's signal handlers run in; elsewhere nothing is held."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    came = []
    held = (signal.SIGINT, signal.SIGTERM)
    previous = {number: signal.signal(number, lambda number, _frame: came.append(number)) for number in held}
    try:
        yield
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)
        for number in dict.fromkeys(came):
            if callable(previous[number]):
                previous[number](number, None)
            elif previous[number] == signal.SIG_DFL:
                signal.raise_signal(number)


class SkeletonWriter:
    """Streams the results of consecutive frames to ``outdir``.

    ``add`` writes a frame's frames.csv rows at once (so they survive a later failure) and its
    curves to a raw float32 file; ``close`` writes skeleton.npz. The small per-frame results stay
    in memory in compact :class:`Records`.
    """

    def __init__(self, outdir, arms: int, n_points: int):
        self.outdir = Path(outdir)
        self.outdir.mkdir(parents=True, exist_ok=True)
        self.arms, self.n_points = arms, n_points
        self.raw_path = self.outdir / RAW_NAME
        self.raw = open(self.raw_path, "wb")
        self.csv_file = open(self.outdir / "frames.csv", "w", newline="")
        self.csv = csv.writer(self.csv_file)
        self.csv.writerow(CSV_COLUMNS)
        self.records = Records(arms)
        self._adding = None  # (frames kept, frames.csv position) while ``add`` runs

    def add(self, index: int, r) -> None:
        """Append one frame (a :class:`sss.track.FrameResult`), whole: Ctrl-C or SIGTERM while it is
        written is handled once it is (:func:`signals_held`), so a frame whose rows a user sees in
        frames.csv is in skeleton.npz. A frame counts once it is in ``records``; an error part-way
        leaves at most a part of its rows in frames.csv, which :meth:`close_files` cuts off, and a
        raw frame more.
        """
        with signals_held():
            self._adding = (len(self.records), self.csv_file.tell())
            self.raw.write(np.asarray(r.points, np.float32).tobytes())
            self.raw.flush()  # on disk before its frames.csv rows: a killed run leaves them consistent
            for arm in range(self.arms):
                why = r.reasons[arm]
                self.csv.writerow([index, arm + 1, "flagged" if why else "ok", ";".join(why),
                                   f"{r.lengths[arm]:.3f}", r.mask_area, *_fmt(r.basal), *_fmt(r.tips[arm]),
                                   f"{r.ms:.2f}"])
            self.csv_file.flush()
            self.records.append(index, r.basal, r.tips, r.reasons, r.lengths, r.mask_area, r.ms)
            self._adding = None

    @property
    def broken(self) -> bool:
        """A frame's write failed part-way (a full disk): nothing more can be added."""
        return self._adding is not None

    def close_files(self) -> None:
        """Close frames.csv and the raw curves (kept: a chunk of a parallel run is read back)."""
        if self._adding is not None and len(self.records) == self._adding[0]:  # stopped inside add
            self.csv_file.truncate(self._adding[1])
        self.raw.close()
        self.csv_file.close()

    def close(self, fps: float, params: dict) -> Path:
        """Write skeleton.npz (also after a failure part-way, with what was computed) and return its path."""
        self.close_files()
        n = len(self.records)
        arrays = {**self.records.arrays(), "fps": np.float64(fps), "params": np.array(json.dumps(params))}
        path = self.outdir / "skeleton.npz"
        _write_npz(path, arrays, ("points", self.raw_path, (n, self.arms, self.n_points, 2)))
        self.raw_path.unlink()
        return path


def open_raw(raw_path: Path, arms: int, n_points: int, frames: int) -> np.ndarray:
    """The curves [frames, arms, N, 2] of the first ``frames`` frames of a raw file written by
    :class:`SkeletonWriter` (memory-mapped, read only)."""
    if frames == 0:
        return np.empty((0, arms, n_points, 2), np.float32)
    return np.memmap(raw_path, np.float32, "r", shape=(frames, arms, n_points, 2))


def _fmt(xy):
    return [f"{v:.3f}" if np.isfinite(v) else "" for v in xy]


def _write_npz(path: Path, arrays: dict, raw: tuple) -> None:
    """np.savez, plus one float32 array copied from a raw file in chunks (never whole in memory)."""
    name, raw_path, shape = raw
    tmp = path.with_suffix(".npz.partial")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_STORED, allowZip64=True) as zf:
        with zf.open(f"{name}.npy", "w", force_zip64=True) as out:
            np.lib.format.write_array_header_2_0(
                out, {"descr": np.lib.format.dtype_to_descr(np.dtype(np.float32)),
                      "fortran_order": False, "shape": shape})
            left = 4 * int(np.prod(shape))  # a run stopped inside ``add`` may have written one frame more
            with open(raw_path, "rb") as src:
                while left and (chunk := src.read(min(left, 1 << 24))):
                    out.write(chunk)
                    left -= len(chunk)
        for key, value in arrays.items():
            with zf.open(f"{key}.npy", "w", force_zip64=True) as out:
                np.lib.format.write_array(out, np.asanyarray(value))
    tmp.replace(path)
