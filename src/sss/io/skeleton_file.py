"""skeleton.npz read back (docs/formats.md): every array, the parameters it was made with, and its
``points`` streamed from disk for multi-GB skeletons; a compressed copy and a resampled copy written."""
from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np

from ..params import SkeletonParams


def source_video(path) -> Path:
    """The video of a case: ``path`` itself, or the file a synthetic case's meta.json names."""
    path = Path(path)
    if path.name == "meta.json":
        return path.parent / json.loads(path.read_text())["video"]
    return path


def params_from_skeleton(npz) -> SkeletonParams:
    """The SkeletonParams a skeleton.npz was made with (its ``params`` JSON, start points included)."""
    with np.load(npz) as d:
        used = json.loads(str(d["params"]))
    known = SkeletonParams.__dataclass_fields__
    return SkeletonParams.from_dict({k: v for k, v in used.items() if k in known})


class PointsFile:
    """``points`` of an uncompressed skeleton.npz, read from disk on indexing (rows first).

    ``reader[rows]`` or ``reader[rows, ...]`` reads only those frames with plain file reads (no
    memory map, so a rule's resident memory stays the size of what it asked for).
    """

    def __init__(self, path, offset: int, shape: tuple, dtype):
        self.path, self.offset, self.shape, self.dtype = str(path), offset, tuple(shape), np.dtype(dtype)
        self.row_bytes = int(np.prod(self.shape[1:])) * self.dtype.itemsize

    def __len__(self):
        return self.shape[0]

    def __getitem__(self, key):
        rows, rest = (key[0], key[1:]) if isinstance(key, tuple) else (key, ())
        rows = np.arange(self.shape[0])[rows]
        scalar = rows.ndim == 0
        rows = np.atleast_1d(rows)
        out = np.empty((len(rows),) + self.shape[1:], self.dtype)
        with open(self.path, "rb") as f:
            breaks = np.flatnonzero(np.diff(rows) != 1) + 1      # read runs of consecutive rows at once
            for run, start in zip(np.split(rows, breaks), np.split(np.arange(len(rows)), breaks)):
                if len(run):
                    f.seek(self.offset + int(run[0]) * self.row_bytes)
                    f.readinto(memoryview(out[start[0]:start[0] + len(run)]).cast("B"))
        out = out[0] if scalar else out
        return out[(slice(None),) + rest] if rest and not scalar else (out[rest] if rest else out)


def open_points(npz):
    """``points`` of a skeleton.npz, to index without loading the whole array.

    Returns a :class:`PointsFile` for an uncompressed member (what ``skeletonize_video`` writes, so a
    rule can stream a multi-GB skeleton such as the soft arm at N_dim = 10,010), else the loaded array.
    """
    npz = str(npz)
    with zipfile.ZipFile(npz) as zf:
        info = zf.getinfo("points.npy")
        if info.compress_type != zipfile.ZIP_STORED:
            return np.load(npz)["points"]
    with open(npz, "rb") as f:
        f.seek(info.header_offset)
        local = f.read(30)
        start = info.header_offset + 30 + int.from_bytes(local[26:28], "little") + \
            int.from_bytes(local[28:30], "little")
        f.seek(start)
        version = np.lib.format.read_magic(f)
        read = np.lib.format.read_array_header_1_0 if version == (1, 0) else np.lib.format.read_array_header_2_0
        shape, fortran, dtype = read(f)
        offset = f.tell()
    if fortran:
        return np.load(npz)["points"]
    return PointsFile(npz, offset, shape, dtype)


def load_skeleton(npz) -> dict:
    """All arrays of a skeleton.npz as a dict (``params`` decoded from JSON)."""
    with np.load(npz) as d:
        out = {k: d[k] for k in d.files}
    out["params"] = json.loads(str(out["params"]))
    return out


def load_animals(npz) -> dict:
    """All arrays of a skeleton.npz with an animal axis, for old (one body) and multi-animal files
    alike: ``points`` [frames, animals, arms, N, 2], ``basal`` [frames, animals, 2], ``tips``
    [frames, animals, arms, 2], ``ok`` [frames, animals, arms]; one body is animal 1 (docs/formats.md)."""
    out = load_skeleton(npz)
    if out["points"].ndim == 4:  # a single body: [frames, arms, N, 2]
        for key in ("points", "basal", "tips", "ok"):
            out[key] = out[key][:, None]
    return out


def animal_count(npz) -> int:
    """Animals in a skeleton.npz (1 for a single body's file)."""
    points = open_points(npz)
    return int(points.shape[1]) if len(points.shape) == 5 else 1


def counted_animals(npz) -> int:
    """Animals of a skeleton.npz as its params record them: ``animals``, the number tracked (also when
    ``animals: auto`` counted them; 1 for a run that fell back to one body). Reads the params only."""
    with np.load(npz) as d:
        return int(json.loads(str(d["params"])).get("animals", 1))


def has_animal_axis(npz) -> bool:
    """The file has an animal axis (docs/formats.md, Several animals), also of one animal (as a run with
    ``arena: find`` writes it), rather than the single body's format."""
    return len(open_points(npz).shape) == 5


def save_skeleton(path, points, basal, tips, ok, frame, fps, params: dict) -> None:
    """Write a skeleton.npz in the format of docs/formats.md (compressed)."""
    np.savez_compressed(path, points=np.asarray(points, np.float32), basal=np.asarray(basal, np.float32),
                        tips=np.asarray(tips, np.float32), ok=np.asarray(ok, bool),
                        frame=np.asarray(frame, np.int64), fps=np.float64(fps),
                        params=np.array(json.dumps(params)))


def downsample_skeleton(src, dst, n_points: int, chunk: int = 512) -> None:
    """Write ``dst``, a copy of skeleton.npz ``src`` with every curve resampled to ``n_points``.

    The curves are equally spaced by arc length, so picking evenly spaced indices (ends kept) is a
    resampling; ``src`` is streamed ``chunk`` frames at a time.
    """
    points = open_points(src)
    idx = np.round(np.linspace(0, points.shape[2] - 1, n_points)).astype(int)
    small = np.concatenate([np.asarray(points[i:i + chunk][:, :, idx]) for i in range(0, len(points), chunk)]) \
        if len(points) else np.zeros((0, points.shape[1], n_points, 2), np.float32)
    with np.load(src) as d:
        rest = {k: d[k] for k in d.files if k != "points"}
    used = json.loads(str(rest.pop("params")))
    used.update(n_points=int(n_points), downsampled_from=int(points.shape[2]))
    save_skeleton(dst, small, rest["basal"], rest["tips"], rest["ok"], rest["frame"], rest["fps"], used)
