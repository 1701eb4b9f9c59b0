"""Chunked parallel tracking gives the same curves, with arm identity kept across chunk boundaries."""
import json

import numpy as np
import pytest

import sss.skeletonize as sk
from sss.skeletonize import SkeletonParams, skeletonize_video
from sss.synth import shapes

from conftest import write_video


@pytest.fixture
def small_chunks(monkeypatch):
    monkeypatch.setattr(sk, "MIN_CHUNK", 10)


def test_star_arms_keep_their_identity_across_chunks(tmp_path, small_chunks):
    rng = np.random.default_rng(3)
    truth = [shapes.star(2 * np.pi * i / 200) for i in range(90)]
    video = write_video(tmp_path / "star.mp4", [shapes.render(t, rng) for t in truth])
    data = np.load(skeletonize_video(video, tmp_path / "out", SkeletonParams(arms=5, n_points=100),
                                     progress=False, workers=2))
    assert json.loads(str(data["params"]))["workers"] == 2
    assert list(data["frame"]) == list(range(90))
    assert data["ok"].all()
    expected = np.array([[shapes.extreme_point(*arm) for arm in t] for t in truth])
    assert np.hypot(*(data["tips"] - expected).transpose(2, 0, 1)).max() < 2.0


def test_end_to_end_orientation_is_kept_across_chunks(s_video, tmp_path, small_chunks):
    path, truth = s_video
    serial = np.load(skeletonize_video(path, tmp_path / "one", SkeletonParams(n_points=100), progress=False))
    parallel = np.load(skeletonize_video(path, tmp_path / "two", SkeletonParams(n_points=100), progress=False,
                                         workers=2))
    assert json.loads(str(parallel["params"]))["workers"] == 2
    assert parallel["ok"].all()
    assert np.abs(parallel["points"] - serial["points"]).max() < 0.5


def test_a_failing_chunk_falls_back_to_the_sequential_run(s_video, tmp_path, small_chunks, monkeypatch):
    path, _ = s_video
    original = sk._chunk_worker

    def failing(*args):
        if not args[-1]:  # every chunk but the first
            raise RuntimeError("simulated crash")
        return original(*args)

    monkeypatch.setattr(sk, "_chunk_worker", failing)  # inherited by the forked workers
    data = np.load(skeletonize_video(path, tmp_path / "out", SkeletonParams(n_points=50), progress=False,
                                     workers=2))
    assert data["ok"].all() and list(data["frame"]) == list(range(30))
    assert "workers" not in json.loads(str(data["params"]))  # written by the sequential path
