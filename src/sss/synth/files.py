"""Files of a synthetic case: the video (streamed, frame by frame), compressed arrays, the ground
truth and the metadata that tells the skeletonizer what to expect."""
from __future__ import annotations

import json
import zipfile
from dataclasses import asdict, is_dataclass
from pathlib import Path

import cv2
import numpy as np


class VideoWriter:
    """Grayscale video writer (mp4 'mp4v', falling back to avi 'MJPG'); a context manager.

    Parameters
    ----------
    path : str or Path
        Requested file; the file actually written is ``self.path`` (suffix ``.avi`` on fallback).
    fps : float
    frame_size : (W, H)

    On close, the frame count OpenCV reads back from the file is checked against the frames written.
    """

    def __init__(self, path, fps: float, frame_size: tuple[int, int]):
        self.frame_size = (int(frame_size[0]), int(frame_size[1]))
        self.fps = float(fps)
        self.count = 0
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tried = []
        for p, code in ((path.with_suffix(".mp4"), "mp4v"), (path.with_suffix(".avi"), "MJPG")):
            w = cv2.VideoWriter(str(p), cv2.VideoWriter_fourcc(*code), self.fps, self.frame_size, True)
            if w.isOpened():
                self.path, self._w = p, w
                break
            tried.append(f"{p.name} ({code})")
        else:
            raise RuntimeError(f"OpenCV cannot open a video writer for {', '.join(tried)}; "
                               "install an OpenCV build with FFmpeg (opencv-python-headless)")

    def write(self, gray: np.ndarray) -> None:
        """Append one frame, uint8 [H, W]."""
        if gray.shape != (self.frame_size[1], self.frame_size[0]) or gray.dtype != np.uint8:
            raise ValueError(f"frame must be uint8 {(self.frame_size[1], self.frame_size[0])}, "
                             f"got {gray.dtype} {gray.shape}")
        self._w.write(cv2.cvtColor(gray, cv2.COLOR_GRAY2BGR))
        self.count += 1

    def close(self) -> None:
        if self._w is None:
            return
        self._w.release()
        self._w = None
        cap = cv2.VideoCapture(str(self.path))
        n = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
        cap.release()
        if n != self.count:
            raise RuntimeError(f"{self.path}: wrote {self.count} frames but OpenCV reads back {n}")

    def __enter__(self) -> "VideoWriter":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close()
        elif self._w is not None:
            self._w.release()
            self._w = None


def save_npz(path, compress: bool = True, **arrays) -> None:
    """``np.savez`` with fixed zip timestamps, so equal arrays give byte-identical files."""
    mode = zipfile.ZIP_DEFLATED if compress else zipfile.ZIP_STORED
    with zipfile.ZipFile(path, "w", compression=mode, compresslevel=1 if compress else None) as zf:
        for name, arr in arrays.items():
            info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = mode
            info._compresslevel = 1 if compress else None  # ZipInfo has no public setter before 3.13
            with zf.open(info, "w", force_zip64=True) as f:
                np.lib.format.write_array(f, np.asanyarray(arr), allow_pickle=False)


def save_truth(path, centerlines: np.ndarray, radius: np.ndarray, basal: np.ndarray, fps: float) -> None:
    """Write ``truth.npz`` as ``docs/formats.md`` specifies.

    Parameters
    ----------
    centerlines : [frames, arms, M, 2] (or [frames, M, 2] for one arm), x, y px, basal to tip.
    radius : [frames, arms, M] (or [frames, M]; or [arms, M] / [M], repeated over frames), px.
    basal : [frames, 2], px.
    fps : float.
    """
    c = np.asarray(centerlines, np.float32)
    if c.ndim == 3:
        c = c[:, None]
    r = np.asarray(radius, np.float32)
    if r.ndim == c.ndim - 2 and r.shape[0] == c.shape[0] and c.shape[1] == 1:
        r = r[:, None]
    r = np.ascontiguousarray(np.broadcast_to(r, c.shape[:3]))
    b = np.asarray(basal, np.float32).reshape(c.shape[0], 2)
    save_npz(path, centerlines=c, radius=r, basal=b, fps=np.float64(fps))


def jsonable(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    if is_dataclass(o):  # a Style
        return asdict(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def write_meta(path, meta: dict) -> None:
    """Write ``meta.json`` (indented, NumPy scalars/arrays and Style converted)."""
    Path(path).write_text(json.dumps(meta, indent=2, default=jsonable) + "\n")


def read_video(path) -> np.ndarray:
    """All frames of a video as uint8 [frames, H, W] (first channel). For tests and checks."""
    cap = cv2.VideoCapture(str(path))
    out = []
    while True:
        ok, f = cap.read()
        if not ok:
            break
        out.append(f[..., 0] if f.ndim == 3 else f)
    cap.release()
    return np.array(out)
