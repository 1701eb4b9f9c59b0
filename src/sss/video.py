"""Frames in: video files, image folders, multi-page TIFFs and single images, streamed.

Every source yields ``(index, gray)`` pairs where ``gray`` is a uint8 [H, W] image (the chosen
colour channel, or the luminance), cropped to the region of interest when one is given.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

import cv2
import numpy as np

from .errors import InputError

IMAGE_SUFFIXES = {".png", ".tif", ".tiff", ".jpg", ".jpeg", ".bmp", ".pgm"}
CHANNELS = {"gray": None, "blue": 0, "green": 1, "red": 2}


@dataclass
class FrameSource:
    """A stream of grayscale frames.

    Attributes
    ----------
    path : the file or folder read.
    fps : frames per second (0.0 when the source does not say, e.g. an image folder).
    n_frames : number of frames the source reports (may be an estimate for some video codecs).
    shape : (H, W) of the frames as yielded (after the region of interest).
    """

    path: Path
    fps: float
    n_frames: int
    shape: tuple[int, int]
    start: int
    stop: int
    roi: tuple[int, int, int, int] | None
    channel: str

    def __iter__(self) -> Iterator[tuple[int, np.ndarray]]:
        for index, frame in _raw_frames(self.path, self.start, self.stop):
            yield index, _prepare(frame, self.roi, self.channel)

    def __len__(self) -> int:
        return max(0, min(self.stop, self.n_frames) - self.start)


def open_frames(path, roi=None, frames=None, channel="gray") -> FrameSource:
    """Open a video, an image folder, a multi-page TIFF or a single image as a frame stream.

    Parameters
    ----------
    path : file or folder.
    roi : optional (x, y, w, h) region of interest in pixels.
    frames : optional (start, stop) frame range, stop exclusive (None for the end).
    channel : "gray" (luminance), "blue", "green" or "red".

    Raises
    ------
    InputError
        When the path does not exist, holds no readable frame, or a parameter is invalid.
    """
    path = Path(path)
    if not path.exists():
        raise InputError(f"input not found: {path} (check the path; a video file, an image folder or an image)")
    if channel not in CHANNELS:
        raise InputError(f"channel must be one of {sorted(CHANNELS)}, got {channel!r}")
    fps, n_frames = _probe(path)
    start, stop = _frame_range(frames, n_frames)
    first = next(iter(_raw_frames(path, start, start + 1)), None)
    if first is None:
        raise InputError(f"could not decode any frame of {path} from frame {start} "
                         "(is it a video OpenCV can read, and is the frame range inside it?)")
    _, first_frame = first
    if roi is not None:
        roi = _check_roi(roi, first_frame.shape[:2])
    shape = _prepare(first_frame, roi, channel).shape
    return FrameSource(path, fps, n_frames, shape, start, stop, roi, channel)


def _frame_range(frames, n_frames):
    if frames is None:
        return 0, n_frames
    start, stop = frames
    start = 0 if start is None else int(start)
    stop = n_frames if stop is None else int(stop)
    if start < 0 or stop <= start:
        raise InputError(f"frame range {start}:{stop} is empty or negative; give START:STOP with START < STOP")
    return start, min(stop, n_frames)


def _check_roi(roi, shape):
    x, y, w, h = (int(v) for v in roi)
    H, W = shape
    if w <= 0 or h <= 0 or x < 0 or y < 0 or x + w > W or y + h > H:
        raise InputError(f"region of interest {roi} (x, y, w, h) does not fit in the {W}x{H} frame")
    return x, y, w, h


def _image_files(folder: Path) -> list[Path]:
    return sorted(p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)


def _is_multipage_tiff(path: Path) -> bool:
    return path.suffix.lower() in {".tif", ".tiff"}


def _probe(path: Path) -> tuple[float, int]:
    """Frames per second and frame count of a source."""
    if path.is_dir():
        files = _image_files(path)
        if not files:
            raise InputError(f"folder {path} holds no image (png, tif, jpg, bmp)")
        return 0.0, len(files)
    if _is_multipage_tiff(path):
        return 0.0, cv2.imcount(str(path))
    if path.suffix.lower() in IMAGE_SUFFIXES:
        return 0.0, 1
    cap = _capture(path)
    try:
        if not cap.isOpened():
            raise InputError(f"cannot open video {path}: not a video OpenCV can decode (corrupt or unknown codec?)")
        fps = float(cap.get(cv2.CAP_PROP_FPS) or 0.0)
        count = int(cap.get(cv2.CAP_PROP_FRAME_COUNT) or 0)
    finally:
        cap.release()
    # Some containers do not report a count; stream until the decoder stops.
    return fps, count if count > 0 else 2**62


def _raw_frames(path: Path, start: int, stop: int) -> Iterator[tuple[int, np.ndarray]]:
    if path.is_dir():
        for index, file in enumerate(_image_files(path)[start:stop], start):
            yield index, _read_image(file)
    elif _is_multipage_tiff(path):
        for index in range(start, stop):
            ok, pages = cv2.imreadmulti(str(path), start=index, count=1, flags=cv2.IMREAD_UNCHANGED)
            if not ok or not pages:
                raise InputError(f"cannot read page {index} of {path}")
            yield index, pages[0]
    elif path.suffix.lower() in IMAGE_SUFFIXES:
        if start == 0:
            yield 0, _read_image(path)
    else:
        yield from _video_frames(path, start, stop)


def _capture(path: Path):
    # FFmpeg only: OpenCV's fallback AVI parser prints raw messages on stderr for broken files
    return cv2.VideoCapture(str(path), cv2.CAP_FFMPEG)


def _video_frames(path: Path, start: int, stop: int):
    cap = _capture(path)
    try:
        if start:
            cap.set(cv2.CAP_PROP_POS_FRAMES, start)
        for index in range(start, stop):
            ok, frame = cap.read()
            if not ok:
                return
            yield index, frame
    finally:
        cap.release()


def _read_image(file: Path) -> np.ndarray:
    image = cv2.imread(str(file), cv2.IMREAD_UNCHANGED)
    if image is None:
        raise InputError(f"cannot read image {file} (corrupt or unsupported format)")
    return image


def _prepare(frame: np.ndarray, roi, channel: str) -> np.ndarray:
    """Crop, pick the channel and bring the frame to uint8 [H, W]."""
    if roi is not None:
        x, y, w, h = roi
        frame = frame[y:y + h, x:x + w]
    if frame.ndim == 3:
        if frame.shape[2] == 4:
            frame = frame[:, :, :3]
        index = CHANNELS[channel]
        frame = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY) if index is None else frame[:, :, index]
    if frame.dtype != np.uint8:
        frame = cv2.normalize(frame, None, 0, 255, cv2.NORM_MINMAX).astype(np.uint8)
    return np.ascontiguousarray(frame)
