"""The several-animal scorer (sss.synth.animal_scoring) against answers known without it: the truth
itself as a run's output, the truth with known faults put in (a curve reversed, two curves exchanged,
one shifted), and the contacts of two larvae sent across each other. No video is run."""
from __future__ import annotations

import numpy as np
import pytest

from sss.synth import animal_scoring as sc
from sss.synth.several import crossing_pair, swimmers

FRAMES = 12


def as_run(truth, n_points: int = 100):
    """The truth as a run's output: points [frames, animals, n_points, 2] (each centreline resampled
    evenly), ok [frames, animals] all True."""
    pick = np.linspace(0, len(truth[0][0][0]) - 1, n_points).round().astype(int)
    points = np.array([[centreline[pick] for centreline, _ in tubes] for tubes in truth])
    return points, np.ones(points.shape[:2], bool)


@pytest.fixture(scope="module")
def apart():
    return sc.scene_truth("open", 3, 60.0, FRAMES)


@pytest.fixture(scope="module")
def crossing():
    """Two swimmers crossing at right angles (they touch mid-way, then part), a third far from them."""
    return swimmers(crossing_pair(80), 80)


def test_the_truth_itself_scores_all_ok_and_nothing_wrong(apart):
    points, ok = as_run(apart)
    result = sc.score_animals(points, ok, apart)
    assert result["animal_frames"] == result["outside"] == result["ok_outside"] == 3 * FRAMES
    assert result["fraction_ok_outside"] == 1.0
    assert (result["ok_but_wrong"], result["head_to_tail"], result["switches"]) == (0, 0, 0)
    assert (result["contacts"], result["contact_frames"]) == (0, 0)


def test_a_curve_reversed_on_some_frames_is_that_many_head_to_tail(apart):
    points, ok = as_run(apart)
    for k in (2, 5, 9):
        points[k, 1] = points[k, 1, ::-1]
    result = sc.score_animals(points, ok, apart)
    assert result["head_to_tail"] == 3
    assert sorted(result["head_to_tail_at"]) == [(2, 1), (5, 1), (9, 1)]
    assert (result["ok_but_wrong"], result["switches"]) == (0, 0)  # reversed but on its animal


def test_two_curves_exchanged_from_a_frame_on_is_one_switch_each(apart):
    points, ok = as_run(apart)
    points[6:, [0, 2]] = points[6:, [2, 0]]
    result = sc.score_animals(points, ok, apart)
    assert result["switches"] == result["switches_outside"] == 2
    assert sorted((s[0], s[1], s[2], s[3], s[4]) for s in result["switch_list"]) == [(0, 5, 6, 0, 2), (2, 5, 6, 2, 0)]
    assert (result["ok_but_wrong"], result["head_to_tail"]) == (0, 0)
    assert result["ok_outside"] == 3 * FRAMES


def test_a_switch_across_a_gap_of_frames_not_ok_is_still_one(apart):
    points, ok = as_run(apart)
    points[6:, [0, 2]] = points[6:, [2, 0]]
    ok[4:8, [0, 2]] = False
    result = sc.score_animals(points, ok, apart)
    assert sorted(s[1:3] for s in result["switch_list"]) == [(3, 8), (3, 8)]
    assert result["ok_outside"] == 3 * FRAMES - 2 * 4


def test_a_curve_shifted_by_ten_px_is_ok_but_wrong(apart):
    points, ok = as_run(apart)
    points[3, 0] += (10.0, 0.0)
    points[7, 2] += (0.0, 10.0)
    result = sc.score_animals(points, ok, apart)
    assert result["ok_but_wrong"] == 2 and sorted(result["wrong"]) == [(3, 0), (7, 2)]
    assert result["ok_outside"] == 3 * FRAMES - 2
    assert result["switches"] == 0


def test_crossing_swimmers_are_one_contact_and_not_scored_outside_it(crossing):
    touching, events = sc.contacts(crossing)
    assert events == 1
    assert touching[:, 2].sum() == 0 and touching[:, 0].sum() == touching[:, 1].sum() > 0
    frames = np.flatnonzero(touching[:, 0])
    assert np.all(np.diff(frames) == 1) and 0 < frames[0] and frames[-1] < len(crossing) - 1
    points, ok = as_run(crossing)
    points[frames[-1]:, [0, 1]] = points[frames[-1]:, [1, 0]]  # exchanged as they part
    result = sc.score_animals(points, ok, crossing)
    assert result["switches"] == 2 and result["switches_outside"] == 0
    assert result["outside"] == 3 * len(crossing) - 2 * len(frames)
    assert result["ok_outside"] == result["outside"]


def test_a_curve_far_from_every_animal_lies_on_none(apart):
    points, ok = as_run(apart)
    points[4, 1] = np.column_stack([np.linspace(-500, -400, 100), np.full(100, -500.0)])
    result = sc.score_animals(points, ok, apart)
    assert result["wrong_reasons"] == {"on_none": 1} and result["wrong"] == [(4, 1)]


def test_the_scenes_touching_larvae_cross_and_part():
    touching, events = sc.contacts(sc.scene_truth("open", 3, 60.0, 30, touching=True))
    assert events == 1 and not touching[:, 2].any()
    assert np.array_equal(touching[:, 0], touching[:, 1])
    met, parted = np.argmax(touching[:, 0]), 30 - np.argmax(touching[::-1, 0])
    assert touching[met:parted, 0].all() and 5 < met < 15 and parted <= 27  # apart again for 3 frames or more
