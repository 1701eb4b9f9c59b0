"""The frames a background model is made from, and the temporal background of a run
(``background: temporal``): the floor seen through the animals, made from frames spread over the
whole recording (:class:`sss.segment.background.TemporalBackground`).

Memory stays bounded: a sample of frames is read (each on its own, so a cut file gives the frames it
holds), never the whole video. A video of fewer than MIN_FRAMES frames (a single image, a short clip)
has no temporal background: the floor cannot be told from a resting animal there. It is asked for
explicitly; ``threshold: auto`` does not choose it (on the dish it put 13 of 15 tail ends right, but
on the free larva and short excerpts the adaptive threshold on the subtracted frames overshoots tail
ends the default gets right; README, the exceptions to the defaults).
"""
from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..io.video import open_frames
from ..segment.background import TemporalBackground
from ..segment.threshold import auto_polarity

#: frames the temporal background is made from (spread over the video), at most TEMPORAL_BYTES of them
TEMPORAL_SAMPLE, TEMPORAL_BYTES = 60, 64 * 2**20
#: fewer frames than this: no temporal background
MIN_FRAMES = 10


def sample_frames(source, params, count: int | None = None, frame_range=None) -> list[np.ndarray]:
    """Up to ``count`` grey frames spread evenly over ``frame_range`` (None: the whole recording),
    those that decode: when a cut or damaged file holds fewer frames than its container says, every
    k-th of the frames it does hold. ``count`` None: TEMPORAL_SAMPLE, fewer for frames so large that
    they would hold more than TEMPORAL_BYTES."""
    frames = open_frames(source, params.roi, frame_range, params.channel)
    if count is None:
        count = int(np.clip(TEMPORAL_BYTES // max(frames.shape[0] * frames.shape[1], 1), MIN_FRAMES, TEMPORAL_SAMPLE))
    n = min(len(frames), 10**6)
    picks = np.unique(np.linspace(frames.start, frames.start + max(n, 1) - 1, count).astype(int))
    out = []
    for pick in picks:
        try:
            out += [gray for _, gray in open_frames(source, params.roi, (int(pick), int(pick) + 1), params.channel)]
        except InputError:  # announced by the container, not held by the file
            continue
    if len(out) < len(picks) / 2:  # the file ends early: every k-th of the frames it holds
        step = max(1, n // count)
        out = [gray for k, (_, gray) in enumerate(frames) if k % step == 0][:count]
    return out


def temporal_background(params, source, polarity: str | None = None) -> TemporalBackground:
    """The temporal background of ``source`` for ``params`` (its presmooth; the body's polarity from
    ``polarity``, else ``params.polarity``, else the first frame's), from the whole recording, so an
    excerpt (``params.frames``) sees the same floor. An InputError when the video has fewer than
    MIN_FRAMES frames that decode."""
    frames = sample_frames(source, params)
    if len(frames) < MIN_FRAMES:
        raise InputError(f"a temporal background needs at least {MIN_FRAMES} frames that decode; {source} has "
                         f"{len(frames)} (use --background none or median, or a background image)")
    polarity = polarity if polarity in ("dark", "bright") else params.polarity
    if polarity not in ("dark", "bright"):
        polarity = auto_polarity(frames[0], None, "hysteresis")
    return TemporalBackground(frames, polarity, params.presmooth)
