"""The start's samples read ahead (sss.io.prefetch) are the frames the run reads itself; the floor's
percentile by registers of extremes is NumPy's; a video's frames picked in one pass are a full pass's."""
from __future__ import annotations

import numpy as np
import pytest

from sss.io import prefetch
from sss.io.video import open_frames
from sss.params import SkeletonParams
from sss.run import temporal
from sss.segment.background import percentile
from sss.segment.choose import DECISION_FRAMES


@pytest.fixture(scope="module")
def video(tmp_path_factory):
    from sss.synth.files import VideoWriter

    rng = np.random.default_rng(3)
    path = tmp_path_factory.mktemp("prefetch") / "clip.mp4"
    with VideoWriter(path, 25.0, (96, 64)) as writer:
        for k in range(120):
            frame = np.full((64, 96), 180, np.uint8) + rng.integers(0, 20, (64, 96)).astype(np.uint8)
            frame[20:30, 10 + k % 50:40 + k % 50] = 40
            writer.write(frame)
    return writer.path


def test_the_counts_are_the_runs():
    assert prefetch.DECISION_FRAMES == DECISION_FRAMES
    assert (prefetch.TEMPORAL_SAMPLE, prefetch.TEMPORAL_BYTES, prefetch.MIN_FRAMES) == \
        (temporal.TEMPORAL_SAMPLE, temporal.TEMPORAL_BYTES, temporal.MIN_FRAMES)


@pytest.mark.parametrize("roi", [None, (8, 4, 64, 48)])
def test_frames_read_ahead_are_the_samples(video, roi):
    params = SkeletonParams(channel="gray", roi=roi)
    alone = [temporal.spread_frames(video, params, count, None, "gray") for count in (DECISION_FRAMES, None)]
    prefetch.start(video, SkeletonParams(arms=1, roi=roi))
    try:
        assert prefetch.reading(video, roi)
        ahead = [temporal.spread_frames(video, params, count, None, "gray") for count in (DECISION_FRAMES, None)]
        assert len(prefetch.grey_frames(video, roi, "gray")) > DECISION_FRAMES
    finally:
        prefetch.forget()
    assert not prefetch.reading(video, roi)
    for a, b in zip(alone, ahead):
        assert [i for i, _ in a] == [i for i, _ in b]
        assert all(np.array_equal(x, y) for (_, x), (_, y) in zip(a, b))


def test_picked_frames_are_a_full_pass(video):
    frames = open_frames(video)
    full = dict(frames)
    wanted = {0, 7, 50, 119}
    picked = dict(frames.picked(wanted))
    assert set(picked) == wanted
    assert all(np.array_equal(picked[i], full[i]) for i in wanted)


@pytest.mark.parametrize("n", [1, 2, 7, 10, 31, 60, 100])
@pytest.mark.parametrize("q", [1, 10, 50, 90, 99])
def test_percentile_is_numpys(n, q):
    stack = np.random.default_rng(n).integers(0, 256, (n, 9, 11)).astype(np.uint8)
    stack[:, :3] = 5  # ties
    assert np.array_equal(percentile(stack, q), np.percentile(stack, q, axis=0))
