"""The sequential video driver: frames streamed from the source (decoded in a background thread)
through one :class:`sss.track.Tracker`, each frame's record written as it comes, and what was
computed kept when a run stops part-way."""
from __future__ import annotations

import time
from collections import deque
from dataclasses import asdict
from pathlib import Path

import cv2
import numpy as np

from ..errors import InputError
from ..io.output import SkeletonWriter, signals_held
from ..io.tracks import read_track
from ..io.video import open_frames
from ..params import SkeletonParams
from ..segment import LightBackground, MedianBackground, Mog2Background
from ..segment.background import OFFSET
from ..track import Tracker
from ..track.faint_end import TAPER_FRAMES
from .temporal import sample_frames, temporal_background

#: frames a median or MOG2 background is made from
BACKGROUND_SAMPLE = 50
#: thresholds whose levels come from the floor's noise (a background's difference is offset for them)
NOISE_THRESHOLDS = ("hysteresis", "adaptive", "auto")


def track_range(source, params, start, stop, outdir, background, progress=True, preview=True,
                final=False, counter=None, should_stop=None, notes=None):
    """Track frames [start, stop) into ``outdir``; returns a summary dict (params, records, raw, dir,
    complete, error).

    ``final``: write skeleton.npz, also when an error or a KeyboardInterrupt stops the run (raised
    after writing). Otherwise (a chunk of a parallel run) keep the raw curves and the records, and
    return what was computed with the exception that stopped it in ``error``. ``should_stop()`` is
    asked before every frame: True ends the range early (``complete`` false). ``notes``: what else the
    written ``params`` record (e.g. the automatic segmentation's choice and evidence).
    """
    from tqdm import tqdm

    params = SkeletonParams.from_dict({**asdict(params), "frames": (start, stop)})
    frames = open_frames(source, params.roi, params.frames, frame_channel(params))
    masks = MaskReader(params.masks, frames, params) if params.masks else None
    track = read_track(params.basal_track, params.track_point, params.track_min_confidence) \
        if params.resolved_mode() == "track" else None
    tracker = Tracker(params, track, background)
    writer = SkeletonWriter(outdir, params.arms, params.n_points)
    first, complete, error = None, False, None
    opening = OpeningFrames(tracker.floor, params.max_extension)

    def write(index, result, gray):
        nonlocal first
        writer.add(index, result)
        if first is None and gray is not None:
            first = (gray, result)
            if preview:
                from ..plots.preview import save_preview
                save_preview(Path(outdir) / "preview.png", *first)
        if counter is not None and len(writer.records) % 25 == 0:
            with counter.get_lock():
                counter.value += 25

    def write_ready():
        """The frames the opening has ready, in order: each is written and leaves the queue with
        signals held, so a run stopped in this loop writes the rest in ``finally`` (not after a write
        that failed part-way, a full disk: nothing more can be added then)."""
        while opening.ready:
            with signals_held():
                write(*opening.ready.popleft())

    threads = one_opencv_thread()
    try:
        bar = tqdm(frames.with_damaged(), total=len(frames), unit="frame", mininterval=1.0, desc="skeletonize",
                   disable=not progress or len(frames) < 200)
        for index, gray in prefetch(bar):
            if should_stop is not None and should_stop():
                break
            tick = time.perf_counter()
            # a frame in the source that does not decode keeps its row (and the numbering)
            given = None if masks is None or gray is None else masks.get(index)
            if gray is None:
                result = tracker.flagged(["decode_failed"])
            elif masks is not None and given is None:
                result = tracker.flagged(["mask_missing"])
            else:
                result = tracker(gray, index, given)
            result.ms = 1e3 * (time.perf_counter() - tick)
            opening.add(index, result, gray)
            write_ready()
        else:
            complete = True
    except BaseException as exc:
        if final:
            raise
        error = exc
    finally:
        try:
            if not writer.broken:  # the run ended or stopped between two frames' writes
                opening.release()
                write_ready()
        finally:
            cv2.setNumThreads(threads)
            used = asdict(params)
            used.update(tracker.start_points or {}, basal_mode=tracker.mode, polarity=tracker.polarity,
                        source=str(source), complete=complete and not frames.cut_short(), **frames.report(),
                        **(notes or {}))
            summary = {"params": used, "records": writer.records, "raw": writer.raw_path, "dir": Path(outdir),
                       "complete": complete, "error": error}
            if final:
                summary["path"] = writer.close(frames.fps, used)
            else:
                writer.close_files()
    if first is None and complete:
        summary.update(complete=False, error=InputError(f"no frame of {source} could be read in the "
                                                        f"range {start}:{stop}"))
        if final:
            raise summary["error"]
    return summary


class OpeningFrames:
    """The results of a run's first frames, held until the check of a faint end against the floor
    can judge them with the frames after them (:meth:`sss.track.faint_end.FaintFloor.judge_opening`):
    a tail a few noise sigmas out of the floor that one frame's check does not see is missed on most
    frames where the mask ends at the same place, and the first frames have no recent ones to be
    judged with. At most TAPER_FRAMES frames are held (the frames flagged for another reason are not
    checked); nothing is held where the floor traces the faint end, or there is none. ``ready``: the
    (index, result, grey frame) of the frames to be written, in order."""

    def __init__(self, floor, reach: float):
        self.floor = floor if floor is not None and not floor.trace else None
        self.reach, self.held, self.ready = reach, [], deque()

    def add(self, index: int, result, gray) -> None:
        """A frame's result: ready at once, or held until the first frames can be judged."""
        if self.floor is None:
            self.ready.append((index, result, gray))
            return
        self.held.append((index, result, gray))
        if self.floor.can_judge_the_opening() or len(self.held) >= TAPER_FRAMES:  # (memory bounded)
            self.release()

    def release(self) -> None:
        """The frames held judged with those checked since, and made ready; nothing is held after."""
        if self.floor is not None:
            self.floor.judge_opening([result for _, result, _ in self.held], self.reach)
        self.ready.extend(self.held)
        self.held, self.floor = [], None


def one_opencv_thread() -> int:
    """OpenCV's functions on one thread while frames are tracked (returns the number it had): a
    frame's arrays are small, the decoding thread and the other chunks' processes have the other
    cores, and OpenCV's pool on top of them only adds hand-offs. The same numbers either way."""
    threads = cv2.getNumThreads()
    cv2.setNumThreads(1)
    return threads


def frame_channel(params: SkeletonParams) -> str:
    """The channel to read frames in: colour ("bgr") when a colour option needs it."""
    return "bgr" if params.colour_range or params.remove_colour else params.channel


class MaskReader:
    """External masks (a video, image folder or TIFF of binary masks, one per frame) read in step
    with the frames: ``get(index)`` is the mask of frame ``index`` (None when the masks end first)."""

    def __init__(self, path, frames, params: SkeletonParams):
        self.source = open_frames(path, params.roi, (frames.start, frames.stop))
        if self.source.shape != tuple(frames.shape[:2]):
            raise InputError(f"the masks in {path} are {self.source.shape[1]}x{self.source.shape[0]} px but the "
                             f"frames are {frames.shape[1]}x{frames.shape[0]}; give one mask per frame, same size")
        self.stream = iter(self.source)
        self.current = (-1, None)

    def get(self, index: int):
        while self.current[0] < index:
            self.current = next(self.stream, (np.inf, None))
        return self.current[1] if self.current[0] == index else None


def background_model(params: SkeletonParams, source):
    """The background model of ``params.background`` (None for "none"): a median image or MOG2 primed
    on BACKGROUND_SAMPLE frames spread over the video, or the user's background image. Only frames
    that decode are sampled: when a cut or damaged file holds fewer frames than its container says,
    the sample is taken from the frames it does hold."""
    if params.background == "none":
        return None
    if params.background == "temporal":
        return temporal_background(params, source)
    frames = open_frames(source, params.roi, params.frames, params.channel)
    # blurred as the frames are; offset for the thresholds that measure the floor's noise
    match = {"presmooth": params.presmooth, "offset": OFFSET if params.threshold in NOISE_THRESHOLDS else 0}
    if params.background not in ("median", "mog2", "light"):
        return MedianBackground.from_file(params.background, frames.shape, **match)
    sample = sample_frames(source, params, BACKGROUND_SAMPLE, params.frames)
    if not sample:
        raise InputError(f"no frame of {source} decodes, so no {params.background} background can be made")
    if params.background == "mog2":
        return Mog2Background(sample)
    return (MedianBackground if params.background == "median" else LightBackground)(sample, **match)


def prefetch(iterable, depth: int = 8):
    """Iterate in a background thread, so decoding (OpenCV releases the GIL) overlaps the solve."""
    import queue
    import threading

    q: queue.Queue = queue.Queue(maxsize=depth)
    done, stop = object(), threading.Event()

    def worker():
        try:
            for item in iterable:
                if stop.is_set():
                    return
                q.put(item)
        except BaseException as exc:  # handed to the consumer
            q.put(exc)
        q.put(done)

    thread = threading.Thread(target=worker, daemon=True)
    thread.start()
    try:
        while (item := q.get()) is not done:
            if isinstance(item, BaseException):
                raise item
            yield item
    finally:
        stop.set()
        while thread.is_alive():  # let the reader see the stop and release the video
            try:
                q.get(timeout=0.1)
            except queue.Empty:
                pass
