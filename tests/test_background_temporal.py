"""The temporal background (the floor seen through animals that rest) and the background models'
difference images (offset for the thresholds that measure the noise, blurred as the frames are)."""
from __future__ import annotations

import cv2
import numpy as np
import pytest

from sss.errors import InputError
from sss.params import SkeletonParams
from sss.segment.background import OFFSET, SATURATE, MedianBackground, TemporalBackground
from sss.segment.levels import robust_stats


def _floor(rng, shape=(96, 128)):
    grain = cv2.GaussianBlur(rng.normal(0, 12, shape).astype(np.float32), (0, 0), 1.5)
    return 200 + grain


def _frames(rng, floor, count=40, rest=0.7, flicker=0.0):
    """A dark bar resting at (20..60, 40) for ``rest`` of the frames, elsewhere after."""
    out = []
    for k in range(count):
        frame = floor + rng.normal(0, 3, floor.shape) + flicker * (1 if k % 2 else -1)
        x = 20 if k < rest * count else 70
        frame[36:44, x:x + 40] -= 80
        out.append(np.clip(frame, 0, 255).astype(np.uint8))
    return out


def test_the_floor_of_an_animal_that_rests_two_thirds_of_the_video(rng):
    floor = _floor(rng)
    frames = _frames(rng, floor, rest=0.7)
    temporal = TemporalBackground(frames, "dark")
    median = MedianBackground(frames)
    resting = (slice(36, 44), slice(25, 55))
    assert np.abs(temporal.image[resting] - floor[resting]).max() < 12  # the floor (a bias of the noise)
    assert (median.image[resting] < floor[resting] - 40).all()  # the median holds the resting body
    difference = temporal(frames[0], "dark")
    level, spread = robust_stats(difference)
    assert abs(level - OFFSET) < 6
    # the body (80 grey levels darker) stands out, saturated SATURATE noise sigmas above the floor
    assert np.median(difference[resting]) == pytest.approx(min(level + SATURATE * spread, 255), abs=1)


def test_flicker_does_not_move_the_floor(rng):
    floor = _floor(rng)
    steady = TemporalBackground(_frames(rng, floor), "dark").image.astype(float)
    flickering = TemporalBackground(_frames(rng, floor, flicker=10.0), "dark").image.astype(float)
    assert np.median(np.abs(flickering - steady)) < 3


def test_offset_difference_keeps_the_floor_noise_readable(rng):
    """A clipped difference reads the floor's spread as none, which makes the noise body; offset, the
    residual noise is measured as it is."""
    floor = _floor(rng)
    frames = [np.clip(floor + rng.normal(0, 4, floor.shape), 0, 255).astype(np.uint8) for _ in range(15)]
    clipped, offset = MedianBackground(frames), MedianBackground(frames, offset=OFFSET)
    frame = frames[0]
    assert robust_stats(clipped(frame, "dark"))[1] <= 1.0
    level, spread = robust_stats(offset(frame, "dark"))
    assert abs(level - OFFSET) <= 2 and 2.5 < spread < 6


def test_a_background_blurred_as_the_frames_are(rng):
    floor = _floor(rng)
    frames = _frames(rng, floor)
    background = TemporalBackground(frames, "dark")
    blurred = background.for_presmooth(1.5)
    assert blurred is not background and background.presmooth == 0.0
    frame = cv2.GaussianBlur(frames[-1], (0, 0), 1.5)
    still = (slice(10, 30), slice(10, 120))  # floor only
    assert robust_stats(blurred(frame, "dark")[still])[1] < robust_stats(background(frame, "dark")[still])[1]
    median = MedianBackground(frames, presmooth=1.5)
    assert np.allclose(median.for_presmooth(0.0).image, MedianBackground(frames).image)


def test_temporal_is_a_background_of_the_parameters(tmp_path, rng):
    from sss.run.sequential import background_model

    SkeletonParams(background="temporal")  # valid
    folder = tmp_path / "few"
    folder.mkdir()
    for k, frame in enumerate(_frames(rng, _floor(rng), count=4)):
        cv2.imwrite(str(folder / f"{k:03d}.png"), frame)
    with pytest.raises(InputError, match="at least 10 frames"):
        background_model(SkeletonParams(background="temporal"), folder)
    for k, frame in enumerate(_frames(rng, _floor(rng), count=20)):
        cv2.imwrite(str(folder / f"{k:03d}.png"), frame)
    model = background_model(SkeletonParams(background="temporal", presmooth=1.0), folder)
    assert isinstance(model, TemporalBackground) and model.fixed_polarity == "dark" and model.presmooth == 1.0


def test_each_candidate_sees_the_background_blurred_as_its_frames(rng):
    """threshold auto with a background: the sensitive candidate blurs 1.5 px, so its background does."""
    from sss.segment.choose import SENSITIVE_PRESMOOTH, candidates, matched

    frames = _frames(rng, _floor(rng))
    median = MedianBackground(frames, offset=OFFSET)
    cands = candidates(SkeletonParams(background="median"))
    assert matched(median, cands["hysteresis"]) is median
    assert matched(median, cands["adaptive"]).presmooth == SENSITIVE_PRESMOOTH
    assert matched(None, cands["adaptive"]) is None
