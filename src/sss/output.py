"""Writing results: frames.csv row by row, the curves streamed to disk, then skeleton.npz.

Memory stays bounded on long videos: only the small per-frame arrays are kept in memory; the curves
go to a raw file as they come and are copied into the npz in chunks at the end.
"""
from __future__ import annotations

import csv
import json
import zipfile
from pathlib import Path

import numpy as np

CSV_COLUMNS = ["frame", "arm", "status", "reason", "length_px", "mask_area_px",
               "basal_x", "basal_y", "tip_x", "tip_y", "ms"]
RAW_NAME = "points.partial"


class SkeletonWriter:
    """Streams the results of consecutive frames to ``outdir``.

    ``add`` writes a frame's frames.csv rows at once (so they survive a later failure) and its
    curves to a raw float32 file; ``close`` writes skeleton.npz. Per-frame records (reasons,
    lengths, ...) stay in memory, a few hundred bytes a frame.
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
        self.records = []  # (index, basal [2], tips [arms, 2], reasons, lengths [arms], area, ms)

    def add(self, index: int, r) -> None:
        """Append one frame (a :class:`sss.skeletonize.FrameResult`)."""
        self.raw.write(np.asarray(r.points, np.float32).tobytes())
        self.records.append((index, np.asarray(r.basal, np.float32), np.asarray(r.tips, np.float32),
                             r.reasons, np.asarray(r.lengths, float), r.mask_area, r.ms))
        for arm in range(self.arms):
            why = r.reasons[arm]
            self.csv.writerow([index, arm + 1, "flagged" if why else "ok", ";".join(why),
                               f"{r.lengths[arm]:.3f}", r.mask_area, *_fmt(r.basal), *_fmt(r.tips[arm]),
                               f"{r.ms:.2f}"])
        self.csv_file.flush()

    def close(self, fps: float, params: dict) -> Path:
        """Write skeleton.npz (also after a failure part-way, with what was computed) and return its path."""
        self.raw.close()
        self.csv_file.close()
        n = len(self.records)
        arrays = {
            "basal": np.array([r[1] for r in self.records], np.float32).reshape(n, 2),
            "tips": np.array([r[2] for r in self.records], np.float32).reshape(n, self.arms, 2),
            "ok": np.array([[not why for why in r[3]] for r in self.records], bool).reshape(n, self.arms),
            "frame": np.array([r[0] for r in self.records], np.int64),
            "fps": np.float64(fps),
            "params": np.array(json.dumps(params)),
        }
        path = self.outdir / "skeleton.npz"
        _write_npz(path, arrays, ("points", self.raw_path, (n, self.arms, self.n_points, 2)))
        self.raw_path.unlink()
        return path


def read_raw_frame(raw_path: Path, k: int, arms: int, n_points: int) -> np.ndarray:
    """Curves [arms, N, 2] of the k-th frame written to a raw file by :class:`SkeletonWriter`."""
    count = arms * n_points * 2
    with open(raw_path, "rb") as f:
        f.seek(4 * count * k)
        return np.fromfile(f, np.float32, count).reshape(arms, n_points, 2)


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
            with open(raw_path, "rb") as src:
                while chunk := src.read(1 << 24):
                    out.write(chunk)
        for key, value in arrays.items():
            with zf.open(f"{key}.npy", "w", force_zip64=True) as out:
                np.lib.format.write_array(out, np.asanyarray(value))
    tmp.replace(path)
