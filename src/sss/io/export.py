"""Skeletons out, in the file formats of the animal-pose ecosystem (docs/formats.md, "Exports").

:func:`export` writes a skeleton.npz as keypoint tracks: a DeepLabCut CSV + HDF5, a SLEAP analysis
HDF5, an NWB file with ndx-pose, or a ``movement`` poses netCDF. The keypoints are the curve's points
``p000 .. pNNN`` from basal to tip (``points=K`` keeps K of them, equally spaced along the curve);
arms are individuals ``arm1 ..``, or keypoints ``arm1_p000 ..`` in NWB, which has no individuals; the
animals of a multi-animal skeleton are individuals ``animal1 ..`` (``animal1_arm1 ..`` with several arms).
Flagged frames are NaN with confidence 0; ok frames have confidence 1.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError

FORMATS = ("dlc", "sleap", "nwb", "movement")
SCORER = "sss"
#: file name suffixes each format is written with (the first one is the main file)
SUFFIXES = {"dlc": (".csv", ".h5"), "sleap": (".analysis.h5",), "nwb": (".nwb",), "movement": (".nc",)}


@dataclass
class Poses:
    """Keypoint tracks of a skeleton.

    xy : float32 [frames, arms, K, 2], x and y in pixels, NaN on flagged frames.
    confidence : float32 [frames, arms], 1 where the frame/arm is ok, else 0.
    frame : int64 [frames], index of each frame in the source video.
    fps : frames per second (0 when unknown).
    keypoints : the K names p000 .. basal to tip.
    source : the video the skeleton came from.
    """

    xy: np.ndarray
    confidence: np.ndarray
    frame: np.ndarray
    fps: float
    keypoints: list[str]
    source: str
    individuals: list[str] | None = None

    @property
    def arms(self) -> list[str]:
        """The individuals' names: the animals' (animal1 ..), else the arms' (arm1 ..)."""
        return self.individuals or [f"arm{a + 1}" for a in range(self.xy.shape[1])]


def load_poses(npz, points: int | None = None, chunk: int = 512) -> Poses:
    """The skeleton in ``npz`` as :class:`Poses`, each curve resampled to ``points`` (None: all N).

    The curves are equally spaced by arc length, so evenly spaced indices (both ends kept) are a
    resampling; the points are streamed ``chunk`` frames at a time, so a multi-GB skeleton fits.
    """
    from .skeleton_file import open_points

    if not Path(npz).is_file():
        raise InputError(f"skeleton not found: {npz} (the skeleton.npz of sss skeletonize)")
    try:
        with np.load(npz) as d:
            ok, frame, fps = d["ok"], d["frame"].astype(np.int64), float(d["fps"])
            source = json.loads(str(d["params"])).get("source", "")
        all_points = open_points(npz)
    except (OSError, KeyError, ValueError) as exc:
        raise InputError(f"{npz} is not a skeleton.npz of sss skeletonize ({exc})") from None
    names = None
    if len(all_points.shape) == 5:  # several animals: [frames, animals, arms, N, 2] -> individuals
        animals, arms_each = all_points.shape[1:3]
        names = [f"animal{a + 1}" if arms_each == 1 else f"animal{a + 1}_arm{r + 1}"
                 for a in range(animals) for r in range(arms_each)]
        ok = ok.reshape(len(ok), animals * arms_each)
    n = all_points.shape[-2]
    if points is not None and not (isinstance(points, (int, np.integer)) and 2 <= points <= n):
        raise InputError(f"--points {points!r}: must be an integer from 2 to the skeleton's {n} points")
    idx = np.round(np.linspace(0, n - 1, points or n)).astype(int)
    def block(i):
        part = np.asarray(all_points[i:i + chunk])[..., idx, :]
        return part.reshape(len(part), -1, len(idx), 2)

    xy = np.concatenate([block(i) for i in range(0, len(ok), chunk)]) \
        if len(ok) else np.zeros((0, ok.shape[1], len(idx), 2), np.float32)
    xy = np.where(ok[:, :, None, None], xy, np.nan).astype(np.float32)
    width = max(3, len(str(len(idx) - 1)))
    return Poses(xy, ok.astype(np.float32), frame, fps, [f"p{k:0{width}d}" for k in range(len(idx))], source,
                 names)


def export(npz, fmt: str, out, points: int | None = None) -> list[Path]:
    """Write skeleton ``npz`` in format ``fmt`` (one of :data:`FORMATS`) to ``out``; returns the files.

    ``out`` is the file to write; its suffix is replaced by the format's own (DeepLabCut writes
    ``.csv`` and ``.h5`` side by side). ``points`` keeps K points per curve (None: all).
    """
    if fmt not in FORMATS:
        raise InputError(f"export format {fmt!r}: must be one of {', '.join(FORMATS)}")
    poses = load_poses(npz, points)
    base = _stem(Path(out))
    try:
        base.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot write to {base.parent} ({exc.strerror}); choose another -o") from None
    paths = [base.with_name(base.name + s) for s in SUFFIXES[fmt]]
    WRITERS[fmt](poses, *paths)
    return paths


def _stem(path: Path) -> Path:
    """``path`` without any of the formats' suffixes (so ``-o x.nwb`` and ``-o x`` mean the same)."""
    for suffix in sorted({s for v in SUFFIXES.values() for s in v}, key=len, reverse=True):
        if path.name.endswith(suffix):
            return path.with_name(path.name[: -len(suffix)])
    return path


# -- DeepLabCut --------------------------------------------------------------------------------

def dlc_table(poses: Poses):
    """The DeepLabCut table: index the frame number, columns (scorer, [individuals,] bodyparts,
    coords) with coords x, y, likelihood; the individuals level only for several arms."""
    import pandas as pd

    frames, arms, k, _ = poses.xy.shape
    conf = np.broadcast_to(poses.confidence[:, :, None, None], (frames, arms, k, 1))
    values = np.concatenate([poses.xy, conf], axis=3).reshape(frames, -1)
    one = arms == 1
    levels = [[SCORER]] + ([] if one else [poses.arms]) + [poses.keypoints, ["x", "y", "likelihood"]]
    names = ["scorer"] + ([] if one else ["individuals"]) + ["bodyparts", "coords"]
    columns = pd.MultiIndex.from_product(levels, names=names)
    return pd.DataFrame(values.astype(np.float64), index=pd.Index(poses.frame), columns=columns)


def write_dlc(poses: Poses, csv_path: Path, h5_path: Path) -> None:
    """A DeepLabCut analysis CSV and HDF5 (the pandas table under key ``df_with_missing``, as
    DeepLabCut writes it)."""
    table = dlc_table(poses)
    table.to_csv(csv_path)
    table.to_hdf(h5_path, key="df_with_missing", format="table", mode="w")


# -- SLEAP ---------------------------------------------------------------------------------------

def write_sleap(poses: Poses, path: Path) -> None:
    """A SLEAP analysis HDF5 in SLEAP's own (MATLAB, column-major) axis order.

    Row k of every frame axis is video frame k (frames before the first skeletonized one are empty):
    ``tracks`` [tracks, 2, nodes, frames], ``track_occupancy`` [frames, tracks] uint8,
    ``point_scores`` [tracks, nodes, frames], ``instance_scores`` / ``tracking_scores`` [tracks, frames].
    """
    import h5py

    n_frames = int(poses.frame.max()) + 1 if len(poses.frame) else 0
    _, arms, k, _ = poses.xy.shape
    xy = np.full((n_frames, arms, k, 2), np.nan)
    conf = np.zeros((n_frames, arms))
    xy[poses.frame], conf[poses.frame] = poses.xy, poses.confidence
    point_scores = np.broadcast_to(conf[:, :, None], (n_frames, arms, k))
    edges = np.array([(i, i + 1) for i in range(k - 1)], np.int64).reshape(-1, 2)
    arrays = {
        "tracks": (xy.transpose(1, 3, 2, 0), ["track", "xy", "node", "frame"]),
        "track_occupancy": (conf.astype(np.uint8), ["frame", "track"]),
        "point_scores": (point_scores.transpose(1, 2, 0), ["track", "node", "frame"]),
        "instance_scores": (conf.T, ["track", "frame"]),
        "tracking_scores": (np.full((arms, n_frames), np.nan), ["track", "frame"]),
    }
    with h5py.File(path, "w") as f:
        for name, (data, dims) in arrays.items():
            f.create_dataset(name, data=data, compression="gzip").attrs["dims"] = json.dumps(dims)
        f["track_names"] = np.array([a.encode() for a in poses.arms])
        f["node_names"] = np.array([p.encode() for p in poses.keypoints])
        f["edge_names"] = np.array([(poses.keypoints[a].encode(), poses.keypoints[b].encode())
                                    for a, b in edges]).reshape(-1, 2)
        f["edge_inds"] = edges
        f["labels_path"], f["video_path"], f["video_ind"] = "", poses.source, 0
        f["provenance"] = json.dumps({"software": SCORER, "fps": poses.fps})
        f.attrs.update(preset="matlab", format="analysis")


# -- NWB -------------------------------------------------------------------------------------------

def nwb_keypoints(poses: Poses) -> list[str]:
    """Series names: p000 .. for one arm, arm1_p000 .. for several (NWB has no individuals)."""
    if len(poses.arms) == 1:
        return list(poses.keypoints)
    return [f"{a}_{p}" for a in poses.arms for p in poses.keypoints]


def write_nwb(poses: Poses, path: Path) -> None:
    """An NWB file with ndx-pose: processing module ``behavior`` holds ``PoseEstimation`` with one
    ``PoseEstimationSeries`` per keypoint (data [frames, 2] px, confidence [frames]) at the video's
    rate (1 Hz, i.e. time in frames, when the rate is unknown), its ``Skeleton`` and a camera."""
    import datetime

    from ndx_pose import PoseEstimation, PoseEstimationSeries, Skeleton, Skeletons
    from pynwb import NWBHDF5IO, NWBFile

    frames, arms, k, _ = poses.xy.shape
    names = nwb_keypoints(poses)
    rate = poses.fps if poses.fps > 0 else 1.0
    contiguous = len(poses.frame) < 2 or bool(np.all(np.diff(poses.frame) == 1))
    when = {"starting_time": float(poses.frame[0]) / rate, "rate": rate} if contiguous and frames else \
        {"timestamps": poses.frame / rate}
    stem = Path(poses.source).stem or "video"
    video = Path(poses.source)
    started = video.stat().st_mtime if video.is_file() else datetime.datetime.now().timestamp()
    nwb = NWBFile(session_description=f"skeletal curves of {video.name} (sss)", identifier=stem,
                  session_start_time=datetime.datetime.fromtimestamp(started, datetime.timezone.utc))
    camera = nwb.create_device(name="camera", description=f"the camera that filmed {Path(poses.source).name}")
    edges = np.array([(a * k + i, a * k + i + 1) for a in range(arms) for i in range(k - 1)],
                     np.uint8 if arms * k <= 256 else np.uint32).reshape(-1, 2)
    skeleton = Skeleton(name="skeleton", nodes=names, edges=edges)
    series = [PoseEstimationSeries(
        name=name, data=poses.xy[:, a, p].astype(np.float64), confidence=poses.confidence[:, a].astype(np.float64),
        unit="pixels", reference_frame="(0, 0) is the centre of the top-left pixel; x right, y down",
        confidence_definition="1: the frame passed every quality check of sss; 0: flagged (NaN)", **when)
        for name, (a, p) in zip(names, [(a, p) for a in range(arms) for p in range(k)])]
    pose = PoseEstimation(name="PoseEstimation", pose_estimation_series=series, skeleton=skeleton,
                          description=f"skeletal curves of {video.name}, basal to tip (Soft Skeleton Solver)",
                          device=camera,
                          source_software=SCORER)
    behavior = nwb.create_processing_module(name="behavior", description="skeletal curves (sss)")
    behavior.add(Skeletons(skeletons=[skeleton]))
    behavior.add(pose)
    with NWBHDF5IO(str(path), "w") as io:
        io.write(nwb)


# -- movement ---------------------------------------------------------------------------------

def movement_dataset(poses: Poses):
    """The ``movement`` poses dataset: ``position`` [time, space, keypoints, individuals],
    ``confidence`` [time, keypoints, individuals]; time in seconds (frames when fps is unknown)."""
    import xarray as xr

    seconds = poses.fps > 0
    attrs = {"source_software": SCORER, "ds_type": "poses", "time_unit": "seconds" if seconds else "frames",
             "source_file": poses.source}
    if seconds:
        attrs["fps"] = poses.fps
    time = poses.frame / poses.fps if seconds else poses.frame
    conf = np.broadcast_to(poses.confidence[:, None, :], (len(poses.frame), len(poses.keypoints), len(poses.arms)))
    return xr.Dataset(
        data_vars={"position": (("time", "space", "keypoints", "individuals"), poses.xy.transpose(0, 3, 2, 1)),
                   "confidence": (("time", "keypoints", "individuals"), conf.astype(np.float32))},
        coords={"time": time, "space": ["x", "y"], "keypoints": poses.keypoints, "individuals": poses.arms},
        attrs=attrs)


def write_movement(poses: Poses, path: Path) -> None:
    """The movement dataset as netCDF-4 (h5netcdf engine: HDF5 through h5py, no netCDF C library)."""
    movement_dataset(poses).to_netcdf(path, engine="h5netcdf")


WRITERS = {"dlc": write_dlc, "sleap": write_sleap, "nwb": write_nwb, "movement": write_movement}
