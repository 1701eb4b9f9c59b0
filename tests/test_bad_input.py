"""Bad input: a clear one-line error (exit code 2, no traceback) or a flagged frame."""
import subprocess
import sys

import cv2
import numpy as np
import pandas as pd
import pytest
from conftest import write_video

from sss.errors import InputError
from sss.params import SkeletonParams
from sss.run import skeletonize_video
from sss.synth import shapes
from sss.track import Tracker


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "sss.cli", *map(str, args)], capture_output=True, text=True)


def assert_one_line_error(proc, *words):
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("sss: error:"), proc.stderr
    for word in words:
        assert word in lines[0]


def test_missing_file(tmp_path):
    assert_one_line_error(run_cli("skeletonize", tmp_path / "nope.mp4", "-o", tmp_path / "o"), "not found", "nope.mp4")


def test_corrupt_video(tmp_path):
    bad = tmp_path / "broken.avi"
    bad.write_bytes(b"RIFF\x00\x00\x00\x00AVI garbage" * 100)
    assert_one_line_error(run_cli("skeletonize", bad, "-o", tmp_path / "o"), "broken.avi")


def test_too_few_arm_ends_for_the_automatic_start_says_so(tmp_path):
    # a round blob has no three separate arm ends: the run says so (it used to stop on a TypeError,
    # the message meant for a basal point given off the body formatting the None of one not given)
    frames = tmp_path / "blob"
    frames.mkdir()
    for k in range(3):
        image = np.full((100, 120), 200, np.uint8)
        cv2.circle(image, (60, 50), 25, 40, -1)
        cv2.imwrite(str(frames / f"{k:03d}.png"), image)
    assert_one_line_error(run_cli("skeletonize", frames, "-o", tmp_path / "o", "--arms", "3", "--no-progress"),
                          "fewer than 3 separate arm ends", "--arms")


def test_start_point_outside_the_body(s_video, tmp_path):
    path, _ = s_video
    proc = run_cli("skeletonize", path, "-o", tmp_path / "o", "--basal", "5", "5", "--tip", "300", "240",
                   "--basal-mode", "max-distance", "--polarity", "dark")
    assert_one_line_error(proc, "basal", "(5.0, 5.0)", "outside the body")


@pytest.mark.parametrize("threshold, words", [("otsu", ("background", "--polarity")),
                                               ("hysteresis", ("basal", "(5.0, 5.0)", "outside the body"))])
def test_start_point_on_the_background_with_automatic_polarity(s_video, tmp_path, threshold, words):
    # Otsu's polarity follows the class under the point, so the background becomes the body;
    # hysteresis takes the side of the strong outliers, and the point is then off the body
    path, _ = s_video
    proc = run_cli("skeletonize", path, "-o", tmp_path / "o", "--basal", "5", "5", "--basal-mode", "max-distance",
                   "--threshold", threshold)
    assert_one_line_error(proc, *words)


def test_wrong_parameter_type_names_the_parameter():
    with pytest.raises(InputError, match="epsilon"):
        SkeletonParams(epsilon=-3)
    with pytest.raises(InputError, match="unknown skeletonize parameter.*colour"):
        SkeletonParams.from_dict({"colour": "red"})
    with pytest.raises(InputError, match="tips"):
        SkeletonParams(arms=2, tips=[(1, 2)])


def test_bad_frame_range_on_the_command_line(s_video, tmp_path):
    path, _ = s_video
    proc = run_cli("skeletonize", path, "-o", tmp_path / "o", "--frames", "abc")
    assert proc.returncode == 2 and "START:STOP" in proc.stderr


def test_empty_frame_is_flagged_and_tracking_continues(tmp_path):
    rng = np.random.default_rng(0)
    frames = [shapes.render(shapes.s_shape(0.01 * i), rng) for i in range(6)]
    frames[3] = np.full_like(frames[0], 200)  # the body is gone in frame 3
    path = write_video(tmp_path / "gap.mp4", frames)
    skeletonize_video(path, tmp_path / "o", SkeletonParams(n_points=50), progress=False)
    table = pd.read_csv(tmp_path / "o" / "frames.csv")
    assert table.loc[3, "reason"] == "empty_mask" and table.loc[3, "status"] == "flagged"
    assert (table.drop(index=3).status == "ok").all()
    points = np.load(tmp_path / "o" / "skeleton.npz")["points"]
    assert np.isnan(points[3]).all() and np.isfinite(points[4]).all()  # flagged, never filled


def test_body_touching_the_border_is_flagged(rng):
    arms = [(a + [-150, 0], r) for a, r in shapes.straight(0.0)]  # pushed out of the left edge
    result = Tracker(SkeletonParams())(shapes.render(arms, rng), 0)
    assert "touches_border" in result.reasons[0]


def test_coiled_body_is_flagged_not_silently_wrong(rng):
    # a body that closes on itself (two half rings drawn as two tubes): the enclosed hole is
    # filled and the frame flagged
    t = np.linspace(0, np.pi, 500)
    halves = [(np.column_stack([320 + 80 * np.cos(t + k * np.pi), 240 + 80 * np.sin(t + k * np.pi)]),
               np.full(500, 8.0)) for k in (0, 1)]
    result = Tracker(SkeletonParams())(shapes.render(halves, rng), 0)
    assert "self_contact" in result.reasons[0]
