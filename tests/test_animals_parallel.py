"""Several animals in chunks of frames tracked in worker processes (issue 28, "Scale"): identities kept
across every seam against the generator's truth, the same ok share as one process, a short video
exactly today's output, and a stopped run keeps every frame computed."""
import csv
import json
import time

import numpy as np
import pytest
from conftest import write_video

import sss.run.parallel as par
import sss.run.workers as workers
from sss.io.output import Records
from sss.params import SkeletonParams
from sss.run import skeletonize_video
from sss.run.animal_chunks import match_animals
from sss.synth import several as sv
from sss.synth import shapes
from sss.track.animals import AnimalTracker

ARENA, COUNT, LENGTH, FRAMES = "open", 4, 60.0, 90  # two rows: animals 1 and 4 share their x


def params_of(data) -> dict:
    return json.loads(str(data["params"]))


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    """(video, truth per frame: [(centreline, radius)] per animal) of four larvae circling."""
    frames, _ = sv.scene(ARENA, COUNT, LENGTH, FRAMES)
    video = write_video(tmp_path_factory.mktemp("animals") / "larvae.mp4", frames)
    return video, sv.swimmers(sv.scene_bodies(ARENA, COUNT, LENGTH, FRAMES), FRAMES)


@pytest.fixture(scope="module")
def one_process(recording, tmp_path_factory):
    video, _ = recording
    return np.load(skeletonize_video(video, tmp_path_factory.mktemp("one"), SkeletonParams(animals=COUNT),
                                     progress=False, preview=False, workers=1))


def true_animal(curve, tubes) -> int:
    """The true animal whose centreline the curve lies on (the mean distance of its points)."""
    means = [np.mean(shapes.curve_errors(curve, c, r, exclude_start=r[0] + 1)) for c, r in tubes]
    return int(np.argmin(means))


def identities(data, truth) -> dict:
    """{output animal: the set of true animals it lies on over its ok frames}, and every ok curve's
    head at the true head (the thick end) checked on the way."""
    seen = {a: set() for a in range(COUNT)}
    for i, frame in enumerate(data["frame"]):
        for a in range(COUNT):
            if data["ok"][i, a].all():
                k = true_animal(data["points"][i, a, 0], truth[frame])
                seen[a].add(k)
                head, radius = truth[frame][k][0][0], truth[frame][k][1][0]
                assert np.hypot(*(data["points"][i, a, 0, 0] - head)) < 3 * radius, (frame, a, "tail first")
    return seen


def test_identities_are_kept_across_the_seams_of_three_chunks(recording, one_process, tmp_path, monkeypatch):
    monkeypatch.setattr(par, "MIN_CHUNK", 30)  # three chunks of 30 frames, each numbering the animals afresh
    video, truth = recording
    data = np.load(skeletonize_video(video, tmp_path / "three", SkeletonParams(animals=COUNT), progress=False,
                                     preview=False, workers=3))
    used = params_of(data)
    assert used["workers"] == 3 and used["complete"] and used["retracked_chunks"] == []
    assert list(data["frame"]) == list(range(FRAMES)) and data["points"].shape[:2] == (FRAMES, COUNT)
    seen = identities(data, truth)
    assert all(len(s) == 1 for s in seen.values()), f"an animal changed bodies: {seen}"
    alone = identities(one_process, truth)
    assert seen == alone  # numbered as the one-process run numbers them (the first chunk's first frame)
    assert abs(data["ok"].mean() - one_process["ok"].mean()) <= 0.02
    assert one_process["ok"].mean() >= 0.95


def test_a_chunk_that_starts_while_two_animals_touch_is_tracked_on_from_before_the_contact(tmp_path, monkeypatch):
    # the first two larvae touch from frame 28 to 97; the second and third chunks start at frames 40 and
    # 80, in the contact, where a fresh tracker would take the pair for one body (and give it to one
    # animal): they are tracked on in the main process from the last frame before the contact instead
    monkeypatch.setattr(par, "MIN_CHUNK", 40)
    frames = 120
    truth = sv.swimmers(sv.scene_bodies("dish", 3, LENGTH, frames, touching=True), frames)
    video = write_video(tmp_path / "pair.mp4", sv.scene("dish", 3, LENGTH, frames, touching=True)[0])
    runs = [np.load(skeletonize_video(video, tmp_path / f"w{w}", SkeletonParams(animals=3), progress=False,
                                      preview=False, workers=w)) for w in (1, 3)]
    assert params_of(runs[1])["workers"] == 3 and params_of(runs[1])["retracked_chunks"] == [1, 2]
    for data in runs:
        seen = {a: {true_animal(data["points"][i, a, 0], truth[f]) for i, f in enumerate(data["frame"])
                    if data["ok"][i, a].all()} for a in range(3)}
        assert seen == {0: {0}, 1: {1}, 2: {2}}, seen
    assert abs(runs[1]["ok"].mean() - runs[0]["ok"].mean()) <= 0.02


def test_a_short_video_or_one_worker_is_the_one_process_run_exactly(recording, one_process, tmp_path):
    video, _ = recording  # 90 frames: below 2 * MIN_CHUNK, so one chunk whatever the workers
    data = np.load(skeletonize_video(video, tmp_path / "two", SkeletonParams(animals=COUNT), progress=False,
                                     preview=False, workers=2))
    assert "workers" not in params_of(data)
    for name in ("points", "basal", "tips", "ok", "frame"):
        assert np.array_equal(data[name], one_process[name], equal_nan=name in ("points", "basal", "tips")), name
    assert comparable(params_of(data)) == comparable(params_of(one_process))


def comparable(params):
    """The written params without the times they record (``*seconds``, at any depth) and the output
    folder's floor picture (``faint_check``)."""
    if isinstance(params, dict):
        return {k: comparable(v) for k, v in params.items() if "seconds" not in k and k != "faint_check"}
    return [comparable(v) for v in params] if isinstance(params, list) else params


def test_a_failure_part_way_keeps_every_frame_computed(recording, tmp_path, monkeypatch):
    # frame 45 (in the second of three chunks) raises, in the workers and when tracked on: the run
    # raises, the npz holds every other frame computed, those of the third chunk (which cannot be
    # matched across the gap) flagged chunk_unmatched
    monkeypatch.setattr(par, "MIN_CHUNK", 30)
    video, _ = recording
    original = AnimalTracker.__call__

    def failing(self, frame, index):
        if index == 45:
            raise RuntimeError("simulated failure on frame 45")
        return original(self, frame, index)

    monkeypatch.setattr(AnimalTracker, "__call__", failing)
    with pytest.raises(RuntimeError, match="frame 45"):
        skeletonize_video(video, tmp_path / "out", SkeletonParams(animals=COUNT), progress=False, preview=False,
                          workers=3)
    data = np.load(tmp_path / "out" / "skeleton.npz")
    used = params_of(data)
    assert not used["complete"] and used["retracked_chunks"] == [1]
    assert list(data["frame"]) == list(range(45)) + list(range(48, FRAMES))
    assert data["ok"][:45].mean() >= 0.95 and not data["ok"][45:].any()
    with open(tmp_path / "out" / "frames.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert list(dict.fromkeys(int(r["frame"]) for r in rows)) == list(data["frame"])
    assert all(par.UNMATCHED in r["reason"] for r in rows if int(r["frame"]) >= 48)
    assert not list((tmp_path / "out").glob("chunks-*"))


def test_a_run_stopped_part_way_keeps_every_frame_computed(recording, one_process, tmp_path, monkeypatch):
    # Ctrl-C in the main process once a worker has done 25 frames: every worker stops at its next
    # frame, and every frame computed is stitched (those that cannot be matched flagged), complete false
    monkeypatch.setattr(par, "MIN_CHUNK", 30)
    video, truth = recording

    def stopped_soon(futures, counter, total, progress, desc):
        while counter.value < 25 and not all(f.done() for f in futures):
            time.sleep(0.02)
        raise KeyboardInterrupt

    monkeypatch.setattr(workers, "_show_progress", stopped_soon)
    with pytest.raises(KeyboardInterrupt):
        skeletonize_video(video, tmp_path / "out", SkeletonParams(animals=COUNT), progress=False, preview=False,
                          workers=3)
    data = np.load(tmp_path / "out" / "skeleton.npz")
    frames = list(data["frame"])
    assert not params_of(data)["complete"] and params_of(data)["workers"] == 3
    assert frames and frames == sorted(set(frames)) and set(frames) <= set(range(FRAMES))
    with open(tmp_path / "out" / "frames.csv", newline="") as f:
        assert list(dict.fromkeys(int(r["frame"]) for r in csv.DictReader(f))) == frames
    seen, alone = identities(data, truth), identities(one_process, truth)
    assert all(seen[a] <= alone[a] for a in range(COUNT)), (seen, alone)  # the ok frames keep their numbers
    assert not list((tmp_path / "out").glob("chunks-*"))


def records_of(ends, frames):
    """One Records per animal: its (basal, tip) ``ends`` [animals, 2, 2] on every frame, all ok."""
    out = []
    for basal, tip in ends:
        records = Records(1)
        for i in frames:
            records.append(i, basal, tip[None], [[]], [50.0], 100, 1.0)
        out.append(records)
    return out


def test_animals_are_matched_by_their_curves_with_each_ones_flip():
    ends = np.array([[[10, 10], [60, 10]], [[200, 50], [200, 100]], [[400, 300], [350, 300]]], float)
    written = records_of(ends, range(0, 30))
    # the chunk numbers them 3, 1, 2 and holds the second one tail first
    chunk = records_of([ends[2], ends[0], ends[1][::-1]], range(18, 40))
    order, arms = match_animals(written, chunk, "end")
    assert order == [1, 2, 0]
    assert [flipped for _, flipped in arms] == [False, True, False]
    assert match_animals(written, records_of(ends, range(40, 60)), "end") is None  # no frame shared


def test_an_animal_not_ok_on_the_shared_frames_is_matched_by_where_it_was_and_is():
    # the chunk's first and third animals are flagged (touching, say) on every shared frame: they get
    # the written animals left over by where those were last ok and where they are first ok
    ends = np.array([[[10, 10], [60, 10]], [[200, 50], [200, 100]], [[400, 300], [350, 300]]], float)
    written = records_of(ends, range(0, 30))
    chunk = records_of([ends[2], ends[1], ends[0]], range(18, 40))
    for animal in (0, 2):
        flagged = Records(1)
        for record in chunk[animal]:
            index, basal, tips, _, lengths, area, ms = record
            flagged.append(index, basal, tips, [["animals_touch"]] if index < 30 else [[]], lengths, area, ms)
        chunk[animal] = flagged
    order, _ = match_animals(written, chunk, "end")
    assert order == [2, 1, 0]
