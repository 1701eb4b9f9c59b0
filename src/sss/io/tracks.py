"""Annotated basal tracks in: a ``frame, x, y`` CSV, a DeepLabCut CSV / HDF5, or a SLEAP analysis HDF5.

:func:`read_track` turns any of them into a :class:`Track`, the ``{frame: (x, y)}`` mapping the
tracker looks the basal point up in (basal mode ``track``). Between annotated frames the point is
interpolated linearly; a low-confidence entry (DeepLabCut ``likelihood``, SLEAP ``point_scores``
below ``min_confidence``) counts as missing, as an unannotated frame does.
"""
from __future__ import annotations

import csv
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from ..errors import InputError

#: no video has this many frames; a larger frame number is a typo (and must not size an array)
MAX_FRAME = 10**9

DLC_HINT = "a DeepLabCut file has the header rows scorer, (individuals,) bodyparts, coords"


class Track(Mapping):
    """Annotated points as a read-only ``{frame: (x, y)}`` mapping, interpolated on lookup.

    Holds only the annotated rows, so memory is bounded by the file, not by the frame span.
    ``frames`` int64 ``[n]`` sorted and unique, ``xy`` float64 ``[n, 2]`` (x, y in pixels).
    A frame is in the track when it lies between the first and the last annotated frame.
    """

    def __init__(self, frames: np.ndarray, xy: np.ndarray):
        self.frames, self.xy = np.asarray(frames, np.int64), np.asarray(xy, float)

    def __contains__(self, index) -> bool:
        return isinstance(index, (int, np.integer)) and self.frames[0] <= index <= self.frames[-1]

    def __getitem__(self, index) -> tuple[float, float]:
        if index not in self:
            raise KeyError(index)
        return (float(np.interp(index, self.frames, self.xy[:, 0])),
                float(np.interp(index, self.frames, self.xy[:, 1])))

    def __iter__(self):
        return iter(range(int(self.frames[0]), int(self.frames[-1]) + 1))

    def __len__(self) -> int:
        return int(self.frames[-1] - self.frames[0] + 1)


def read_track(path, point: str | None = None, min_confidence: float = 0.5) -> Track:
    """The basal track in ``path`` (any format of the module docstring) as a :class:`Track`.

    ``point`` names the keypoint of a DeepLabCut or SLEAP file (``"snout"``, or ``"mouse1/snout"``
    for one individual of a multi-animal file); it may be left out when the file has one keypoint.
    Entries with confidence below ``min_confidence`` or a NaN coordinate count as missing.
    Raises InputError (one line: the file, what is wrong, what to do) on anything unusable.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"basal track not found: {path} (a CSV frame,x,y, a DeepLabCut CSV/H5 or a "
                         "SLEAP analysis HDF5)")
    if path.suffix.lower() in (".h5", ".hdf5"):
        frames, xy, conf = _read_hdf5(path, point)
    else:
        head = _first_cell(path)
        frames, xy, conf = _read_dlc_csv(path, point) if head == "scorer" else _read_plain_csv(path)
    return _track(path, frames, xy, conf, min_confidence)


def _first_cell(path: Path) -> str:
    try:
        with open(path, encoding="utf-8-sig", newline="") as f:
            return (next(csv.reader(f), None) or [""])[0].strip().lower()
    except UnicodeDecodeError:
        raise InputError(f"basal track {path} is not UTF-8 text (expected a CSV frame,x,y or a "
                         "DeepLabCut CSV)") from None


def _read_plain_csv(path: Path):
    """frames float [n], xy float [n, 2], confidence [n] (all 1) from a CSV with columns frame, x, y."""
    try:
        with open(path, encoding="utf-8-sig", newline="") as f:
            rows = list(csv.DictReader(f))
    except UnicodeDecodeError:
        raise InputError(f"basal track {path} is not UTF-8 text (expected a CSV frame,x,y)") from None
    except csv.Error as exc:
        raise InputError(f"basal track {path} is not a readable CSV ({exc})") from None
    data = np.empty((len(rows), 3))
    for i, row in enumerate(rows):
        for j, column in enumerate(("frame", "x", "y")):
            try:
                data[i, j] = float(row[column])
            except KeyError:
                raise InputError(f"basal track {path} has no column {column!r} (columns: "
                                 f"{', '.join(map(str, row))}); expected frame, x, y or {DLC_HINT}") from None
            except (TypeError, ValueError):
                raise InputError(f"basal track {path}, row {i + 2}: {column} = {row[column]!r} is not a "
                                 "number") from None
            if not np.isfinite(data[i, j]):
                raise InputError(f"basal track {path}, row {i + 2}: {column} = {row[column]!r}; leave "
                                 "an unannotated frame out instead")
    return data[:, 0], data[:, 1:], np.ones(len(data))


def _read_dlc_csv(path: Path, point):
    import pandas as pd

    with open(path, encoding="utf-8-sig") as f:
        second = f.readline() and f.readline().split(",")[0].strip().lower()
    levels = 4 if second == "individuals" else 3
    try:
        table = pd.read_csv(path, header=list(range(levels)), index_col=0, encoding="utf-8-sig")
    except (ValueError, pd.errors.ParserError) as exc:
        raise InputError(f"basal track {path} is not a readable DeepLabCut CSV ({DLC_HINT}; {exc})") from None
    return _from_dlc_table(path, table, point)


def _read_hdf5(path: Path, point):
    import h5py

    try:
        with h5py.File(path, "r") as f:
            if "tracks" in f and "node_names" in f:
                return _from_sleap(path, f, point)
    except OSError as exc:
        raise InputError(f"basal track {path} is not an HDF5 file ({exc})") from None
    import pandas as pd

    try:
        table = pd.read_hdf(path)
    except (ValueError, KeyError, TypeError, ImportError) as exc:
        raise InputError(f"basal track {path}: neither a SLEAP analysis HDF5 (datasets tracks, "
                         f"node_names) nor a DeepLabCut HDF5 (one pandas table) ({exc})") from None
    return _from_dlc_table(path, table, point)


def _from_dlc_table(path: Path, table, point):
    """frames, xy, confidence of one keypoint of a DeepLabCut table (columns (scorer, [individuals,]
    bodyparts, coords), index the frame number)."""
    names = list(table.columns.names)
    if len(names) not in (3, 4) or table.columns.get_level_values(-1).isin(["x", "y"]).sum() < 2:
        raise InputError(f"basal track {path} is not a DeepLabCut table ({DLC_HINT})")
    parts = [c[1:-1] for c in table.columns if c[-1] == "x"]           # (bodypart,) or (individual, bodypart)
    chosen = _choose(path, point, parts)
    scorer = table.columns[0][0]
    column = lambda coord: table[(scorer, *chosen, coord)].to_numpy(float)  # noqa: E731
    try:
        frames = np.asarray(table.index, float)
    except (TypeError, ValueError):
        raise InputError(f"basal track {path}: the index must be frame numbers (a DeepLabCut "
                         "analysis file of a video, not a labelled-data file of images)") from None
    conf = column("likelihood") if (scorer, *chosen, "likelihood") in table.columns else np.ones(len(frames))
    return frames, np.stack([column("x"), column("y")], 1), conf


def _from_sleap(path: Path, f, point):
    """frames, xy, confidence of one node of a SLEAP analysis HDF5 (``tracks`` stored
    [tracks, 2, nodes, frames], ``point_scores`` [tracks, nodes, frames], row k = frame k)."""
    nodes = [_text(n) for n in f["node_names"][()]]
    tracks = [_text(n) for n in f["track_names"][()]] if "track_names" in f else []
    tracks = tracks or [f"track_{k}" for k in range(f["tracks"].shape[0])]
    parts = [(n,) for n in nodes] if len(tracks) == 1 else [(t, n) for t in tracks for n in nodes]
    chosen = _choose(path, point, parts)
    t = 0 if len(chosen) == 1 else tracks.index(chosen[0])
    n = nodes.index(chosen[-1])
    xy = _sleap_array(f["tracks"], ["track", "xy", "node", "frame"])[t, :, n, :].T
    conf = _sleap_array(f["point_scores"], ["track", "node", "frame"])[t, n, :] if "point_scores" in f \
        else np.ones(len(xy))
    return np.arange(len(xy), dtype=float), xy, conf


def _sleap_array(dataset, order: list[str]) -> np.ndarray:
    """A SLEAP dataset in axis ``order``: SLEAP's own files have that order; sleap-io records another
    one (its "standard" preset) in the dataset's ``dims`` attribute."""
    import json

    data = np.asarray(dataset[()], float)
    dims = dataset.attrs.get("dims")
    if dims is None:
        return data
    dims = json.loads(dims)
    return data.transpose([dims.index(d) for d in order])


def _text(value) -> str:
    return value.decode() if isinstance(value, bytes) else str(value)


def _choose(path: Path, point, parts: list[tuple]) -> tuple:
    """The (individual,) bodypart tuple ``point`` names ("part" or "individual/part")."""
    labels = ["/".join(p) for p in parts]
    if point is None and len(parts) == 1:
        return parts[0]
    matches = [p for p, label in zip(parts, labels) if point in (label, p[-1])]
    if len(matches) == 1:
        return matches[0]
    what = "names several keypoints" if matches else ("is not in the file" if point else "is not given")
    raise InputError(f"basal track {path}: track_point {point!r} {what}; the file has {', '.join(labels)} "
                     "(set track_point, CLI --track-point)")


def _track(path: Path, frames, xy, conf, min_confidence: float) -> Track:
    """Validate frame numbers, drop missing and low-confidence entries, sort."""
    if len(frames) == 0:
        raise InputError(f"basal track {path} has no rows")
    bad = ~np.isfinite(frames) | (frames != np.round(frames)) | (frames < 0) | (frames >= MAX_FRAME)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise InputError(f"basal track {path}: frame {frames[k]:.15g} (entry {k + 1}) is not a frame number "
                         f"(a whole number from 0 to {MAX_FRAME - 1:,})")
    frames = frames.astype(np.int64)
    unique, counts = np.unique(frames, return_counts=True)
    if (counts > 1).any():
        raise InputError(f"basal track {path}: frame {int(unique[counts > 1][0])} appears "
                         f"{int(counts[counts > 1][0])} times; keep one row per frame")
    keep = np.isfinite(xy).all(1) & (np.nan_to_num(conf, nan=-1.0) >= min_confidence)
    if not keep.any():
        raise InputError(f"basal track {path}: no entry has a position with confidence >= "
                         f"{min_confidence} (lower track_min_confidence, CLI --track-min-confidence)")
    order = np.argsort(frames[keep])
    return Track(frames[keep][order], xy[keep][order])
