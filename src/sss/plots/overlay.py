"""Overlay videos: the skeleton of every frame drawn on the video (the paper's supplementary videos)."""
from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from ..io.video import open_frames
from ..track import FrameResult
from .animals import draw_animals
from .preview import draw_skeleton


def frame_result(skeleton: dict, k: int) -> FrameResult:
    """The FrameResult of row ``k`` of a skeleton.npz dict (for :func:`draw_skeleton`)."""
    ok = skeleton["ok"][k]
    return FrameResult(skeleton["points"][k], skeleton["basal"][k], skeleton["tips"][k],
                       [[] if good else ["flagged"] for good in ok], np.zeros(len(ok)), 0, 0.0)


def overlay_frames(video, skeleton: dict, max_frames: int | None = None, scale: int = 2):
    """Yield BGR frames of ``video`` with the skeleton rows of ``skeleton`` drawn (flagged arms dimmed;
    several animals each in its colour and numbered)."""
    rows = {int(f): k for k, f in enumerate(skeleton["frame"])}
    if not rows:
        return
    first, last = min(rows), max(rows) + 1
    stop = last if max_frames is None else min(last, first + max_frames)
    params = skeleton.get("params") or {}
    roi, channel = params.get("roi"), params.get("channel", "gray")
    for index, gray in open_frames(video, roi, (first, stop), channel):
        if index not in rows:
            continue
        k = rows[index]
        if skeleton["points"].ndim == 5:  # several animals: each in its colour with its number
            image, ok = draw_animals(gray, None, skeleton["points"][k], skeleton["ok"][k], scale), skeleton["ok"][k]
        else:
            result = frame_result(skeleton, k)
            image, ok = draw_skeleton(gray, result, scale), result.ok
        if not ok.all():
            cv2.putText(image, "flagged", (4, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 255), 1, cv2.LINE_AA)
        cv2.putText(image, str(index), (4, image.shape[0] - 5), cv2.FONT_HERSHEY_SIMPLEX, 0.4,
                    (255, 255, 255), 1, cv2.LINE_AA)
        yield image


def write_overlay(videos, skeletons, out, max_frames: int | None = None, scale: int = 2) -> int:
    """Write an mp4 of the videos (one per view, side by side) with their skeletons drawn.

    Parameters
    ----------
    videos : list of video paths (one per camera view).
    skeletons : list of skeleton.npz paths, one per video.
    out : output .mp4 path.
    max_frames : draw only the first frames (None: all).
    scale : integer upscaling (small frames are hard to see otherwise).

    Returns
    -------
    Number of frames written.
    """
    from ..io.skeleton_file import load_skeleton

    data = [load_skeleton(s) for s in skeletons]
    fps = float(data[0]["fps"]) or 15.0
    streams = [overlay_frames(v, d, max_frames, scale) for v, d in zip(videos, data)]
    writer, count = None, 0
    try:
        for images in zip(*streams):
            h = max(i.shape[0] for i in images)
            image = np.hstack([np.pad(i, ((0, h - i.shape[0]), (0, 0), (0, 0))) for i in images])
            image = image[: image.shape[0] // 2 * 2, : image.shape[1] // 2 * 2]  # even size for codecs
            if writer is None:
                Path(out).parent.mkdir(parents=True, exist_ok=True)
                writer = cv2.VideoWriter(str(out), cv2.VideoWriter_fourcc(*"mp4v"), fps,
                                         (image.shape[1], image.shape[0]))
                if not writer.isOpened():
                    raise RuntimeError(f"OpenCV cannot write {out} (mp4v)")
            writer.write(np.ascontiguousarray(image))
            count += 1
    finally:
        if writer is not None:
            writer.release()
    if count == 0:
        raise RuntimeError(f"no frame to draw for {out}")
    return count
