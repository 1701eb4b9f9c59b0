"""Chunked parallel tracking gives the same curves as the sequential run: arm identity and orientation
kept across any number of chunk boundaries, chunks that cannot start tracked on, failures keep every
frame computed."""
import csv
import json

import numpy as np
import pytest
from conftest import write_video

import sss.run.parallel as par
from sss.params import SkeletonParams
from sss.run import skeletonize_video
from sss.synth import shapes
from sss.track import Tracker


def chunks_of(monkeypatch, frames):
    monkeypatch.setattr(par, "MIN_CHUNK", frames)


def params_of(data) -> dict:
    return json.loads(str(data["params"]))


def csv_frames(folder):
    """The frame numbers of frames.csv, in order, once per frame."""
    with open(folder / "frames.csv", newline="") as f:
        return list(dict.fromkeys(int(row["frame"]) for row in csv.DictReader(f)))


SIZE = (240, 320)  # (H, W): half the shapes' frame, for speed


def scaled(arms, scale=0.5):
    """Arms [(centreline, radius), ...] of ``sss.synth.shapes`` scaled to the half-size frame."""
    return [(xy * scale, np.maximum(r * scale, 1.5)) for xy, r in arms]


def s_shape_video(path, frames, blank=()):
    """The moving S-shaped tube (thick end left), with uniform background frames at ``blank``."""
    rng = np.random.default_rng(1)
    truth = [scaled(shapes.s_shape(2 * np.pi * i / 120)) for i in range(frames)]
    images = [np.full(SIZE, shapes.STYLE.background, np.uint8) if i in blank else shapes.render(t, rng, shape=SIZE)
              for i, t in enumerate(truth)]
    return write_video(path, images), truth


def rotating_star(frame, turn=np.deg2rad(3.6)):
    """``shapes.star`` turned by ``turn`` per frame about its centre."""
    centre = np.array([320.0, 240.0])
    c, s = np.cos(turn * frame), np.sin(turn * frame)
    rotation = np.array([[c, -s], [s, c]])
    return scaled([((xy - centre) @ rotation.T + centre, r) for xy, r in shapes.star(2 * np.pi * frame / 200)])


def test_a_rotating_star_keeps_arm_identity_over_four_chunks(tmp_path, monkeypatch):
    # a fifth of a turn per chunk: every chunk's automatic start numbers the arms differently, so
    # the arms are right only if the relabelling of each seam composes with the ones before it
    chunks_of(monkeypatch, 20)
    rng = np.random.default_rng(3)
    truth = [rotating_star(i) for i in range(80)]
    video = write_video(tmp_path / "star.mp4", [shapes.render(t, rng, shape=SIZE) for t in truth])
    data = np.load(skeletonize_video(video, tmp_path / "out", SkeletonParams(arms=5, n_points=100),
                                     progress=False, workers=4))
    assert params_of(data)["workers"] == 4 and data["ok"].all()
    expected = np.array([[shapes.extreme_point(*arm) for arm in t] for t in truth])  # [frames, arms, 2]
    arm_of = np.argmin(np.hypot(*(data["tips"][0][:, None] - expected[0][None]).transpose(2, 0, 1)), axis=1)
    assert sorted(arm_of) == list(range(5))
    assert np.hypot(*(data["tips"] - expected[:, arm_of]).transpose(2, 0, 1)).max() < 3.0


def test_orientation_is_kept_over_four_chunks(tmp_path, monkeypatch):
    # the basal point given at the thin end: every chunk's automatic start takes the thick end
    # instead, so each chunk after the first must be flipped, whatever the chunk before it was
    chunks_of(monkeypatch, 15)
    video, truth = s_shape_video(tmp_path / "s.mp4", 60)
    params = SkeletonParams(n_points=100, basal=(263.5, 120.0), tips=[(56.0, 120.0)])
    serial = np.load(skeletonize_video(video, tmp_path / "one", params, progress=False))
    parallel = np.load(skeletonize_video(video, tmp_path / "four", params, progress=False, workers=4))
    assert params_of(parallel)["workers"] == 4 and parallel["ok"].all()
    thin_end = np.array([t[0][0][-1] for t in truth])
    assert np.hypot(*(parallel["points"][:, 0, 0] - thin_end).T).max() < 3.0
    assert np.abs(parallel["points"] - serial["points"]).max() < 1.0


def test_a_chunk_that_starts_on_blank_frames_is_tracked_on(tmp_path, monkeypatch):
    # the second chunk starts at frame 18; frames 15-31 hold no body, so it can neither start
    # there nor be matched on its overlap: it is tracked on from the first chunk's last good frame
    chunks_of(monkeypatch, 30)
    blank = set(range(15, 32))
    video, _ = s_shape_video(tmp_path / "s.mp4", 60, blank)
    serial = np.load(skeletonize_video(video, tmp_path / "one", SkeletonParams(n_points=100), progress=False))
    parallel = np.load(skeletonize_video(video, tmp_path / "two", SkeletonParams(n_points=100), progress=False,
                                         workers=2))
    assert params_of(parallel)["retracked_chunks"] == [1] and params_of(parallel)["complete"]
    assert list(parallel["frame"]) == list(range(60))
    assert not parallel["ok"][sorted(blank)].any()
    assert parallel["ok"].mean() >= 1 - len(blank) / 60 - 2 / 60
    assert (parallel["ok"] == serial["ok"]).all()
    ok = parallel["ok"][:, 0]
    assert np.abs(parallel["points"][ok] - serial["points"][ok]).max() < 0.5


def fail_in_workers(monkeypatch, chunk_starts):
    """Make the worker of each chunk that starts at a frame in ``chunk_starts`` raise before its first
    frame (the forked workers inherit the patch; the main process's tracking is left alone)."""
    original = par.track_range

    def failing(source, params, start, *args, **kwargs):
        if kwargs.get("should_stop") is not None and start in chunk_starts:
            raise RuntimeError("simulated crash")
        return original(source, params, start, *args, **kwargs)

    monkeypatch.setattr(par, "track_range", failing)


def test_a_chunk_whose_worker_fails_is_tracked_on(tmp_path, monkeypatch):
    chunks_of(monkeypatch, 10)
    video, _ = s_shape_video(tmp_path / "s.mp4", 30)
    fail_in_workers(monkeypatch, {15 - par.OVERLAP})
    data = np.load(skeletonize_video(video, tmp_path / "out", SkeletonParams(n_points=50),
                                     progress=False, workers=2))
    assert data["ok"].all() and list(data["frame"]) == list(range(30))
    assert params_of(data)["retracked_chunks"] == [1] and params_of(data)["complete"]


def test_with_no_good_frame_to_track_on_from_the_run_goes_sequential(tmp_path, monkeypatch):
    chunks_of(monkeypatch, 10)
    video, _ = s_shape_video(tmp_path / "s.mp4", 30)
    fail_in_workers(monkeypatch, {0, 15 - par.OVERLAP})
    data = np.load(skeletonize_video(video, tmp_path / "out", SkeletonParams(n_points=50),
                                     progress=False, workers=2))
    assert data["ok"].all() and list(data["frame"]) == list(range(30))
    assert "workers" not in params_of(data)  # written by the sequential path


def test_a_failure_part_way_keeps_every_frame_computed(tmp_path, monkeypatch):
    # frame 45 (in the second of three chunks) raises, in the workers and when tracked on: the run
    # raises, and the npz holds every other frame computed; those of the third chunk, which cannot
    # be matched across the gap, are flagged
    chunks_of(monkeypatch, 30)
    video, _ = s_shape_video(tmp_path / "s.mp4", 90)
    original = Tracker.__call__

    def failing(self, gray, index, *args, **kwargs):
        if index == 45:
            raise RuntimeError("simulated failure on frame 45")
        return original(self, gray, index, *args, **kwargs)

    monkeypatch.setattr(Tracker, "__call__", failing)
    with pytest.raises(RuntimeError, match="frame 45"):
        skeletonize_video(video, tmp_path / "out", SkeletonParams(n_points=50), progress=False, workers=3)
    data = np.load(tmp_path / "out" / "skeleton.npz")
    assert not params_of(data)["complete"]
    frames = list(data["frame"])
    assert frames == list(range(45)) + list(range(48, 90)) == csv_frames(tmp_path / "out")
    assert data["ok"][:45].all() and not data["ok"][45:].any()
    with open(tmp_path / "out" / "frames.csv", newline="") as f:
        reasons = {int(r["frame"]): r["reason"] for r in csv.DictReader(f)}
    assert all(par.UNMATCHED in reasons[i] for i in range(48, 90))
    assert not list((tmp_path / "out").glob("chunks-*"))
