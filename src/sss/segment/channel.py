"""``channel: auto``: the grey level, or the colour channel in which the body stands out, chosen per
recording from frames spread over it.

A camera's grey level is a weighted mean of its three channels, so a body that differs from its floor
in brightness stands out in it best: the mean keeps the difference and averages the channels' noise
down (to 0.67 of one channel's with the luminance weights). A body that differs in hue (an orange
larva on a grey-green plate, a red-dyed worm, a green-fluorescent tentacle on white light) can have
the floor's grey level and stand out in one channel alone. So each channel is judged by the body it
shows: on every frame, the strict segmentation's body's contrast over the noise around it, in noise
sigmas (:attr:`sss.segment.body.Segmentation.contrast`; 0 for a frame with no body). A colour channel
is chosen only where its median contrast over the frames is COLOUR_GAIN times the grey level's or
more: more than the luminance's lower noise alone could explain. Frames larger than CHANNEL_SIDE are
judged shrunk to it (every channel's noise and body alike, so the ratio holds, at a ninth of the cost
for a 1640 x 1232 camera).
"""
from __future__ import annotations

from dataclasses import replace

import cv2
import numpy as np

from .segmenter import Segmenter

#: the channels tried, the grey level first (it wins ties)
CANDIDATES = ("gray", "blue", "green", "red")
#: a colour channel is chosen where the body stands out COLOUR_GAIN times as much in it as in the grey
#: level (a body that differs in brightness alone stands out 1.5 times as much in the grey level)
COLOUR_GAIN = 2.0
#: frames whose channels' differences (blue less green, red less green) vary over the frame by at
#: most this many grey levels (1st to 99th percentile) are grey: a colour cast shifts them alike
#: everywhere, a grey picture's compression moves them by 1-3 levels; a hue varies them by tens
GREY_TOLERANCE = 6
#: the longest side, px, of the frames the channels are judged on
CHANNEL_SIDE = 640


def is_colour(frames) -> bool:
    """Some BGR frame [H, W, 3] of ``frames`` shows hues (not a grey picture stored in colour)."""
    for frame in frames:
        if frame.ndim == 3:
            bgr = frame.astype(np.int16)
            for difference in (bgr[..., 0] - bgr[..., 1], bgr[..., 2] - bgr[..., 1]):
                low, high = np.percentile(difference, [1, 99])
                if high - low > GREY_TOLERANCE:
                    return True
    return False


def body_contrast(frame: np.ndarray, params, channel: str) -> float:
    """The contrast, in noise sigmas, of the body that the strict (hysteresis) segmentation finds in
    ``channel`` of the BGR ``frame``; 0 where it finds none."""
    segmenter = Segmenter(replace(params, threshold="hysteresis", channel=channel))
    gray, bgr = segmenter.grey(frame)
    seg = segmenter.segment(gray, bgr)
    return 0.0 if seg is None or not np.isfinite(seg.contrast) else max(float(seg.contrast), 0.0)


def choose_channel(frames, params) -> tuple[str, dict]:
    """(the channel, a record of each channel's median contrast) for the BGR ``frames``: the grey
    level unless a colour channel shows the body COLOUR_GAIN times as contrasted."""
    if not is_colour(frames):
        return "gray", {"chosen": "gray", "rule": "the frames are grey"}
    shrink = int(np.ceil(max(frames[0].shape[:2]) / CHANNEL_SIDE))
    if shrink > 1:
        frames = [cv2.resize(f, None, fx=1 / shrink, fy=1 / shrink, interpolation=cv2.INTER_AREA) for f in frames]
        params = replace(params, min_area=max(params.min_area // shrink ** 2, 1))
    contrast = {c: float(np.median([body_contrast(f, params, c) for f in frames])) for c in CANDIDATES}
    best = max(CANDIDATES[1:], key=contrast.get)
    chosen = best if contrast[best] >= COLOUR_GAIN * contrast["gray"] and contrast[best] > 0 else "gray"
    return chosen, {"chosen": chosen, "contrast_sigmas": {c: round(v, 2) for c, v in contrast.items()},
                    "rule": f"a colour channel where the body's median contrast is >= {COLOUR_GAIN:g} times the "
                            "grey level's"}
