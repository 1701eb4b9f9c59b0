"""A small robustness grid (issue 27): generated recordings with ground truth (sss.synth.variations),
each run with the defaults through the real entry point and scored against the generator's truth.

Every cell here whose faint part stands >= 3 noise sigmas above the background must have >= 95 % of
its frames ok and no ok frame wrong (a point more than 3 px off the true centreline, under 90 % of
the true length, or an end off); a cell below that contrast may be flagged, never wrong. Empty frames
before the body change nothing after them. The generator itself is checked first: its centreline
lies on the body's darkest ridge, its contrast is what was asked for, the body stays in view and clear
of the walls, lines and rims drawn round it. The full grid is benchmarks/bench_robustness.py.
"""
from __future__ import annotations

import json
from dataclasses import replace

import cv2
import numpy as np
import pytest

from sss.io.skeleton_file import params_from_skeleton
from sss.synth import variations as v

FRAMES = 24
EMPTY = 5  # empty frames before the body appears
LARVA = v.default_recording("larva", FRAMES)


# -------------------------------------------------------------------------------- the generator


@pytest.mark.parametrize("rec", [LARVA, v.default_recording("worm", 4), v.default_recording("eel", 4),
                                 v.default_recording("arm", 4), replace(LARVA, polarity="bright", frames=4),
                                 replace(LARVA, motion="headfixed", period=8.0, frames=4)],
                         ids=["larva", "worm", "eel", "arm", "bright larva", "head-fixed larva"])
def test_the_true_centreline_lies_on_the_bodys_darkest_ridge(rec):
    # across the body at every 20th centreline point of its trunk and tail (the eyes aside), the
    # noiseless frame's contrast against the floor is highest on the centreline: its top half (over
    # half its peak) is centred within a third of a pixel of it, and its peak within a pixel
    for k in (0, 3):
        body = v.pose(rec, k)
        clean = v.clean_frame(rec, k)[..., None]
        floor = v.clean_frame(rec, k, with_body=False)[..., None]
        points = body.centreline
        for i in range(int(0.2 * v.M), int(0.9 * v.M), 20):
            tangent = points[i + 1] - points[i - 1]
            normal = np.array([-tangent[1], tangent[0]]) / np.hypot(*tangent)
            offsets = np.linspace(-1.5, 1.5, 301) * body.radius[i]
            across = points[i] + offsets[:, None] * normal
            contrast = np.abs(v._bilinear(floor, across) - v._bilinear(clean, across))[:, 0]
            top = contrast >= 0.5 * contrast.max()
            centre = np.sum(offsets[top] * contrast[top]) / np.sum(contrast[top])
            assert abs(centre) <= 1 / 3 and abs(offsets[np.argmax(contrast)]) <= 1.0, (rec.base, k, i, centre)


@pytest.mark.parametrize("faint", [1.0, 0.5, 0.25, 0.1, 0.05])
def test_the_faint_part_stands_out_by_the_sigmas_asked_for(tmp_path, faint):
    rec = replace(LARVA, faint=faint, frames=8)
    measured = v.measure_faint_contrast(rec, v.write_recording(rec, tmp_path))
    asked = faint * v.HEAD * (v.FLOOR - v.INK) / rec.noise  # grey levels over the camera's noise
    assert np.nanmedian(measured["sigmas"]) == pytest.approx(asked, rel=0.1)
    assert np.nanmedian(measured["noise"]) == pytest.approx(rec.noise, rel=0.05)  # PNG keeps the noise as it is


def test_compression_noise_is_measured_on_the_file(tmp_path):
    # JPEG at quality 30 smooths the camera's noise and adds its blocks: the noise is what the file holds
    rec = replace(LARVA, container="jpg", quality=30, frames=4)
    noise = np.nanmedian(v.measure_faint_contrast(rec, v.write_recording(rec, tmp_path))["noise"])
    stored = cv2.imread(str(sorted((tmp_path / "frames").iterdir())[0]), cv2.IMREAD_GRAYSCALE).astype(float)
    clean = v.clean_frame(rec, 0)
    assert noise != pytest.approx(rec.noise, rel=0.05)
    assert noise == pytest.approx((stored - clean)[:40, :40].std(), rel=0.25)  # a corner of bare floor


def test_a_recording_is_the_same_every_time():
    rec = replace(LARVA, background="agar", flicker=0.1, frames=3)
    first, again = list(v.frames(rec)), list(v.frames(rec))
    assert all(np.array_equal(a, b) for a, b in zip(first, again))
    assert not np.array_equal(first[0], list(v.frames(replace(rec, seed=1)))[0])


def test_every_cell_keeps_the_body_in_view_and_clear_of_what_is_drawn_round_it():
    for cell in v.grid(frames=30):
        rec = cell.recording
        true = v.truth(rec)
        body = np.arange(rec.clip_frames) >= rec.empty_start
        assert not true["in_view"][~body].any(), cell.name
        if rec.leave:  # out of the frame and back: whole in view at the start and at the end
            assert not true["in_view"].all() and true["in_view"][rec.empty_start] and true["in_view"][-1], cell.name
        else:
            assert true["in_view"][body].all(), cell.name
        if rec.background in ("walls", "rim", "chambers"):
            _, floor, _ = v.floor_layers(rec)
            drawn = np.abs(floor[..., 0] - np.median(floor)) > 20
            for k in range(rec.empty_start, rec.clip_frames, 5):
                covered = cv2.dilate((v.body_alpha(v.pose(rec, k), true["shape"]) > 0).astype(np.uint8),
                                     np.ones((5, 5), np.uint8))
                assert not (covered.astype(bool) & drawn).any(), (cell.name, k)


def test_a_right_curve_scores_right_and_a_half_body_or_a_swap_does_not():
    true = v.truth(LARVA)
    centreline, radius = true["centrelines"][3], true["radius"][3]
    assert not v.frame_score(centreline, centreline, radius)["wrong"]
    assert "short" in v.frame_score(centreline[: v.M // 2], centreline, radius)["wrong"]
    assert v.frame_score(centreline[::-1], centreline, radius)["reversed"]
    shifted = centreline + [0.0, 4.0]
    assert "error" in v.frame_score(shifted, centreline, radius)["wrong"]


# ----------------------------------------------------------------------------- runs of sss


def run_auto(rec, tmp_path, name):
    return v.run_cell(v.Cell(name, "test", "", rec), tmp_path, ("auto",))


#: cells that must come out right; a mark where the current core fails them (issue 27)
CELLS = {
    "default larva": LARVA,
    "larva after 5 empty frames": replace(LARVA, empty_start=EMPTY),
    "head-fixed larva, tail beat of 8 frames": replace(LARVA, motion="headfixed", period=8.0),
    "worm": v.default_recording("worm", FRAMES),
    "bright larva on a dark floor": replace(LARVA, polarity="bright"),
    "larva between dark walls": replace(LARVA, background="walls"),
    "larva in a dish with a dark rim": replace(LARVA, background="rim"),
    # the sensitive mask and the faint-end trace: no trace within the blurred edge of the tip's own contrast
    "thin larva (0.6 of the width)": replace(LARVA, width=0.6),
    "larva under a 60 % gradient of light": replace(LARVA, gradient=0.6),
    # a frame whose strict mask loses the faint tail is looked at again with the sensitive one
    "larva on a grainy floor": replace(LARVA, background="grainy"),
    "larva in a JPEG of quality 30": replace(LARVA, container="jpg", quality=30),
    "orange arm on a grey-green plate of its grey level": replace(v.default_recording("arm", FRAMES), colour=True,
                                                                  background="clutter"),
    # no strict core under the grating's spread: the sensitive mask's body stands out from its local floor
    "larva under a moving projected grating": replace(LARVA, background="projected"),
}
#: cells known to fail, as strict xfails (the 60 % gradient's last frame, 13 % too long, the noise beyond
#: its sharp tail traced on: right since the trace ends at a sharp fall, sss.track.faint_end.line_end)
FAILING: dict = {}


@pytest.mark.parametrize("name", [pytest.param(n, marks=FAILING[n]) if n in FAILING else n for n in CELLS])
def test_a_cell_that_stands_out_is_found_whole_on_its_frames(tmp_path, name):
    result = run_auto(CELLS[name], tmp_path, name.replace(" ", "_").replace(",", ""))
    assert result["faint_sigmas"] >= 3  # the generator's truth: a person sees the whole body
    run = result["runs"]["auto"]
    assert run["error"] == ""
    assert run["ok_but_wrong"] == 0, run["wrong_reasons"]
    assert run["swaps"] == 0
    assert run["fraction_ok"] >= 0.95, run["flags"]


@pytest.mark.parametrize("name, rec", [("blurred_2px", replace(LARVA, blur=2.0)),
                                       ("interlaced", replace(LARVA, interlace=True))])
def test_a_mask_with_a_neck_one_pixel_wide_is_descended_through(tmp_path, name, rec):
    # blurred 2 px or interlaced, the larva's mask narrows to a 4-connected link of single pixels on some
    # frames, where the bilinear gradient of T turns the descent back (backtrack_stalled on frames 4 and 7
    # of these 24 before the descent stepped down the grid there): every frame is ok and right
    run = run_auto(rec, tmp_path, name)["runs"]["auto"]
    assert run["error"] == ""
    assert run["fraction_ok"] == 1.0, run["flags"]
    assert run["ok_but_wrong"] == 0, run["wrong_reasons"]


def test_a_threshold_the_user_gives_flags_a_dropped_faint_tail(tmp_path):
    # adaptive without the trace loses the faint tail on a grainy floor: the floor's check flags those frames
    rec = replace(LARVA, background="grainy", faint=0.25)
    run = v.run_cell(v.Cell("grainy_faint", "test", "", rec), tmp_path, ("adaptive",))["runs"]["adaptive"]
    assert run["error"] == ""
    assert run["ok_but_wrong"] == 0, run["wrong_reasons"]
    assert run["flags"].get("faint_extension", 0) > 0  # (the cell is hard: its tail is not all found)


def test_a_tail_the_mask_drops_on_most_frames_is_flagged_where_one_frames_check_misses_it(tmp_path):
    # a tail at a tenth of the head's contrast (4.6 noise sigmas) under a hysteresis the user chose: the
    # floor's check on one frame sees it on most frames, not all (not on the first three); the mask
    # ends at the same place on all, and the first frames are judged with the ones after them
    run = v.run_cell(v.Cell("faint_0.1", "test", "", replace(v.default_recording("larva", 60), faint=0.1)), tmp_path,
                     ("hysteresis",))["runs"]["hysteresis"]
    assert run["error"] == ""
    assert run["ok_but_wrong"] == 0, run["wrong_reasons"]
    assert run["flags"].get("faint_extension", 0) >= 55


def test_a_body_shorter_than_twice_the_default_search_radius_is_tracked_with_half_its_length(tmp_path):
    # a 25 px larva: a 20 px disc round each end would hold both ends (0 % ok, body_too_short, before)
    rec = replace(LARVA, length=25.0)
    result = v.run_cell(v.Cell("small", "test", "", rec), tmp_path, ("auto",), keep=True)
    run = result["runs"]["auto"]
    assert run["ok_but_wrong"] == 0 and run["fraction_ok"] >= 0.8, run["flags"]
    epsilon = params_from_skeleton(next(tmp_path.rglob("skeleton.npz"))).epsilon
    assert 0.5 * 25 <= epsilon <= 0.5 * 25 * 1.2  # half the surveyed length (its round caps add a little)
    # a 45 px larva, half of it longer than the default 20 px, keeps the default
    source = v.write_recording(replace(LARVA, length=45.0), tmp_path / "long")
    v.run_sss(source, tmp_path / "long_run")
    assert params_from_skeleton(tmp_path / "long_run" / "skeleton.npz").epsilon == 20.0


def test_one_animal_with_animals_auto_is_the_one_body_run(tmp_path):
    # the default counts the animals first; one larva (between dark walls, two frames empty) is the
    # run of animals: 1, the same numbers
    source = v.write_recording(replace(LARVA, background="walls", empty_start=2), tmp_path / "clip")
    auto, _ = v.run_sss(source, tmp_path / "auto")
    one, _ = v.run_sss(source, tmp_path / "one", animals=1)
    assert auto["points"].shape == one["points"].shape and auto["ok"].any()
    assert np.array_equal(auto["points"], one["points"], equal_nan=True) and np.array_equal(auto["ok"], one["ok"])
    counted = params_from_skeleton(tmp_path / "auto" / "skeleton.npz")
    assert counted.animals == 1


def test_the_stripes_of_a_projected_grating_are_no_animals(tmp_path):
    # Otsu's threshold cuts the moving grating into stripes about a larva's size on every frame; they
    # run across the frame, so they are cut by its edge: one body, not five animals
    source = v.write_recording(replace(LARVA, frames=60, background="projected"), tmp_path / "clip")
    _, error = v.run_sss(source, tmp_path / "run", threshold="otsu")
    assert error == ""  # a one-body recording counted as several is scored as an error


@pytest.mark.xfail(strict=True, reason=(
    "issue 27: a tail fading to 0.9 noise sigmas (faint 0.02): all 24 frames ok, 22 of them under 90 % of the "
    "true length (median 0.74): the run stops where the tail fades and reports the part as the body"))
def test_a_tail_below_the_noise_is_flagged_never_wrong(tmp_path):
    result = run_auto(replace(LARVA, faint=0.02), tmp_path, "faint")
    assert result["faint_sigmas"] < 3
    run = result["runs"]["auto"]
    assert run["error"] == "" and run["ok_but_wrong"] == 0, run["wrong_reasons"]


def test_empty_frames_at_the_start_change_nothing_after_them(tmp_path):
    rec = replace(LARVA, empty_start=EMPTY)
    source = v.write_recording(rec, tmp_path / "clip")
    true = v.truth(rec)
    assert not true["in_view"][:EMPTY].any() and true["in_view"][EMPTY:].all()
    whole, error = v.run_sss(source, tmp_path / "whole")
    cut, cut_error = v.run_sss(source, tmp_path / "cut", frames=(EMPTY, None))  # from the first frame with a body
    assert error == "" and cut_error == ""
    # the run that starts where the body appears finds it (the reference is no empty run)
    assert v.score_run(cut["points"][:, 0], cut["ok"][:, 0], cut["frame"], true)["fraction_ok"] >= 0.95
    after = whole["frame"] >= EMPTY
    assert not whole["ok"][~after].any()
    assert np.array_equal(whole["frame"][after], cut["frame"])
    assert np.array_equal(whole["ok"][after], cut["ok"])
    both = whole["ok"][after, 0] | cut["ok"][:, 0]
    assert np.abs(whole["points"][after][both] - cut["points"][both]).max() <= 0.01


def test_a_body_kept_inside_a_found_dish_writes_params_that_load_back(tmp_path):
    # the arena one body is kept inside is recorded beside the user's ``arena`` setting, never over it
    rec = replace(LARVA, background="rim", frames=6)
    data, error = v.run_sss(v.write_recording(rec, tmp_path / "clip"), tmp_path / "run")
    assert error == ""
    npz = tmp_path / "run" / "skeleton.npz"
    written = json.loads(str(np.load(npz)["params"]))
    assert written["arena"] == "auto" and written["arena_found"]["kind"] == "dish" and written["include"]
    assert params_from_skeleton(npz).arena == "auto"
