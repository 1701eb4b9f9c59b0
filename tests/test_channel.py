"""channel: auto (sss.segment.channel): the grey level, unless a colour channel shows the body at least
twice as contrasted; judged on frames whose truth is known by construction."""
from __future__ import annotations

import numpy as np
import pytest

from sss.params import SkeletonParams
from sss.segment.channel import choose_channel, is_colour

FLOOR = np.array([125.0, 150.0, 135.0])  # B, G, R: a grey-green plate, grey level 142.7


def frames_with(body_bgr, count=4, colour_noise=True, seed=0):
    """BGR frames of a 100 x 12 px bar of colour ``body_bgr`` on FLOOR, with noise of 3 grey levels."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(count):
        image = np.tile(FLOOR, (120, 160, 1))
        image[54 + k:66 + k, 30:130] = body_bgr
        noise = rng.normal(0, 3, image.shape if colour_noise else image.shape[:2] + (1,))
        out.append(np.clip(image + noise, 0, 255).astype(np.uint8))
    return out


def grey_level(bgr):
    return 0.114 * bgr[0] + 0.587 * bgr[1] + 0.299 * bgr[2]


def test_an_orange_body_of_the_plates_grey_level_is_found_in_a_colour_channel():
    orange = np.array([40.0, 120.0, 235.0])
    assert abs(grey_level(orange) - grey_level(FLOOR)) < 3  # one noise sigma: no grey threshold holds it
    channel, record = choose_channel(frames_with(orange), SkeletonParams())
    assert channel in ("blue", "red"), record  # blue: 85 levels darker; red: 100 lighter
    assert record["contrast_sigmas"][channel] >= 2 * record["contrast_sigmas"]["gray"]


def test_a_body_darker_in_every_channel_keeps_the_grey_level():
    channel, record = choose_channel(frames_with(FLOOR - 60), SkeletonParams())
    assert channel == "gray", record


def test_grey_frames_stored_in_colour_are_grey():
    frames = frames_with(np.full(3, 40.0), colour_noise=False)
    frames = [np.repeat(f.mean(axis=2, keepdims=True).astype(np.uint8), 3, axis=2) for f in frames]
    assert not is_colour(frames)
    assert choose_channel(frames, SkeletonParams())[0] == "gray"
    cast = [np.clip(f.astype(np.int16) + [0, 3, -2], 0, 255).astype(np.uint8) for f in frames]
    assert not is_colour(cast)  # a colour cast (a decoder's YUV offset) shifts every pixel alike


@pytest.mark.parametrize("channel", ["gray", "red"])
def test_a_channel_the_user_gives_is_kept(tmp_path, channel):
    import cv2

    from sss.run.choice import resolve_channel

    for k, frame in enumerate(frames_with(np.array([40.0, 120.0, 235.0]))):
        cv2.imwrite(str(tmp_path / f"{k:03d}.png"), frame)
    params, notes, _ = resolve_channel(tmp_path, SkeletonParams(channel=channel))
    assert params.channel == channel and notes == {}
    auto, notes, sample = resolve_channel(tmp_path, SkeletonParams())
    assert auto.channel in ("blue", "red") and notes["channel_requested"] == "auto" and len(sample) == 4


def test_inspect_segments_in_the_channel_the_run_chooses(tmp_path):
    # the orange bar (100 px long) has the plate's grey level: in the run's own channel (red or blue)
    # the recommended row holds the whole bar on every frame (in grey, half of them are flagged)
    import cv2
    import pandas as pd

    from sss.inspect import inspect_video

    for k, frame in enumerate(frames_with(np.array([40.0, 120.0, 235.0]))):
        cv2.imwrite(str(tmp_path / f"{k:03d}.png"), frame)
    _, table, best, _ = inspect_video(tmp_path, tmp_path / "auto", SkeletonParams(), columns=4)
    rows = pd.read_csv(table)
    mine = rows[rows["method"] == best.label]
    assert len(mine) == 4 and mine["flags"].isna().all(), rows
    assert np.allclose(mine["length_px"], 100, atol=5)
