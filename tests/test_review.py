"""The review sheet (issue 18): it finds exactly the stretches planted in a run, and each stretch's
corrections line, applied, settles it."""
import csv

import cv2
import numpy as np
import pandas as pd
import pytest
import yaml

from conftest import write_video
from sss.cli import main
from sss.io.output import CSV_COLUMNS
from sss.io.skeleton_file import save_skeleton
from sss.params import SkeletonParams
from sss.review import Run, find_stretches, review
from sss.run import skeletonize_corrected, skeletonize_video
from sss.run.corrected import write_corrected
from sss.synth import shapes
from sss.track.corrections import parse_corrections

PARAMS = SkeletonParams(n_points=100)


def plant(folder, frames, arms=1, reasons=None, swapped=(), source="missing.mp4"):
    """A run folder whose arms are straight lines drifting right; ``reasons`` {frame: [reason, ...]}
    (every arm), ``swapped`` frames with head and tail the other way round."""
    folder.mkdir(parents=True, exist_ok=True)
    n = 50
    points = np.zeros((frames, arms, n, 2), np.float32)
    for k in range(frames):
        for a in range(arms):
            start, end = np.array([100.0 + k, 100 + 60 * a]), np.array([300.0 + k, 120 + 60 * a])
            line = start + np.linspace(0, 1, n)[:, None] * (end - start)
            points[k, a] = line[::-1] if k in swapped else line
    basal, tips = points[:, 0, 0], points[:, :, -1]
    why = {k: list(v) for k, v in (reasons or {}).items()}
    ok = np.array([[k not in why] * arms for k in range(frames)])
    params = {"arms": arms, "n_points": n, "source": source, "roi": None, "channel": "gray"}
    save_skeleton(folder / "skeleton.npz", points, basal, tips, ok, np.arange(frames), 25.0, params)
    with open(folder / "frames.csv", "w", newline="") as f:
        table = csv.writer(f)
        table.writerow(CSV_COLUMNS)
        for k in range(frames):
            for a in range(arms):
                table.writerow([k, a + 1, "flagged" if k in why else "ok", ";".join(why.get(k, [])), "200.000",
                                1000, *basal[k], *tips[k, a], "1.0"])
    return folder


def found(folder):
    return [(s.kind, s.start, s.stop) for s in find_stretches(Run.load(folder))]


def fixes_of(folder):
    """Each stretch's first corrections line, as index.csv gives it."""
    return list(pd.read_csv(folder / "review" / "index.csv", keep_default_na=False)["fix"])


PLANTED = {**{k: ["empty_mask"] for k in range(10, 14)}, 20: ["tip_jump"], 21: ["tip_jump", "basal_jump"],
           30: ["low_contrast"], 32: ["low_contrast"], **{k: ["empty_mask", "dropped_by_user"] for k in (50, 51, 52)}}


def test_finds_exactly_the_planted_stretches(tmp_path):
    run = plant(tmp_path / "run", 60, reasons=PLANTED, swapped=range(40, 46))
    assert found(run) == [("flagged", 10, 13), ("jump", 20, 21), ("flagged", 30, 32), ("orientation", 40, 45)]
    stretches = find_stretches(Run.load(run))
    assert [s.lines()[0] for s in stretches] == [
        "drop: [10, 13]", "restart: {frame: 20, basal: [122.0, 100.0], tips: [[322.0, 120.0]]}",
        "drop: [30, 32]", "flip: [40, 45]"]
    assert stretches[1].lines()[1] == "drop: [20, 21]"
    assert stretches[1].reasons == ["basal_jump", "tip_jump"]


def test_applied_fixes_settle_every_stretch(tmp_path):
    run = plant(tmp_path / "run", 60, reasons=PLANTED, swapped=range(40, 46))
    review(run)
    lines = fixes_of(run)
    entries = [yaml.safe_load(line) for line in lines if not line.startswith("restart")]  # restarts: below
    entries.append(yaml.safe_load("drop: [20, 21]"))
    write_corrected([run], run, parse_corrections(entries))
    assert found(run) == []
    review(run)
    assert fixes_of(run) == [] and not list((run / "review").glob("*.png"))


def test_contacts_of_several_arms(tmp_path):
    run = plant(tmp_path / "run", 20, arms=2, reasons={k: ["arms_share_tip"] for k in range(5, 9)},
                swapped=range(12, 15))  # no orientation stretches with several arms
    stretches = find_stretches(Run.load(run))
    assert [(s.kind, s.start, s.stop) for s in stretches] == [("contact", 5, 8)]
    assert stretches[0].lines() == ["drop: [5, 8]", "restart: {frame: 9, basal: [104.0, 100.0], "
                                                    "tips: [[304.0, 120.0], [304.0, 180.0]]}"]


def test_sheets_index_and_limit_without_the_video(tmp_path):
    run = plant(tmp_path / "run", 60, reasons=PLANTED, swapped=range(40, 46))
    index = review(run, tmp_path / "sheets", limit=2)
    pngs = sorted(p.name for p in (tmp_path / "sheets").glob("*.png"))
    assert pngs == ["stretch_01_flagged_10-13.png", "stretch_04_orientation_40-45.png"]  # the longest two
    text = index.read_text()
    assert "| 2 | jump | 20-21 (2) |" in text and "(not drawn)" in text
    assert "# - flip: [40, 45]" in (tmp_path / "sheets" / "corrections.yaml").read_text()
    image = cv2.imread(str(tmp_path / "sheets" / pngs[0]))
    assert image.shape[1] == 1200 and image.shape[0] > 200


@pytest.fixture(scope="module")
def blanked(tmp_path_factory):
    """30 frames of the S-shaped tube with frames 10-13 blank, and its run."""
    folder = tmp_path_factory.mktemp("review")
    rng = np.random.default_rng(1)
    frames = [shapes.render(shapes.s_shape(2 * np.pi * i / 120), rng) for i in range(30)]
    for k in range(10, 14):
        frames[k] = np.full_like(frames[k], 200)
    path = write_video(folder / "blank.mp4", frames)
    skeletonize_video(path, folder / "run", PARAMS, progress=False)
    return path, folder


def test_blank_frames_are_one_stretch_and_its_line_fixes_it(blanked):
    path, folder = blanked
    assert main(["review", str(folder / "run")]) == 0
    assert found(folder / "run") == [("flagged", 10, 13)]
    sheet = cv2.imread(str(folder / "run" / "review" / "stretch_01_flagged_10-13.png"))
    assert sheet is not None and sheet.shape[1] == 1200
    [line] = fixes_of(folder / "run")
    assert line == "drop: [10, 13]"
    skeletonize_corrected(path, folder / "fixed", PARAMS, parse_corrections([yaml.safe_load(line)]), progress=False)
    assert found(folder / "fixed") == []
    table = pd.read_csv(folder / "fixed" / "frames.csv", keep_default_na=False)
    assert list(table.loc[table["status"] == "flagged", "frame"]) == [10, 11, 12, 13]
    assert set(table.loc[table["status"] == "flagged", "reason"]) == {"empty_mask;dropped_by_user"}


def test_a_jump_is_fixed_by_its_restart_line(tmp_path):
    """The body (the S shape at 0.4 of its size, 207 px) jumps 150 px down at frame 15, farther than
    half its length: one jump stretch, whose restart line (the points found right after it) makes
    every frame ok."""
    rng = np.random.default_rng(2)
    truth = [[(0.4 * c + [150.0, 40.0 + 150.0 * (i >= 15)], r) for c, r in shapes.s_shape(2 * np.pi * i / 120)]
             for i in range(24)]
    path = write_video(tmp_path / "jump.mp4", [shapes.render(t, rng) for t in truth])
    skeletonize_video(path, tmp_path / "run", PARAMS, progress=False)
    stretches = find_stretches(Run.load(tmp_path / "run"))
    assert [(s.kind, s.start) for s in stretches] == [("jump", 15)]
    fix = stretches[0].lines()[0]
    assert fix.startswith("restart: {frame: 15, ")
    npz = skeletonize_corrected(path, tmp_path / "fixed", PARAMS, parse_corrections([yaml.safe_load(fix)]),
                                progress=False)
    assert np.load(npz)["ok"].all() and found(tmp_path / "fixed") == []


def test_review_page_data_round_trip_and_bounds():
    """The page's arrays (sss.review_page.data): curves in quarter pixels, NaN kept; a long run's images bounded."""
    import base64

    from sss.review import Stretch
    from sss.review_page import data

    points = np.array([[[[1.3, 2.6], [np.nan, 4.0], [5.1, 6.2]]]], np.float32)
    rows = data.chunk_rows(points, points[:, 0, 0], points[:, :, -1], data.curve_indices(3))
    back = np.frombuffer(base64.b64decode(data.b64(rows, np.int16)), "<i2").astype(float)
    values = np.where(back == data.MISSING, np.nan, back / data.QUARTER)
    np.testing.assert_allclose(values, [1.25, 2.5, 5.0, 6.25, 1.25, 2.5, np.nan, 4.0, 5.0, 6.25])
    stretches = [Stretch("flagged", k, k + 3, k, k + 3, ["x"]) for k in range(500, 100_000, 1000)]
    chosen = data.image_rows(100_000, stretches)
    assert len(chosen) <= 1500 and {500, 503, 495, 508} <= set(chosen.tolist())
    assert list(data.image_rows(30, stretches)) == list(range(30))
    assert data.frame_numbers(np.arange(5, 9)) == {"start": 5} and "list" in data.frame_numbers(np.array([0, 2]))


def test_a_run_of_several_animals_is_reviewed_one_animal_at_a_time(tmp_path):
    from sss.errors import InputError

    points = np.zeros((4, 2, 1, 10, 2), np.float32)
    save_skeleton(tmp_path / "skeleton.npz", points, points[:, :, 0, 0], points[:, :, :, -1],
                  np.ones((4, 2, 1), bool), np.arange(4), 25.0, {"animals": 2})
    with pytest.raises(InputError, match="holds 2 animals: review one animal at a time"):
        Run.load(tmp_path)
