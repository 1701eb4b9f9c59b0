"""Several animals in one video (issue 19) against ground truth: swimmers that cross, one that leaves
and comes back, a 6-well plate with one animal per well, the files and the exports."""
from __future__ import annotations

import json
from dataclasses import replace

import cv2
import numpy as np
import pandas as pd
import pytest
from conftest import write_video

from sss.errors import InputError
from sss.io.export import dlc_table, load_poses, movement_dataset
from sss.io.skeleton_file import animal_count, load_animals
from sss.params import SkeletonParams
from sss.run import skeletonize_video
from sss.segment.arena import find_arena
from sss.segment.arena_regions import frame_arena
from sss.synth import several as sv
from sss.synth import shapes
from sss.synth.render import body_coverage
from sss.track import REASONS
from sss.track.animals import MISSING, TOUCH, AnimalTracker


def errors_to(curve, tube):
    """Curve-point distances to a true tube's centreline, its head cap and tail tip left out."""
    centreline, radius = tube
    return shapes.curve_errors(curve, centreline, radius, exclude_start=radius[0] + 1)


def nearest_tube(curve, tubes):
    """(index of the true tube the curve lies on, its mean error)."""
    means = [errors_to(curve, t).mean() if len(errors_to(curve, t)) else np.inf for t in tubes]
    return int(np.argmin(means)), float(min(means))


def silhouettes_touch(tubes, shape, a, b) -> bool:
    """The two true bodies overlap (pixels more than half covered by both)."""
    cover = [body_coverage([tubes[k][0]], [tubes[k][1]], shape) > 0.5 for k in (a, b)]
    return bool((cover[0] & cover[1]).any())


@pytest.fixture(scope="module")
def crossing():
    frames = 80
    truth = sv.swimmers(sv.crossing_pair(frames), frames)
    rng = np.random.default_rng(0)
    images = [sv.render_frame(t, rng, sv.CROSSING_SHAPE) for t in truth]
    tracker = AnimalTracker(SkeletonParams(animals=3), frame_arena(sv.CROSSING_SHAPE, 0.0), 3)
    return truth, images, [tracker(f, i) for i, f in enumerate(images)]


def test_crossing_accuracy_identity_and_flags(crossing):
    # two swimmers cross at an angle: tracked through the crossing on their merged mask, each on its
    # own body (sss.track.contact); the frames where an end is at the contact are flagged animals_touch
    truth, _, results = crossing
    errors, swaps, touching, through = [], [], [], []
    for i, (tubes, frame) in enumerate(zip(truth, results)):
        contact = silhouettes_touch(tubes, sv.CROSSING_SHAPE, 0, 1)
        touching.append(contact)
        for animal, r in enumerate(frame):
            if r.ok.all():
                k, _ = nearest_tube(r.points[0], tubes)
                if k != animal:
                    swaps.append((i, animal, k))
                (through if contact and animal < 2 else errors).append(errors_to(r.points[0], tubes[animal]))
                # the head end first (the thick end), as for one body
                assert np.hypot(*(r.points[0, 0] - tubes[animal][0][0])) < 3 * tubes[animal][1][0], (i, animal)
            elif contact and animal < 2:
                assert TOUCH in r.reasons[0], (i, r.reasons)
    assert not swaps, f"identity swaps (frame, animal, true body): {swaps}"
    errors = np.concatenate(errors)
    assert errors.mean() <= 0.15, errors.mean()
    assert np.percentile(errors, 99) <= 1.0
    assert sum(touching) >= 10  # the crossing is a real one
    # most of the crossing's animal-frames ok, every one of them right (the grid's 3 px)
    assert len(through) >= 0.7 * 2 * sum(touching), (len(through), sum(touching))
    assert max(e.max() for e in through) <= 3.0 and np.concatenate(through).mean() <= 0.3
    # both tracked on when they part, the third never disturbed
    contact_end = max(i for i, c in enumerate(touching) if c)
    assert all(results[i][a].ok.all() for i in range(contact_end + 5, 80) for a in (0, 1))
    assert np.mean([results[i][2].ok.all() for i in range(80)]) == 1.0
    # the touch lasts no longer than the contact and a few frames around it
    flagged = [i for i in range(80) if TOUCH in results[i][0].reasons[0]]
    assert len(flagged) <= sum(touching) + 8


def test_an_animal_that_leaves_is_a_flagged_gap_and_keeps_its_number():
    tubes, _ = sv.leaving_pair(100)
    rng = np.random.default_rng(1)
    shape = (480, 640)
    tracker = AnimalTracker(SkeletonParams(animals=2), frame_arena(shape, 0.0), 2)
    results = [tracker(sv.render_frame(t, rng, shape), i) for i, t in enumerate(tubes)]
    # the leaver is the right one on frame 0: animal 2 (numbered by x); the stayer animal 1
    leaver, stayer = 1, 0
    visible = [bool((body_coverage([t[0][0]], [t[0][1]], shape) > 0.5).sum() > 50) for t in tubes]
    gone = [i for i, v in enumerate(visible) if not v]
    assert len(gone) >= 15
    for i in gone:
        assert not results[i][leaver].ok.any() and MISSING in results[i][leaver].reasons[0], (i, results[i][leaver].reasons)
    for i, (frame, t) in enumerate(zip(results, tubes)):
        assert frame[stayer].ok.all(), (i, frame[stayer].reasons)
        k, mean = nearest_tube(frame[stayer].points[0], t)
        assert k == 1 and mean <= 0.3, (i, k, mean)
        if frame[leaver].ok.all():
            k, _ = nearest_tube(frame[leaver].points[0], t)
            assert k == 0, f"frame {i}: animal {leaver + 1} on the other body"
    inside = [i for i in range(gone[-1] + 1, 100) if tubes[i][0][0][:, 0].max() + 10 < shape[1]]
    assert len(inside) >= 10
    back = [i for i in inside if results[i][leaver].ok.all()]
    assert len(back) >= 0.8 * len(inside), "the animal that came back was not found again"


def test_six_well_plate_one_animal_per_well():
    shape, centres, radius = sv.wells(2, 3)
    bodies = [sv.Swimmer((cx + 35, cy), (0.0, 1.6), turn=0.04, length=70, thick=5.0, thin=1.5, wave=5.0,
                         phase=k) for k, (cx, cy) in enumerate(centres)]
    rng = np.random.default_rng(2)
    truth = sv.swimmers(bodies, 40)
    frames = [sv.plate_frame(t, rng, shape, centres, radius) for t in truth]
    arena = find_arena(frames[0])
    assert arena.kind == "wells" and len(arena.regions) == 6
    tracker = AnimalTracker(SkeletonParams(animals="auto"), arena, 6)
    errors, flagged = [], []
    for i, (frame, tubes) in enumerate(zip(frames, truth)):
        results = tracker(frame, i)
        assert len(results) == 6
        for well, r in enumerate(results):
            if not r.ok.all():
                flagged.append((i, well, r.reasons))
                continue
            k, mean = nearest_tube(r.points[0], tubes)
            assert k == well
            errors.append(mean)
    # a start frame's thin tail tip may leave its end unrefined (flagged, not wrong): 2 of 240
    assert len(flagged) <= 0.01 * 6 * len(frames), flagged
    assert np.mean(errors) <= 0.15


@pytest.mark.parametrize("arena, count, touching", [("open", 1, False), ("open", 6, False), ("dish", 3, False),
                                                     ("wells", 6, False), ("tank", 3, False), ("dish", 2, True),
                                                     ("dish", 3, True)])
def test_no_options_count_the_animals_of_a_recording(tmp_path, arena, count, touching):
    # animals: auto (the default), on sss.synth.several.scene's larvae: apart they are tracked; two that
    # cross are one body of about twice the area on half the frames, and still two animals (with a
    # third apart: the pair is the frames' largest body on most frames, and not the animal's size)
    frames, truth = sv.scene(arena, count, 60.0, 30, touching=touching)
    video = write_video(tmp_path / "clip.mp4", frames)
    npz = skeletonize_video(video, tmp_path / "out", SkeletonParams(), progress=False, preview=False)
    params = json.loads(str(np.load(npz)["params"]))
    assert params["animals"] == truth and params["animals_counted"]["certain"]
    assert animal_count(npz) == truth
    ok = np.load(npz)["ok"]
    assert ok.ndim == (3 if truth > 1 else 2)
    assert ok.mean() >= (0.35 if touching else 0.95)  # crossing: both flagged animals_touch while they touch


@pytest.mark.parametrize("arena, count", [("dish", 3), ("wells", 6)])
def test_faint_larvae_are_found_with_levels_set_inside_their_arena(tmp_path, arena, count):
    # a body at 0.3 of the usual contrast: the dark outside of the dish (the plastic between the wells),
    # thresholded with it, set the levels so high that no larva was found (0 % ok); the levels are now
    # those of the arena (each animal's well) alone
    style = replace(sv.STYLE, body=sv.STYLE.background - 0.3 * (sv.STYLE.background - sv.STYLE.body))
    frames, truth = sv.scene(arena, count, 60.0, 30, style=style)
    npz = skeletonize_video(write_video(tmp_path / "clip.mp4", frames), tmp_path / "out", SkeletonParams(),
                            progress=False, preview=False)
    assert animal_count(npz) == truth and np.load(npz)["ok"].mean() >= 0.75


@pytest.mark.parametrize("arena, count", [("open", 6), ("dish", 3), ("wells", 6)])
def test_larvae_under_a_lamp_are_counted_on_the_frames_less_their_light(tmp_path, arena, count):
    # a lamp above the frame (sss.synth.several.lamp_light): the floor's light falls by 60 % to its
    # far side, so the frames' own levels found none of the six larvae on the open floor, one of the
    # dish's three and a changing count of the wells'; on the frames less their smooth light
    # (background: light) each is counted, and every ok curve lies on its larva
    from sss.synth.animal_scoring import scene_truth, score_animals

    frames, truth = sv.scene(arena, count, 60.0, 30, lamp=0.6)
    npz = skeletonize_video(write_video(tmp_path / "clip.mp4", frames), tmp_path / "out", SkeletonParams(),
                            progress=False, preview=False)
    params = json.loads(str(np.load(npz)["params"]))
    assert params["background"] == "light" and params["animals"] == truth
    run = load_animals(npz)
    score = score_animals(run["points"][:, :, 0], run["ok"][:, :, 0], scene_truth(arena, count, 60.0, 30),
                          run["frame"])
    assert score["ok_but_wrong"] == 0 and score["fraction_ok_outside"] >= 0.95


def test_a_count_that_changes_over_the_recording_is_not_certain():
    from sss.track.count import count_animals

    two, _ = sv.scene("open", 2, 60.0, 16)  # one larva in each half of the frame
    one = []
    for frame in two[8:]:  # the right half's larva painted over with the floor
        frame = frame.copy()
        frame[:, frame.shape[1] // 2:] = np.median(frame)
        one.append(frame)
    params = SkeletonParams(threshold="hysteresis")
    assert count_animals(two, params)[:2] == (2, True)
    _, certain, per_frame = count_animals(two[:8] + one, params)
    assert not certain and sorted(set(per_frame)) == [1, 2]


def test_animals_a_little_larger_than_the_usual_one_are_each_one_animal():
    from sss.track.count import count_animals

    def discs(radius):  # six apart, on a plain floor
        frame = np.full((200, 600), 200, np.uint8)
        for k in range(6):
            cv2.circle(frame, (50 + 100 * k, 100), radius, 60, -1)
        return frame

    # areas 1 and 1.2 times: their median 1.1, the larger frame's sum 6.5 of it, still six animals
    frames = [discs(10)] * 8 + [discs(11)] * 8
    assert count_animals(frames, SkeletonParams(threshold="otsu")) == (6, True, [6] * 16)


def test_video_files_and_exports(crossing, tmp_path):
    truth, images, _ = crossing
    video = write_video(tmp_path / "three.mp4", images[:30])
    out = tmp_path / "out"
    npz = skeletonize_video(video, out, SkeletonParams(animals="auto", n_points=100), progress=False)
    data = load_animals(npz)
    assert data["points"].shape == (30, 3, 1, 100, 2) and data["ok"].shape == (30, 3, 1)
    assert data["basal"].shape == (30, 3, 2) and data["tips"].shape == (30, 3, 1, 2)
    assert animal_count(npz) == 3
    params = json.loads(str(np.load(npz)["params"]))
    assert params["animals"] == 3 and params["animals_asked"] == "auto" and params["arena_found"]["kind"] == "frame"
    table = pd.read_csv(out / "frames.csv")
    assert list(table.columns[:3]) == ["frame", "animal", "arm"] and len(table) == 90
    assert set(table.animal) == {1, 2, 3} and (out / "preview.png").is_file()
    for k in (0, 20):
        for animal in range(3):
            if data["ok"][k, animal, 0]:
                assert errors_to(data["points"][k, animal, 0], truth[k][animal]).mean() < 0.4
    # exports: the animals are the individuals
    poses = load_poses(npz, points=10)
    assert poses.arms == ["animal1", "animal2", "animal3"] and poses.xy.shape == (30, 3, 10, 2)
    dlc = dlc_table(poses)
    assert list(dlc.columns.names) == ["scorer", "individuals", "bodyparts", "coords"]
    assert list(dlc.columns.get_level_values("individuals").unique()) == poses.arms
    ds = movement_dataset(poses)
    assert list(ds.individuals.values) == poses.arms
    ok = data["ok"][:, :, 0]
    idx = np.round(np.linspace(0, 99, 10)).astype(int)
    expected = np.where(ok[:, :, None, None], data["points"][:, :, 0][:, :, idx], np.nan)
    assert np.allclose(ds.position.transpose("time", "individuals", "keypoints", "space").values, expected,
                       equal_nan=True)


def test_export_round_trip_through_files(crossing, tmp_path):
    from sss.io.export import export

    _, images, _ = crossing
    video = write_video(tmp_path / "three.mp4", images[:12])
    npz = skeletonize_video(video, tmp_path / "out", SkeletonParams(animals=3, n_points=50), progress=False)
    csv, _ = export(npz, "dlc", tmp_path / "e" / "three", points=5)
    back = pd.read_csv(csv, header=[0, 1, 2, 3], index_col=0)
    assert list(back.columns.get_level_values(1).unique()) == ["animal1", "animal2", "animal3"]
    data = load_animals(npz)
    idx = np.round(np.linspace(0, 49, 5)).astype(int)
    x = back.xs(("animal2", "x"), axis=1, level=(1, 3)).to_numpy()
    expected = np.where(data["ok"][:, 1, 0, None], data["points"][:, 1, 0][:, idx, 0], np.nan)
    assert np.allclose(x, expected, equal_nan=True, atol=1e-4)
    import h5py
    (sleap,) = export(npz, "sleap", tmp_path / "e" / "three")
    with h5py.File(sleap) as f:
        assert [n.decode() for n in f["track_names"][:]] == ["animal1", "animal2", "animal3"]
        assert f["tracks"].shape == (3, 2, 50, 12)


def test_old_single_body_files_load_with_an_animal_axis(s_video, tmp_path):
    path, _ = s_video
    npz = skeletonize_video(path, tmp_path / "one", SkeletonParams(n_points=50), progress=False)
    assert np.load(npz)["points"].shape == (30, 1, 50, 2)  # the single body's format, unchanged
    assert list(pd.read_csv(tmp_path / "one" / "frames.csv").columns[:2]) == ["frame", "arm"]
    data = load_animals(npz)
    assert data["points"].shape == (30, 1, 1, 50, 2) and data["ok"].shape == (30, 1, 1)
    assert animal_count(npz) == 1


def test_parameters_and_reasons():
    # "auto" (the default) is counted before the run knows whether it tracks several
    assert SkeletonParams(animals=2).several_animals() and not SkeletonParams().several_animals()
    assert SkeletonParams().animals == "auto" and not SkeletonParams(animals=1).several_animals()
    assert SkeletonParams(arena="find").several_animals()
    # points, a basal track or masks are one body's: "auto" takes them, a count does not
    assert SkeletonParams(basal=(1.0, 2.0)).one_body_given() and not SkeletonParams().one_body_given()
    for bad in (0, "three", 2.5):
        with pytest.raises(InputError, match="animals"):
            SkeletonParams(animals=bad)
    with pytest.raises(InputError, match="arena"):
        SkeletonParams(arena="dish")
    with pytest.raises(InputError, match="animals"):
        SkeletonParams(animals=2, basal=(1.0, 2.0))
    assert TOUCH in REASONS and MISSING in REASONS


def test_cli_animals_option():
    from sss.cli import _parser, skeleton_params

    args = _parser().parse_args(["skeletonize", "v.mp4", "-o", "out", "--animals", "auto", "--arena", "find"])
    params = skeleton_params(args)
    assert params.animals == "auto" and params.arena == "find"
    assert skeleton_params(_parser().parse_args(["skeletonize", "v.mp4", "-o", "o", "--animals", "4"])).animals == 4


@pytest.mark.parametrize("arena", ["open", "tank"])
def test_two_larvae_that_cross_are_tracked_through_the_crossing_each_on_its_own_body(arena, tmp_path):
    # the animal grid's touching pair (sss.synth.several.scene): heads meet at a right angle, then the
    # bodies cross; the crossing tracked through, a head at the contact held to the body's length (25
    # of the 36 animal-frames in contact ok before that, 31-33 with it)
    from sss.synth.animal_scoring import contacts, scene_truth, score_animals

    images, _ = sv.scene(arena, 2, 60.0, 30, touching=True)
    for k, image in enumerate(images):
        cv2.imwrite(str(tmp_path / f"{k:03d}.png"), image)
    run = load_animals(skeletonize_video(tmp_path, tmp_path / "run", SkeletonParams(), progress=False,
                                         preview=False))
    truth = scene_truth(arena, 2, 60.0, 30, True)
    score = score_animals(run["points"][:, :, 0], run["ok"][:, :, 0], truth, run["frame"])
    assert score["ok_but_wrong"] == 0 and score["head_to_tail"] == 0 and score["switches"] == 0, score
    touching = contacts(truth)[0][:, :2]
    assert touching.sum() >= 20  # the crossing is a real one
    assert (run["ok"][:, :2, 0] & touching).sum() >= 0.8 * touching.sum()  # most of it tracked through
