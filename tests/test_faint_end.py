"""The faint end of a tail, traced against the floor (sss.track.faint_end, ``faint_ends``): on a
grainy floor whose grain is as dark as the tail's tip, a thin line of known length beyond the body's
mask is followed to its true end, and nothing is added where the line is absent."""
from __future__ import annotations

import json
from dataclasses import replace

import cv2
import numpy as np
import pandas as pd
import pytest

from sss import SkeletonParams, skeletonize_video
from sss.curve import curve_length
from sss.errors import InputError
from sss.run.temporal import FLOOR_FILE, resolve_faint_ends
from sss.track.faint_end import BLUR, FaintFloor, complete_tip, extend_tip

SHAPE = (260, 240)
GRAIN, NOISE, TIP_CONTRAST = 8.0, 2.0, 6.0  # grey levels: the floor's grain, the camera's noise, the faint tip


def grainy_floor(seed=0) -> np.ndarray:
    """A static floor with grain as strong as the faint tip (blurred noise of GRAIN grey levels)."""
    rng = np.random.default_rng(seed)
    grain = cv2.GaussianBlur(rng.normal(0, 1, SHAPE).astype(np.float32), (0, 0), 1.2)
    return 170 + GRAIN * grain / grain.std()


def centreline(bend: float) -> np.ndarray:
    """[n, 2] points 0.25 px apart from (40, 80): 100 px straight, then an arc of ``bend`` rad over 40 px."""
    s = np.arange(0, 140, 0.25)
    angle = np.where(s < 100, 0.0, bend * (s - 100) / 40)
    step = np.stack((np.cos(angle), np.sin(angle)), axis=1) * 0.25
    return np.array([40.0, 80.0]) + np.vstack((np.zeros(2), np.cumsum(step, axis=0)[:-1]))


def frame_of(floor, line, faint_from: int, faint_to: int, seed=1, tip=TIP_CONTRAST, trunk=100.0) -> np.ndarray:
    """The floor with a dark body along ``line`` (points up to ``faint_from`` 8 px thick at ``trunk``
    grey levels, its first 20 px a 14 px head at 100, then a 2 px line of ``tip`` grey levels up to
    ``faint_to``) and camera noise."""
    body = np.zeros(SHAPE, np.float32)
    cv2.polylines(body, [np.round(line[:faint_from] * 4).astype(np.int32)], False, trunk, 8, cv2.LINE_AA, shift=2)
    cv2.polylines(body, [np.round(line[:80] * 4).astype(np.int32)], False, 100.0, 14, cv2.LINE_AA, shift=2)
    if faint_to > faint_from:
        cv2.polylines(body, [np.round(line[faint_from - 1:faint_to] * 4).astype(np.int32)], False, tip, 2,
                      cv2.LINE_AA, shift=2)
    noise = np.random.default_rng(seed).normal(0, NOISE, SHAPE)
    return np.clip(floor - body + noise, 0, 255).astype(np.uint8)


@pytest.mark.parametrize("bend", [0.0, 0.6])
def test_the_faint_tip_is_followed_to_its_end(bend):
    floor, line = grainy_floor(), centreline(bend)
    thick, end = 400, 480  # the thick body ends at 100 px (its round cap 4 px further), the true tip at 120 px
    frame = frame_of(floor, line, thick, end)
    extension = FaintFloor(floor).extend(frame, line[:thick + 16], "dark")  # the curve ends where the mask does
    assert len(extension) > 0
    true_tip = line[end - 1] + 1.0 * (line[end - 1] - line[end - 5])  # the line's cap: 1 px beyond
    assert np.hypot(*(extension[-1] - true_tip)) <= 3.0
    # every traced point lies on the faint line
    nearest = np.min(np.hypot(*(extension[:, None] - line[None, thick:end + 4]).transpose(2, 0, 1)), axis=1)
    assert nearest.max() <= 2.0


def test_nothing_is_traced_where_there_is_no_faint_tip():
    floor, line = grainy_floor(), centreline(0.0)
    # the curve ends where the body's mask does: on its round cap, 4 px beyond the centreline's end
    added = [len(FaintFloor(floor).extend(frame_of(floor, line, 400, 0, seed=k), line[:416], "dark"))
             for k in range(10)]
    # at most the blurred edge of a body 50 noise sigmas dark: twice the blur and a pixel
    assert max(added) <= 2 * BLUR + 1


def test_a_tip_is_continued_only_by_a_faint_part_not_by_its_own_blurred_edge():
    floor, line = grainy_floor(), centreline(0.0)
    curve = line[:416]  # ends on the round cap of the mask
    for k in range(10):
        # no faint tip: the blurred edge (up to 2 BLUR + 1 px, above) is no part of the body
        same, _ = extend_tip(FaintFloor(floor), curve, curve_length(curve), frame_of(floor, line, 400, 0, seed=k),
                             None, (0.0, 0.0), "dark")
        assert same is curve
    longer, length = extend_tip(FaintFloor(floor), curve, curve_length(curve), frame_of(floor, line, 400, 480),
                                None, (0.0, 0.0), "dark")
    assert np.hypot(*(longer[-1] - line[479])) <= 3.0 and length > curve_length(curve) + 10


def test_a_bright_body_is_traced_too():
    floor, line = grainy_floor(), centreline(0.0)
    bright = (340 - frame_of(floor, line, 400, 480).astype(float)).clip(0, 255).astype(np.uint8)
    extension = FaintFloor(340 - floor).extend(bright, line[:416], "bright")
    assert np.hypot(*(extension[-1] - line[479])) <= 3.0


def video_folder(tmp_path, frames: int, faint_to: int = 480, tip=TIP_CONTRAST, trunk=100.0):
    """An image folder: the body swimming sideways across the grainy floor, 2.5 px per frame (so
    each pixel of the floor is bare on most frames, as a temporal floor needs), the body as
    :func:`frame_of` draws it, its faint tip up to point ``faint_to`` of the centreline (none: 0)."""
    floor, folder = grainy_floor(), tmp_path / "video"
    folder.mkdir(parents=True)
    for k in range(frames):
        line = centreline(0.0) + [0, 2.5 * k - 60]
        cv2.imwrite(str(folder / f"{k:03d}.png"), frame_of(floor, line, 400, faint_to, seed=k, tip=tip, trunk=trunk))
    return folder


def test_faint_ends_floor_writes_the_floor_and_reaches_the_tip(tmp_path):
    folder = video_folder(tmp_path, 80)
    out = tmp_path / "out"
    npz = skeletonize_video(folder, out, SkeletonParams(faint_ends="floor", threshold="hysteresis"), progress=False,
                            preview=False)
    data = np.load(npz)
    params = json.loads(str(data["params"]))
    assert (out / FLOOR_FILE).exists() and params["faint_ends_requested"] == "floor"
    ok = data["ok"][:, 0]
    assert ok.mean() >= 0.9
    curves = data["points"][ok, 0]
    tips = centreline(0.0)[479] + [1.0, 0.0] + np.stack((np.zeros(ok.sum()), 2.5 * data["frame"][ok] - 60), axis=1)
    # the curve runs tail last or first: the tip is whichever end lies nearer
    error = np.minimum(np.hypot(*(curves[:, -1] - tips).T), np.hypot(*(curves[:, 0] - tips).T))
    assert np.median(error) <= 3.0
    off = np.load(skeletonize_video(folder, tmp_path / "off", SkeletonParams(threshold="hysteresis", faint_ends="off"),
                                    progress=False, preview=False))
    ok_off = off["ok"][:, 0]
    error_off = np.minimum(np.hypot(*(off["points"][ok_off, 0, -1] - tips[:ok_off.sum()]).T),
                           np.hypot(*(off["points"][ok_off, 0, 0] - tips[:ok_off.sum()]).T))
    assert np.median(error_off) >= 12  # hysteresis alone stops where the thick body ends, 16 px short


@pytest.mark.parametrize("faint_to, missed", [(480, True), (0, False)])
def test_a_hysteresis_mask_that_misses_a_faint_tail_is_flagged(tmp_path, faint_to, missed):
    # faint_ends auto on a hysteresis mask: nothing traced, the floor checks each frame's tail. As on the
    # shared larva, the head is the darkest (the hysteresis' core), the trunk less, and the tip, a quarter
    # of the head's contrast, is under the hysteresis' lenient level and holds about a third of the trunk's
    folder = video_folder(tmp_path, 40, faint_to, tip=25.0, trunk=40.0)
    data = np.load(skeletonize_video(folder, tmp_path / "out", SkeletonParams(threshold="hysteresis"),
                                     progress=False, preview=False))
    params = json.loads(str(data["params"]))
    assert params["faint_check"].endswith(FLOOR_FILE) and params["faint_ends"] == "off"
    reasons = pd.read_csv(tmp_path / "out" / "frames.csv", keep_default_na=False).reason
    flagged = reasons.str.contains("faint_extension").mean()
    if missed:  # the tip is 20 px of the 124 px body: beyond max_extension (10 %); no frame is ok
        # (at most one borderline frame in 40 ok: the tip is as dark as the floor's grain; there the
        # completed tip holds 86 % of the body)
        assert flagged >= 0.8 and data["ok"].sum() <= 1
    else:  # the blurred edge of the body's cap is no tail: the run is the one without the check
        off = np.load(skeletonize_video(folder, tmp_path / "off", SkeletonParams(threshold="hysteresis",
                                                                                 faint_ends="off"),
                                        progress=False, preview=False))
        # (a frame flagged for another reason may be flagged faint_extension too: the check adds no flag)
        assert not (reasons == "faint_extension").any()
        assert data["ok"].mean() >= 0.5 and (data["ok"] == off["ok"]).all()


def test_faint_ends_resolution(tmp_path):
    short = video_folder(tmp_path, 4)
    with pytest.raises(InputError, match="faint_ends: floor"):
        resolve_faint_ends(short, SkeletonParams(faint_ends="floor"), {}, tmp_path / "a")
    # auto: only where threshold auto chose the sensitive mask, and only in a long enough video
    auto, adaptive, hysteresis = SkeletonParams(), {"segmentation": {"chosen": "adaptive"}}, \
        {"segmentation": {"chosen": "hysteresis"}}
    assert resolve_faint_ends(short, auto, adaptive, tmp_path / "b")[0].faint_ends == "off"
    longer = video_folder(tmp_path / "long", 12)
    assert resolve_faint_ends(longer, auto, hysteresis, tmp_path / "c")[0].faint_ends == "off"
    # on a hysteresis mask, and on any threshold the user gives, the floor checks instead of tracing
    checked = resolve_faint_ends(longer, replace(auto, threshold="hysteresis"), hysteresis, tmp_path / "e")[0]
    assert checked.faint_ends == "off" and checked.faint_check.endswith(FLOOR_FILE)
    for k, given in enumerate(["otsu", "adaptive", 40]):
        checked = resolve_faint_ends(longer, replace(auto, threshold=given), {}, tmp_path / f"f{k}")[0]
        assert checked.faint_ends == "off" and checked.faint_check.endswith(FLOOR_FILE)
    resolved, notes = resolve_faint_ends(longer, auto, adaptive, tmp_path / "d")
    assert resolved.faint_ends.endswith(FLOOR_FILE) and notes["faint_ends_requested"] == "auto"


@pytest.mark.parametrize("value", ["sometimes", 3, "floor.txt"])
def test_a_wrong_faint_ends_is_refused(value):
    with pytest.raises(InputError, match="faint_ends"):
        SkeletonParams(faint_ends=value)


def test_a_floor_image_of_the_wrong_size_is_refused_before_any_work(tmp_path):
    folder = video_folder(tmp_path, 2)
    small = tmp_path / "floor.png"
    cv2.imwrite(str(small), np.full((10, 10), 200, np.uint8))
    with pytest.raises(InputError, match="floor image"):
        skeletonize_video(folder, tmp_path / "out", SkeletonParams(faint_ends=str(small)), progress=False)
    with pytest.raises(InputError, match="cannot read the floor image"):
        skeletonize_video(folder, tmp_path / "out", SkeletonParams(faint_ends=str(tmp_path / "none.png")),
                          progress=False)


def test_a_floor_image_given_is_traced_against(tmp_path):
    folder = video_folder(tmp_path, 3)
    floor = tmp_path / "empty.png"
    cv2.imwrite(str(floor), np.clip(grainy_floor(), 0, 255).astype(np.uint8))
    data = np.load(skeletonize_video(folder, tmp_path / "out", SkeletonParams(faint_ends=str(floor),
                                                                             threshold="hysteresis"),
                                     progress=False, preview=False))
    ok = data["ok"][:, 0]
    tips = centreline(0.0)[479] + [1.0, 0.0] + np.stack((np.zeros(ok.sum()), 2.5 * data["frame"][ok] - 60), axis=1)
    error = np.minimum(np.hypot(*(data["points"][ok, 0, -1] - tips).T), np.hypot(*(data["points"][ok, 0, 0] - tips).T))
    assert ok.any() and np.median(error) <= 3.0


def test_the_taper_of_a_wedge_is_the_ratio_of_its_widths_a_fifth_of_the_way_in():
    # a straight body 200 px long whose half-width falls linearly from 12 px (head) to 4 px (tail):
    # a fifth of the way in from each end it is 10.4 and 5.6 px wide, a ratio of 1.857
    from sss.fields import distance_field
    from sss.track.curves import taper

    mask = np.zeros((60, 240), np.uint8)
    cv2.fillPoly(mask, [np.array([[20, 30 - 12], [220, 30 - 4], [220, 30 + 4], [20, 30 + 12]], np.int32)], 1)
    D = distance_field(mask.astype(bool))
    head = np.column_stack((np.linspace(20, 120, 201), np.full(201, 30.0)))
    tail = np.column_stack((np.linspace(220, 120, 201), np.full(201, 30.0)))
    assert taper(head, tail, D) == pytest.approx(10.4 / 5.6, rel=0.08)
    assert taper(tail, head, D) == pytest.approx(5.6 / 10.4, rel=0.08)
    assert np.isnan(taper(head[:5], tail, D))  # a path under 8 px has no width to measure


def test_the_floor_check_looks_for_a_faint_tail_only_on_a_body_that_tapers_to_it():
    floor = FaintFloor(np.full((8, 8), 200, np.uint8), trace=False)
    assert all(floor.tapers_to_its_tip(1.0) for _ in range(4))  # too few frames known: checked
    assert not floor.tapers_to_its_tip(1.0)  # ends alike (a worm): what continues an end is its track
    assert not floor.tapers_to_its_tip(float("nan"))
    for _ in range(25):
        answer = floor.tapers_to_its_tip(2.2)  # a larva's head is twice as wide as its tail
    assert answer


def test_a_tip_end_off_the_frame_is_left_as_it_is():
    gray = np.full((40, 40), 170, np.uint8)
    curve = np.column_stack([np.linspace(-80.0, -60.0, 50), np.full(50, 20.0)])  # wholly off the frame
    D = np.zeros((5, 5), np.float32)
    out, length = complete_tip(gray, curve, 20.0, D, (0.0, 0.0), "dark", 5.0)
    assert out is curve and length == 20.0


def test_a_trace_ends_at_the_half_maximum_of_a_sharp_tip_not_on_the_noise_beyond():
    from statistics import NormalDist

    from sss.track.faint_end import line_end

    # a tip of 30 noise sigmas whose edge, at x = 10, is blurred 1.7 px; then the noise ridge a trace
    # carries on along (2.3 sigmas) for 6 px: the body ends at the last point above half of the tip
    x = np.arange(20.0)
    edge = np.array([30 * NormalDist().cdf((10 - v) / 1.7) for v in x])
    ridge = np.where(x > 12, 2.3, 0.0)
    kept = line_end(np.maximum(edge, ridge), 1.0)
    assert kept == 11 and edge[kept - 1] >= 15 > edge[kept]
    # a faint part beyond the sharp tip that stands out (5 sigmas, twice the trace's stop level): kept
    faint = np.maximum(edge, np.where(x > 10, 5.0, 0.0))
    assert line_end(faint, 1.0) == len(x)
    # a fin that fades from 10 sigmas to the noise: no sharp fall from a contrasted tip, all of it kept
    fade = np.concatenate((np.linspace(10, 2.5, 14), np.full(6, 2.3)))
    assert line_end(fade, 1.0) == len(fade)


class _Result:
    """The part of a FrameResult the floor's judgement reads: one arm's reasons and length."""

    def __init__(self, length, why=()):
        self.reasons, self.lengths = [list(why)], np.array([float(length)])


def test_the_first_frames_are_judged_with_the_frames_after_them():
    # a mask 66 px long on every frame; the check sees the faint tail beyond it from the fourth frame
    # on: the first three, ok on their own, are flagged once five frames have missed it, and a first
    # frame as long as the whole body (80 px, beyond max_extension of 66) stays ok
    from sss.run.sequential import OpeningFrames

    floor = FaintFloor(np.full(SHAPE, 170.0), trace=False)
    opening = OpeningFrames(floor, 0.1)
    results = [_Result(80)] + [_Result(66) for _ in range(3)] + [_Result(66, ["faint_extension"]) for _ in range(5)]
    for k, result in enumerate(results):
        floor.judge_with_the_recent(result, 0.1)  # as the tracker's check does, frame by frame
        opening.add(k, result, None)
        assert len(opening.ready) == (0 if k < 8 else 9)  # held until the fifth miss
    assert [index for index, _, _ in opening.ready] == list(range(9))
    assert [r.reasons[0] for _, r, _ in list(opening.ready)[:4]] == [[]] + [["faint_extension"]] * 3
    later = _Result(66)
    opening.add(9, later, None)
    assert opening.ready[-1] == (9, later, None) and not opening.held  # nothing held after


def test_no_more_first_frames_are_held_than_the_floor_judges_by():
    from sss.run.sequential import OpeningFrames
    from sss.track.faint_end import TAPER_FRAMES

    opening = OpeningFrames(FaintFloor(np.full(SHAPE, 170.0), trace=False), 0.1)
    for k in range(TAPER_FRAMES):
        assert not opening.ready
        opening.add(k, _Result(0, ["empty_mask"]), None)  # (checked: none)
    assert len(opening.ready) == TAPER_FRAMES
    traced = OpeningFrames(FaintFloor(np.full(SHAPE, 170.0)), 0.1)  # a floor that traces: nothing held
    traced.add(0, "r", None)
    assert list(traced.ready) == [(0, "r", None)]
