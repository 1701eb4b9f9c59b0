"""Writing the results of several animals: frames.csv with an ``animal`` column, the curves streamed
to disk, then skeleton.npz with an animal axis (docs/formats.md, "Several animals").

As :class:`sss.io.output.SkeletonWriter`: only the small per-frame arrays stay in memory (one
:class:`sss.io.output.Records` per animal, about 63 bytes a frame, animal and arm), the curves go to a
raw file as they come and are copied into the npz in chunks at the end.
"""
from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from .output import RAW_NAME, Records, _fmt, _write_npz

CSV_COLUMNS = ["frame", "animal", "arm", "status", "reason", "length_px", "mask_area_px",
               "basal_x", "basal_y", "tip_x", "tip_y", "ms"]


class AnimalWriter:
    """Streams the results of consecutive frames, each a list of one FrameResult per animal, to
    ``outdir``; ``close`` writes skeleton.npz with ``points`` [frames, animals, arms, N, 2]."""

    def __init__(self, outdir, animals: int, arms: int, n_points: int):
        self.outdir = Path(outdir)
        self.outdir.mkdir(parents=True, exist_ok=True)
        self.animals, self.arms, self.n_points = animals, arms, n_points
        self.raw_path = self.outdir / RAW_NAME
        self.raw = open(self.raw_path, "wb")
        self.csv_file = open(self.outdir / "frames.csv", "w", newline="")
        self.csv = csv.writer(self.csv_file)
        self.csv.writerow(CSV_COLUMNS)
        self.records = [Records(arms) for _ in range(animals)]  # per animal, as a one-body run's

    def __len__(self) -> int:
        """Frames written (a frame counts once every animal's record holds it)."""
        return min((len(r) for r in self.records), default=0)

    @property
    def last(self) -> int:
        """The index of the last frame written (-1: none yet)."""
        return self.records[0].index[len(self) - 1] if len(self) else -1

    def add(self, index: int, results) -> None:
        """Append one frame: ``results`` holds one :class:`sss.track.FrameResult` per animal."""
        mark = self.csv_file.tell()
        try:
            self.raw.write(np.stack([np.asarray(r.points, np.float32) for r in results]).tobytes())
            self.raw.flush()
            for animal, r in enumerate(results):
                for arm in range(self.arms):
                    why = r.reasons[arm]
                    self.csv.writerow([index, animal + 1, arm + 1, "flagged" if why else "ok", ";".join(why),
                                       f"{r.lengths[arm]:.3f}", r.mask_area, *_fmt(r.basal), *_fmt(r.tips[arm]),
                                       f"{r.ms:.2f}"])
            self.csv_file.flush()
            for records, r in zip(self.records, results):
                records.append(index, r.basal, r.tips, r.reasons, r.lengths, r.mask_area, r.ms)
        except BaseException:
            self.csv_file.truncate(mark)
            raise

    def close_files(self) -> None:
        self.raw.close()
        self.csv_file.close()

    def close(self, fps: float, params: dict) -> Path:
        """Write skeleton.npz (also after a failure part-way, with what was computed); its path."""
        self.close_files()
        n, a, r = len(self), self.animals, self.arms
        each = [records.arrays() for records in self.records]
        arrays = {name: np.stack([e[name][:n] for e in each], axis=1) for name in ("basal", "tips", "ok")}
        arrays.update(frame=each[0]["frame"][:n].copy(), fps=np.float64(fps), params=np.array(json.dumps(params)))
        path = self.outdir / "skeleton.npz"
        _write_npz(path, arrays, ("points", self.raw_path, (n, a, r, self.n_points, 2)))
        self.raw_path.unlink()
        return path


def open_animal_raw(raw_path: Path, animals: int, arms: int, n_points: int, frames: int) -> np.ndarray:
    """The curves [frames, animals, arms, N, 2] of the first ``frames`` frames of a raw file written by
    :class:`AnimalWriter` (memory-mapped, read only)."""
    if frames == 0:
        return np.empty((0, animals, arms, n_points, 2), np.float32)
    return np.memmap(raw_path, np.float32, "r", shape=(frames, animals, arms, n_points, 2))


def write_animal(npz, frames_csv, animal: int, outdir) -> Path:
    """Write one animal of a multi-animal run as a single body's files into ``outdir``: skeleton.npz
    (``points`` [frames, arms, N, 2], params with ``animal`` = its number) and frames.csv (the animal's
    rows, without the ``animal`` column), so everything that reads one body reads it. ``animal``
    counts from 1, as in frames.csv; returns the skeleton.npz path."""
    import pandas as pd

    from .output import CSV_COLUMNS as BODY_COLUMNS
    from .skeleton_file import load_animals, save_skeleton

    data = load_animals(npz)
    count = data["points"].shape[1]
    if not 1 <= animal <= count:
        raise ValueError(f"{npz} holds animals 1..{count}, not {animal}")
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    rows = pd.read_csv(frames_csv, keep_default_na=False)
    rows[rows["animal"] == animal][BODY_COLUMNS].to_csv(outdir / "frames.csv", index=False)
    params = {**data["params"], "animals": 1, "animal": int(animal), "animals_in_video": int(count)}
    if "corrections" in params:  # this animal's, as a one-body run's
        params["corrections"] = [{k: v for k, v in e.items() if k != "animal"} for e in params["corrections"]
                                 if e.get("animal") == animal]
    k = animal - 1
    path = outdir / "skeleton.npz"
    save_skeleton(path, data["points"][:, k], data["basal"][:, k], data["tips"][:, k], data["ok"][:, k],
                  data["frame"], data["fps"], params)
    return path
