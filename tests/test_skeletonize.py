"""The skeletonizer against ground truth: tapered tubes along known curves (issue 2's bar)."""
import json

import cv2
import numpy as np
import pandas as pd
import pytest

from sss.params import SkeletonParams
from sss.run import skeletonize_video
from sss.synth import shapes
from sss.track import Tracker

SINGLE = ["straight", "arc", "s_shape", "spiral"]


def skeletonize_frame(arms, rng, automatic):
    params = SkeletonParams(arms=len(arms)) if automatic else SkeletonParams(
        arms=len(arms), basal=tuple(arms[0][0][0]), tips=[tuple(a[0][-1]) for a in arms],
        basal_mode="max-distance")
    return Tracker(params)(shapes.render(arms, rng), 0)


@pytest.mark.parametrize("automatic", [False, True], ids=["given-points", "automatic-start"])
@pytest.mark.parametrize("name", SINGLE + ["star"])
def test_curve_and_tip_accuracy(name, automatic, rng):
    arms = shapes.SHAPES[name](0.3)
    result = skeletonize_frame(arms, rng, automatic)
    assert result.ok.all(), result.reasons
    # in the automatic mode a single arm's curve runs to the body's ends: leave the basal cap out
    exclude = arms[0][1][0] + 1 if automatic and len(arms) == 1 else 0.0
    errors = np.concatenate([shapes.curve_errors(c, *arm, exclude_start=exclude)
                             for c, arm in zip(result.points, arms)])
    assert errors.mean() <= 0.3
    assert np.percentile(errors, 99) <= 1.0
    for tip, arm in zip(result.tips, arms):
        assert np.hypot(*(tip - shapes.extreme_point(*arm))) <= 1.5
    spacing = np.hypot(*np.diff(result.points[0], axis=0).T)
    assert np.allclose(spacing, spacing.mean(), rtol=0.01)  # N equally spaced points


def test_automatic_start_orders_star_arms_clockwise_from_top(rng):
    arms = shapes.star(0.0)
    result = skeletonize_frame(arms, rng, automatic=True)
    truth = np.array([shapes.extreme_point(*a) for a in arms])
    assert np.allclose(result.tips, truth, atol=1.5)  # arm k found as arm k


def test_automatic_start_puts_the_basal_point_at_the_thick_end(rng):
    arms = shapes.s_shape(0.0)
    result = skeletonize_frame(arms, rng, automatic=True)
    centreline, radius = arms[0]
    thick_end = centreline[0] - radius[0] * (centreline[1] - centreline[0]) / np.hypot(*(centreline[1] - centreline[0]))
    assert np.hypot(*(result.basal - thick_end)) < 2.0


def test_moving_star_keeps_arm_identity(rng):
    tracker = Tracker(SkeletonParams(arms=5))
    for i in range(40):
        arms = shapes.star(2 * np.pi * i / 100)
        result = tracker(shapes.render(arms, rng), i)
        truth = np.array([shapes.extreme_point(*a) for a in arms])
        assert result.ok.all(), (i, result.reasons)
        assert np.hypot(*(result.tips - truth).T).max() <= 1.5, i


def test_video_outputs(s_video, tmp_path):
    path, truth = s_video
    npz = skeletonize_video(path, tmp_path / "out", SkeletonParams(n_points=200), progress=False)
    data = np.load(npz)
    assert data["points"].shape == (30, 1, 200, 2) and data["points"].dtype == np.float32
    assert data["basal"].shape == (30, 2) and data["tips"].shape == (30, 1, 2)
    assert data["ok"].all() and list(data["frame"]) == list(range(30))
    assert float(data["fps"]) == pytest.approx(25.0)
    params = json.loads(str(data["params"]))
    assert params["basal_mode"] == "end" and len(params["tips"]) == 1 and params["complete"]
    for k in (0, 29):
        err = shapes.curve_errors(data["points"][k, 0], *truth[k][0], exclude_start=truth[k][0][1][0] + 1)
        assert err.mean() < 0.4  # video compression costs a little
    table = pd.read_csv(tmp_path / "out" / "frames.csv")
    assert list(table.columns[:4]) == ["frame", "arm", "status", "reason"] and len(table) == 30
    assert (table.status == "ok").all()
    assert cv2.imread(str(tmp_path / "out" / "preview.png")) is not None


def test_image_folder_tiff_and_single_image_give_the_same_curve(s_video, tmp_path):
    path, _ = s_video
    cap = cv2.VideoCapture(str(path))
    frames = [cap.read()[1] for _ in range(3)]
    folder = tmp_path / "frames"
    folder.mkdir()
    for i, f in enumerate(frames):
        cv2.imwrite(str(folder / f"img_{i:03d}.png"), f)
    cv2.imwritemulti(str(tmp_path / "stack.tif"), [cv2.cvtColor(f, cv2.COLOR_BGR2GRAY) for f in frames])
    outs = {}
    for name, source in [("video", path), ("folder", folder), ("tiff", tmp_path / "stack.tif")]:
        params = SkeletonParams(n_points=100, frames=(0, 3))
        outs[name] = np.load(skeletonize_video(source, tmp_path / name, params, progress=False))["points"]
    assert np.allclose(outs["video"], outs["folder"], atol=1e-4)
    assert np.allclose(outs["video"], outs["tiff"], atol=1e-4)
    single = np.load(skeletonize_video(folder / "img_000.png", tmp_path / "one", SkeletonParams(n_points=100),
                                       progress=False))["points"]
    assert np.allclose(single[0], outs["video"][0], atol=1e-4)


def test_region_of_interest_keeps_frame_coordinates_of_the_crop(s_video, tmp_path):
    path, _ = s_video
    # Otsu: the same segmentation whatever the crop (hysteresis measures the noise of the whole
    # frame it is given, which moves the faint edge by up to 0.1 px), so this tests the coordinates only
    full = np.load(skeletonize_video(path, tmp_path / "a", SkeletonParams(n_points=100, frames=(0, 2), threshold="otsu"),
                                     progress=False))["points"]
    roi = np.load(skeletonize_video(path, tmp_path / "b", SkeletonParams(n_points=100, frames=(0, 2), threshold="otsu",
                                                                          roi=(50, 100, 540, 300)),
                                    progress=False))["points"]
    # points are in the coordinates of the region of interest
    assert np.allclose(roi + [50, 100], full, atol=0.05)


def test_automatic_start_finds_the_ends_of_a_body_filmed_close(rng):
    # a fish filmed close: 36 px in half-width at its head, 800 px long. The speed exp(alpha D) then
    # spans 1e7 and its travel time is flat in the middle: the start's path from end to end stalled
    # near the head, the start's ends came out wrong and the first frame was flagged as a jump from
    # them (sss.track.start.geodesic)
    t = np.linspace(0.0, 1.0, 400)[:, None]
    centreline = np.hstack((60 + 800 * t, 200 + 30 * np.sin(np.pi * t)))
    radius = 36.0 - 28.0 * t[:, 0]
    arms = [(centreline, radius)]
    tracker = Tracker(SkeletonParams())
    result = tracker(shapes.render(arms, rng, shape=(416, 960)), 0)
    assert result.ok.all(), result.reasons
    head = centreline[0] - radius[0] * (centreline[1] - centreline[0]) / np.hypot(*(centreline[1] - centreline[0]))
    for found in (result.basal, tracker.start_points["basal"]):
        assert np.hypot(*(np.asarray(found) - head)) < 3.0
    for found in (result.tips[0], tracker.start_points["tips"][0]):
        assert np.hypot(*(np.asarray(found) - shapes.extreme_point(*arms[0]))) < 3.0
