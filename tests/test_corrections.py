"""Corrections as data (issue 18): flip, restart and drop on a synthetic video with ground truth,
and one clear error for each kind of bad entry."""
import json

import numpy as np
import pandas as pd
import pytest
import yaml

from conftest import write_video
from sss.cli import main
from sss.errors import InputError
from sss.io.skeleton_file import load_skeleton
from sss.params import SkeletonParams
from sss.run import skeletonize_corrected, skeletonize_video
from sss.synth import shapes
from sss.track.corrections import load_corrections, parse_corrections

FRAMES = 30
PARAMS = SkeletonParams(n_points=200)


@pytest.fixture(scope="module")
def video(tmp_path_factory):
    """30 frames of the moving S-shaped tube and its ground truth; the plain run of it."""
    folder = tmp_path_factory.mktemp("corrections")
    rng = np.random.default_rng(1)
    truth = [shapes.s_shape(2 * np.pi * i / 120) for i in range(FRAMES)]
    path = write_video(folder / "s.mp4", [shapes.render(t, rng) for t in truth])
    plain = load_skeleton(skeletonize_video(path, folder / "plain", PARAMS, progress=False))
    assert plain["ok"].all()
    return path, truth, plain, folder


def corrected(video, name, entries):
    path, _, _, folder = video
    npz = skeletonize_corrected(path, folder / name, PARAMS, parse_corrections(entries), progress=False)
    return load_skeleton(npz), pd.read_csv(folder / name / "frames.csv", keep_default_na=False)


def test_flip_reverses_the_curves_exactly_there(video):
    _, _, plain, _ = video
    data, table = corrected(video, "flip", [{"flip": [8, 12]}])
    inside = np.arange(FRAMES)[(np.arange(FRAMES) >= 8) & (np.arange(FRAMES) <= 12)]
    outside = np.setdiff1d(np.arange(FRAMES), inside)
    assert np.array_equal(data["points"][inside], plain["points"][inside][:, :, ::-1])
    assert np.array_equal(data["basal"][inside], plain["tips"][inside, 0])
    assert np.array_equal(data["tips"][inside, 0], plain["basal"][inside])
    assert np.array_equal(data["points"][outside], plain["points"][outside])
    assert data["ok"].all() and (table["status"] == "ok").all()
    assert data["params"]["corrections"] == [{"flip": [8, 12]}] and data["params"]["complete"]


def test_drop_flags_exactly_those_frames(video):
    _, _, plain, _ = video
    data, table = corrected(video, "drop", [{"drop": [5, 7]}, {"drop": [20, 20]}])
    dropped = np.isin(np.arange(FRAMES), [5, 6, 7, 20])
    assert np.array_equal(~data["ok"][:, 0], dropped)
    assert list(table.loc[table["reason"] == "dropped_by_user", "frame"]) == [5, 6, 7, 20]
    assert np.isnan(data["points"][dropped]).all() and np.isnan(data["basal"][dropped]).all()
    assert np.array_equal(data["points"][~dropped], plain["points"][~dropped])


def test_restart_with_the_true_points_follows_them_from_that_frame(video):
    """Restarted at frame 12 with the true ends given the other way round (basal at the thin end),
    the curves from 12 on are the true centreline from tail to head; before 12, head to tail."""
    _, truth, plain, _ = video
    centre, radius = truth[12][0]
    restart = {"frame": 12, "basal": [float(v) for v in shapes.extreme_point(centre, radius)],
               "tips": [[float(v) for v in centre[0] - [radius[0], 0]]]}
    data, _ = corrected(video, "restart", [{"restart": restart}])
    assert data["ok"].all() and list(data["frame"]) == list(range(FRAMES))
    assert np.array_equal(data["points"][:12], plain["points"][:12])
    for k in range(12, FRAMES):
        centre, radius = truth[k][0]
        reversed_truth = (centre[::-1], radius[::-1])
        err = shapes.curve_errors(data["points"][k, 0], *reversed_truth, exclude_start=radius[-1] + 1)
        assert err.mean() < 0.5, k
        assert np.hypot(*(data["basal"][k] - centre[-1])) < 4, k  # the thin end is the basal end now
    assert data["params"]["corrections"][0]["restart"]["frame"] == 12
    assert data["params"]["frames"] == [0, FRAMES] and data["params"]["complete"]


@pytest.mark.parametrize("entries, message", [
    ([{"flip": [10, 5]}], r"entry 1 \(flip: \[10, 5\]\): start must be 0 or more and stop at least start"),
    ([{"drop": [1, 2, 3]}], r"entry 1 .*expected \[start, stop\]"),
    ([{"drop": [2, 4]}, {"flop": [1, 2]}], r"entry 2 .*exactly one key, one of flip, restart, drop"),
    ([{"restart": {"frame": 3, "basal": [1, 2], "tips": [[1]]}}], r"tips\[0\] = \[1\] is not a point \[x, y\]"),
    ([{"restart": {"frame": 3, "basal": "here", "tips": [[1, 2]]}}], r"basal = 'here' is not a point"),
    ([{"restart": {"frame": 3, "basal": [1, 2]}}], r"missing 'tips'"),
    ([{"restart": {"frame": 3, "basal": [1, 2], "tips": [[1, 2]], "tip": 1}}], r"unknown key 'tip'"),
    ([{"restart": {"frame": 4, "basal": [1, 2], "tips": [[1, 2]]}},
      {"restart": {"frame": 4, "basal": [3, 2], "tips": [[1, 2]]}}], r"two restarts at frame 4"),
    ([{"flip": [1, 5]}, {"flip": [5, 9]}], r"flip: \[1, 5\] and flip: \[5, 9\] overlap"),
    ({"flip": [1, 5], "skip": [2, 3]}, r"unknown kind 'skip'"),
    ("flip 1 5", r"expected a list of entries"),
])
def test_bad_corrections_give_one_clear_error(entries, message):
    with pytest.raises(InputError, match=message):
        parse_corrections(entries)


def test_the_mapping_form_reads_as_the_list_form():
    a = parse_corrections({"flip": [[1, 2], [5, 6]], "drop": [8, 9],
                           "restart": {"frame": 3, "basal": [1, 2], "tips": [[3, 4]]}})
    b = parse_corrections([{"flip": [5, 6]}, {"drop": [8, 9]}, {"flip": [1, 2]},
                           {"restart": {"frame": 3, "basal": [1, 2], "tips": [[3, 4]]}}])
    assert a == b and a.entries()[0] == {"flip": [1, 2]}


@pytest.mark.parametrize("entries, message", [
    ([{"drop": [25, 40]}], r"drop: \[25, 40\]: frame 40 is outside the run's frames 0..29"),
    ([{"restart": {"frame": 31, "basal": [100, 240], "tips": [[500, 240]]}}], r"restart at frame 31: .*outside"),
    ([{"restart": {"frame": 5, "basal": [100, 240], "tips": [[500, 240], [1, 1]]}}], r"2 tip\(s\) given, the run has 1"),
    ([{"restart": {"frame": 5, "basal": [700, 240], "tips": [[500, 240]]}}], r"basal = \[700, 240\] lies outside the frame \(640 x 480"),
    ([{"restart": {"frame": 5, "basal": [5, 5], "tips": [[500, 240]]}}], r"restart at frame 5: the basal point .* outside the body"),
])
def test_entries_that_do_not_fit_the_run_stop_it_with_one_line(video, entries, message, tmp_path):
    path = video[0]
    with pytest.raises(InputError, match=message):
        skeletonize_corrected(path, tmp_path / "out", PARAMS, parse_corrections(entries), progress=False)


def test_flip_needs_one_arm(video, tmp_path):
    with pytest.raises(InputError, match="flip: \\[1, 2\\]: flip swaps head and tail of a one-arm body; this run has 2"):
        parse_corrections([{"flip": [1, 2]}]).check_run(2, 0, 30)


def test_command_line(video, tmp_path, capsys):
    path = video[0]
    good, bad = tmp_path / "good.yaml", tmp_path / "bad.yaml"
    good.write_text(yaml.safe_dump([{"drop": [3, 4]}]))
    bad.write_text("- drop: [3]\n")
    assert main(["skeletonize", str(path), "-o", str(tmp_path / "out"), "--workers", "1", "--n-points", "50",
                 "--no-progress", "--corrections", str(good)]) == 0
    params = json.loads(str(np.load(tmp_path / "out" / "skeleton.npz")["params"]))
    assert params["corrections"] == [{"drop": [3, 4]}]
    assert main(["skeletonize", str(path), "-o", str(tmp_path / "out2"), "--corrections", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"sss: error: corrections file {bad}, entry 1 (drop: [3]): expected [start, stop], two frame "
                   "numbers (both included)"]
    assert not (tmp_path / "out2" / "skeleton.npz").exists()
    with pytest.raises(InputError, match="cannot be read"):
        load_corrections(tmp_path / "missing.yaml")


def test_the_workflow_config_check_names_the_case(tmp_path):
    from sss.cases.config import corrections_errors

    (tmp_path / "c.yaml").write_text("- restart: {frame: 5, basal: [1, 2]}\n")
    case = {"source": {"video": "v.mp4"}, "corrections": "c.yaml"}
    assert corrections_errors("cases.worm", case, PARAMS, 30, [tmp_path]) == [
        "cases.worm.corrections, entry 1 (restart: {'frame': 5, 'basal': [1, 2]}): missing 'tips'; a restart has "
        "frame, basal and tips"]
    inline = {"source": {"video": "v.mp4"}, "corrections": [{"drop": [28, 31]}]}
    assert corrections_errors("cases.worm", inline, PARAMS, 30, [tmp_path]) == [
        "cases.worm.corrections: drop: [28, 31]: frame 31 is outside the run's frames 0..29"]
    assert corrections_errors("cases.worm", {**case, "corrections": "nope.yaml"}, PARAMS, 30, [tmp_path])[0] \
        .startswith("cases.worm.corrections = 'nope.yaml': file not found")
