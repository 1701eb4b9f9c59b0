"""Frames in: video files, image folders, multi-page TIFFs and single images, streamed.

Every source yields ``(index, gray)`` pairs where ``gray`` is a uint8 [H, W] image (the chosen
colour channel, or the luminance), cropped to the region of interest when one is given.

``index`` is the frame's true position in the source, also after damaged frames:
:meth:`FrameSource.with_damaged` yields ``(index, None)`` for a frame that is in the source but
cannot be decoded, plain iteration leaves it out. An MJPEG AVI is read through its own index (one
JPEG per indexed chunk), because FFmpeg's AVI demuxer numbers the packets it finds: after a damaged
stretch it resynchronises on the next chunk header, and everything after is numbered too low. Other
videos go through FFmpeg; after a frame it cannot decode, the stream's timestamp says where it goes
on (exact in containers with timestamps: mkv, mp4, mov).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Iterator

import cv2
import numpy as np

from ..errors import InputError
from ..params import IMAGE_SUFFIXES
from .avi import avi_mjpeg_index, indexed_jpeg_frames

#: "auto" reads the grey level wherever the run has not resolved it (sss.run.choice.resolve_channel)
CHANNELS = {"gray": None, "auto": None, "blue": 0, "green": 1, "red": 2, "bgr": "all three (colour frames)"}
#: frame count of a stream that does not report one (raw MJPEG, some network streams)
UNKNOWN_COUNT = 2**62
#: consecutive unreadable frames after which an FFmpeg stream counts as ended
MAX_FAILED_RUN = 32


@dataclass
class FrameSource:
    """A stream of grayscale frames.

    Attributes
    ----------
    path : the file or folder read.
    fps : frames per second (0.0 when the source does not say, e.g. an image folder).
    n_frames : number of frames the source reports (may be an estimate for some video codecs; the
        entries of its index for an MJPEG AVI; UNKNOWN_COUNT for a raw stream).
    shape : (H, W) of the frames as yielded (after the region of interest).
    decoded, damaged, last_index : frames decoded, frames that would not decode, and the last index
        of the latest iteration (see :meth:`report` and :meth:`cut_short`).
    """

    path: Path
    fps: float
    n_frames: int
    shape: tuple[int, int]
    start: int
    stop: int
    roi: tuple[int, int, int, int] | None
    channel: str

    decoded: int = 0
    damaged: int = 0
    last_index: int | None = None

    def __iter__(self) -> Iterator[tuple[int, np.ndarray]]:
        return ((index, gray) for index, gray in self.with_damaged() if gray is not None)

    def with_damaged(self) -> Iterator[tuple[int, np.ndarray | None]]:
        """Like iteration, plus ``(index, None)`` for each frame of the source that cannot be decoded.

        Counts what it yields in ``decoded``, ``damaged`` and ``last_index`` (see :meth:`report`)."""
        self.decoded, self.damaged, self.last_index = 0, 0, None
        for index, frame in _raw_frames(self.path, self.start, self.stop, keep_damaged=True):
            self.last_index = index
            if frame is None:
                self.damaged += 1
                yield index, None
            else:
                self.decoded += 1
                yield index, _prepare(frame, self.roi, self.channel)

    def picked(self, wanted) -> Iterator[tuple[int, np.ndarray | None]]:
        """:meth:`with_damaged` restricted to the indices in the set ``wanted``, in one pass: a video's
        other frames are only decoded (``grab``), not converted, so the frames yielded are those a
        full pass gives."""
        self.decoded, self.damaged, self.last_index = 0, 0, None
        for index, frame in _raw_frames(self.path, self.start, self.stop, keep_damaged=True, wanted=wanted):
            self.last_index = index
            if frame is None:
                self.damaged += 1
                yield index, None
            elif index in wanted:
                self.decoded += 1
                yield index, _prepare(frame, self.roi, self.channel)

    def __len__(self) -> int:
        return max(0, min(self.stop, self.n_frames) - self.start)

    @property
    def count_known(self) -> bool:
        """Whether the source says how many frames it holds (a raw stream does not)."""
        return self.n_frames < UNKNOWN_COUNT

    def cut_short(self) -> bool:
        """After iterating: the source ended before the frames its container reports (a cut file)."""
        end = min(self.stop, self.n_frames)
        return self.count_known and (self.last_index is None or self.last_index + 1 < end)

    def report(self) -> dict:
        """After iterating: frames_reported (the container's count, None when it has none),
        frames_decoded and frames_damaged (decode_failed rows) in the range iterated."""
        return {"frames_reported": int(self.n_frames) if self.count_known else None,
                "frames_decoded": self.decoded, "frames_damaged": self.damaged}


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
    if start >= n_frames:
        raise InputError(f"the frame range starts at frame {start}, after the last frame: {path} has "
                         f"{n_frames} frames (0:{n_frames})")
    first = next(iter(_raw_frames(path, start, stop)), None)
    if first is None:
        raise InputError(f"could not decode any frame of {path} in the frame range {start}:"
                         f"{stop if stop < UNKNOWN_COUNT else ''} (is it a video OpenCV can read? "
                         f"does it have more than {start} frames?)")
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
    index = avi_mjpeg_index(path)
    if index is not None:
        return fps, len(index)
    # Some containers do not report a count; stream until the decoder stops.
    return fps, count if count > 0 else UNKNOWN_COUNT


def _raw_frames(path: Path, start: int, stop: int, keep_damaged: bool = False, wanted=None):
    """(true index, frame as read) of frames [start, stop); frame None for a damaged frame,
    which is left out unless ``keep_damaged``. ``wanted``: a set of indices; a video's other frames
    are decoded but neither converted nor yielded (other sources yield every frame)."""
    for index, frame in _source_frames(path, start, stop, wanted):
        if frame is not None or keep_damaged:
            yield index, frame


def _source_frames(path: Path, start: int, stop: int, wanted=None) -> Iterator[tuple[int, np.ndarray | None]]:
    if path.is_dir():
        files = _image_files(path)
        yield from _sequence([partial(_read_image, f, must=False) for f in files], start, stop,
                             [f"image {f}" for f in files], f"the folder's first image {files[0].name}")
    elif _is_multipage_tiff(path):
        pages = range(cv2.imcount(str(path)))
        yield from _sequence([partial(_tiff_page, path, k) for k in pages], start, stop,
                             [f"page {k} of {path}" for k in pages], "its first page")
    elif path.suffix.lower() in IMAGE_SUFFIXES:
        if start == 0:
            yield 0, _read_image(path)
    else:
        index = avi_mjpeg_index(path)
        yield from (indexed_jpeg_frames(path, index, start, stop) if index is not None
                    else _video_frames(path, start, stop, wanted))


def _sequence(readers, start: int, stop: int, names: list[str], first_name: str):
    """Frames [start, stop) of an image sequence (``readers[k]()`` gives frame k, None when it is
    unreadable); a frame whose size differs from the first readable frame's is an InputError."""
    size = None
    for k in range(start, min(stop, len(readers))):
        image = readers[k]()
        if image is not None:
            size = size or next(im.shape[:2] for im in (read() for read in readers) if im is not None)
            _check_same_size(image, size, names[k], first_name)
        yield k, image


def _tiff_page(path: Path, page: int) -> np.ndarray | None:
    ok, pages = cv2.imreadmulti(str(path), start=page, count=1, flags=cv2.IMREAD_UNCHANGED)
    return pages[0] if ok and pages else None


def _check_same_size(image: np.ndarray, size: tuple[int, int], what: str, reference: str) -> None:
    if image.shape[:2] != tuple(size):
        (h, w), (H, W) = image.shape[:2], size
        raise InputError(f"{what} is {w}x{h} px but {reference} is {W}x{H}: every frame of a sequence "
                         "must have the same size (resize or remove it)")


def _capture(path: Path):
    # FFmpeg only: OpenCV's fallback AVI parser prints raw messages on stderr for broken files
    return cv2.VideoCapture(str(path), cv2.CAP_FFMPEG)


def _video_frames(path: Path, start: int, stop: int, wanted=None):
    """Frames [start, stop) through FFmpeg; (index, None) for a frame it could not decode in the middle.

    A stream that cannot seek (a raw MJPEG stream) is read from its start and the frames before
    ``start`` are discarded, so the indices stay true. ``wanted``: a set of indices; the other frames
    are grabbed (decoded) but not retrieved (converted) nor yielded (``read`` is ``grab`` then
    ``retrieve``, so the frames yielded are the same)."""
    cap = _capture(path)
    try:
        if start and not _seek(cap, start):
            cap.release()
            cap = _capture(path)
            if _discard(cap, start) < start:
                return  # the stream ends before ``start``
        fps = cap.get(cv2.CAP_PROP_FPS) or 0.0
        index, failed = start, []
        while index < stop and len(failed) < MAX_FAILED_RUN:
            if wanted is None:
                ok, frame = cap.read()
            else:
                ok, frame = cap.grab(), None
            if not ok:
                failed.append(index)
                index += 1
                continue
            if failed and fps > 0:  # where the stream resumes, from its timestamp
                index = max(index, int(round(cap.get(cv2.CAP_PROP_POS_MSEC) * fps / 1000)))
                failed += range(failed[-1] + 1, min(index, stop))
            if wanted is not None and index in wanted and index < stop:
                ok, frame = cap.retrieve()
                if not ok:  # as read() would have said
                    failed.append(index)
                    index += 1
                    continue
            yield from ((k, None) for k in failed)
            failed = []
            if index < stop and frame is not None:
                yield index, frame
            index += 1
    finally:
        cap.release()


def _seek(cap, start: int) -> bool:
    """Seek to frame ``start``; False when the stream does not move there (it cannot seek)."""
    return cap.set(cv2.CAP_PROP_POS_FRAMES, start) and int(cap.get(cv2.CAP_PROP_POS_FRAMES)) == start


def _discard(cap, count: int) -> int:
    """Read and drop up to ``count`` frames; returns how many the stream had."""
    done, failed = 0, 0
    while done < count and failed < MAX_FAILED_RUN:
        if cap.grab():
            done, failed = done + 1 + failed, 0
        else:
            failed += 1
    return done


# -- MJPEG AVI through its own index ----------------------------------------------------------------


def _read_image(file: Path, must: bool = True) -> np.ndarray | None:
    """The image as stored; an unreadable file raises InputError, or gives None unless ``must``."""
    image = cv2.imread(str(file), cv2.IMREAD_UNCHANGED)
    if image is None and must:
        raise InputError(f"cannot read image {file} (corrupt or unsupported format)")
    return image


def _prepare(frame: np.ndarray, roi, channel: str) -> np.ndarray:
    """Crop, pick the channel and bring the frame to uint8 [H, W] (channel "bgr": [H, W, 3])."""
    if roi is not None:
        x, y, w, h = roi
        frame = frame[y:y + h, x:x + w]
    if frame.ndim == 3 and frame.shape[2] == 4:
        frame = frame[:, :, :3]
    return in_channel(frame, channel)


def in_channel(frame: np.ndarray, channel: str) -> np.ndarray:
    """``frame`` (grey, or BGR) as uint8 in ``channel`` (one of CHANNELS: [H, W], "bgr" [H, W, 3])."""
    if channel == "bgr":
        frame = frame if frame.ndim == 3 else cv2.cvtColor(_to_uint8(frame), cv2.COLOR_GRAY2BGR)
    elif frame.ndim == 3:
        index = CHANNELS[channel]
        frame = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY) if index is None else frame[:, :, index]
    return np.ascontiguousarray(_to_uint8(frame))


def _to_uint8(frame: np.ndarray) -> np.ndarray:
    """uint8 as it is; other depths stretched over their finite range (NaN and inf count as 0 and as
    the range's ends, so one hot or broken pixel does not blank the frame)."""
    if frame.dtype == np.uint8:
        return frame
    frame = frame.astype(np.float64)
    finite = np.isfinite(frame)
    if not finite.any():
        return np.zeros(frame.shape, np.uint8)
    low, high = float(frame[finite].min()), float(frame[finite].max())
    frame = np.nan_to_num(frame, nan=low, posinf=high, neginf=low)
    return np.round(255 * (frame - low) / max(high - low, 1e-12)).astype(np.uint8)
