"""sss inspect: the contact sheet's grid, its table, and the recommendation on a body whose faint
tail only the hysteresis threshold keeps."""
import csv
import dataclasses

import cv2
import numpy as np
import pytest
from conftest import write_video

from sss import inspect
from sss.cli import main
from sss.segment import METHODS
from sss.synth.render import body_coverage, compose_frame
from sss.synth.shapes import STYLE
from sss.track import FrameResult

SHAPE = (240, 400)  # (H, W)
PHASES = (0.0, 0.15, 0.3)  # the folder's three frames
#: the tube: a thick core (radius 14 px) for the first half, then a thin tail (radius 3 -> 1.5 px)
#: of 35 % of the core's contrast, under 30 % uneven light. Otsu and the adaptive threshold keep the
#: core only, the triangle threshold loses part of the tail to the uneven background, hysteresis keeps it.
CORE_RADIUS, TAIL_OPACITY = 14.0, 0.35
STYLE_UNEVEN = dataclasses.replace(STYLE, gradient=0.3)


def tube(phase):
    """Centreline [M, 2] (x, y px) and half-width [M] px of the tube, and the core's points (bool [M])."""
    s = np.linspace(0, 1, 500)
    xy = np.column_stack([40 + 320 * s, 120 + 30 * np.sin(np.pi * s + phase)])
    core = s <= 0.5
    return xy, np.where(core, CORE_RADIUS, 3.0 * (1.5 - s)), core


def faint_tail_frame(phase, rng, opacity=TAIL_OPACITY):
    """uint8 [H, W]: the tube, core opaque, tail at ``opacity``."""
    xy, radius, core = tube(phase)
    body = body_coverage([xy[core]], [radius[core]], SHAPE)
    tail = body_coverage([xy[~core]], [radius[~core]], SHAPE)
    return compose_frame(np.maximum(body, opacity * tail), STYLE_UNEVEN, rng)


def body_length(phase):
    """End to end along the centreline, round caps included, px."""
    xy, radius, _ = tube(phase)
    return float(np.hypot(*np.diff(xy, axis=0).T).sum() + radius[0] + radius[-1])


def table(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def assert_grid(png, title, n_rows, n_columns):
    """The sheet is the title strip above n_rows x n_columns cells of a SHAPE frame."""
    sheet = cv2.imread(str(png))
    cell_h, cell_w = inspect.cell_shape(SHAPE)
    assert sheet.shape[1] == n_columns * cell_w
    assert sheet.shape[0] == inspect.title_height(title, sheet.shape[1]) + n_rows * cell_h


@pytest.fixture
def folder(tmp_path):
    """Three frames of the faint-tailed tube as a PNG folder."""
    rng = np.random.default_rng(0)
    path = tmp_path / "frames"
    path.mkdir()
    for i, phase in enumerate(PHASES):
        cv2.imwrite(str(path / f"{i:03d}.png"), faint_tail_frame(phase, rng))
    return path


def test_folder_faint_tail_recommends_hysteresis(folder, tmp_path):
    png, csv_path, best, line = inspect.inspect_video(folder, tmp_path / "out")
    rows = table(csv_path)
    # 3 frames: no median row (fewer than MIN_MEDIAN_FRAMES); one cell per method and frame
    assert [(r["method"], int(r["frame"])) for r in rows] == [(m, f) for m in METHODS for f in (0, 1, 2)]
    assert_grid(png, f"{folder.name}: {line}", len(METHODS), 3)
    truth = [body_length(p) for p in PHASES]
    lengths = {m: [float(r["length_px"]) for r in rows if r["method"] == m] for m in METHODS}
    # hysteresis covers the body end to end; otsu and adaptive stop at the core (56 % of it), triangle
    # in the tail
    assert all(abs(got - true) < 0.05 * true for got, true in zip(lengths["hysteresis"], truth))
    for method, most in (("otsu", 0.6), ("adaptive", 0.6), ("triangle", 0.9)):
        assert all(got < most * true for got, true in zip(lengths[method], truth)), method
    assert best.label == "hysteresis" and "--threshold hysteresis" in line


def test_video_has_a_median_row_and_six_frames(tmp_path):
    rng = np.random.default_rng(1)
    video = write_video(tmp_path / "tube.mp4", [faint_tail_frame(0.05 * i, rng) for i in range(12)])
    png, csv_path, _, line = inspect.inspect_video(video, tmp_path / "out")
    rows = table(csv_path)
    labels = list(METHODS) + ["median"]
    frames = [0, 2, 4, 7, 9, 11]  # six spread over 0..11, first and last included
    assert [(r["method"], int(r["frame"])) for r in rows] == [(m, f) for m in labels for f in frames]
    assert_grid(png, f"{video.name}: {line}", len(labels), len(frames))


def test_single_image_gives_one_column(tmp_path):
    image = tmp_path / "one.png"
    cv2.imwrite(str(image), faint_tail_frame(0.0, np.random.default_rng(2)))
    png, csv_path, best, line = inspect.inspect_video(image, tmp_path / "out")
    assert [(r["method"], r["frame"]) for r in table(csv_path)] == [(m, "0") for m in METHODS]
    assert_grid(png, f"{image.name}: {line}", len(METHODS), 1)
    assert best.label == "hysteresis"


def test_cli_rows_per_threshold(tmp_path, capsys):
    """One row per --thresholds value, the other options applied to each; the body (an opaque tube,
    tail included) is near grey level 60 on a background near 200: no pixel is darker than 30, grey
    level 120 finds the whole body."""
    image = tmp_path / "one.png"
    cv2.imwrite(str(image), faint_tail_frame(0.0, np.random.default_rng(3), opacity=1.0))
    out = tmp_path / "out"
    assert main(["inspect", str(image), "-o", str(out), "--thresholds", "30", "120", "--polarity", "dark"]) == 0
    rows = table(out / "inspect.csv")
    assert [r["method"] for r in rows] == ["threshold 30", "threshold 120"]
    assert rows[0]["flags"] and not rows[1]["flags"]
    printed = capsys.readouterr().out
    assert "recommended: --threshold 120" in printed and (out / "inspect.png").is_file()


def test_colour_option_draws_colour_frames(tmp_path):
    """With a colour range the frames are read and drawn in colour: a red tube on dark grey stays red."""
    xy, radius, _ = tube(0.0)
    cover = body_coverage([xy], [radius], SHAPE)[..., None]
    bgr = np.clip(30 * (1 - cover) + np.array([40, 40, 220]) * cover, 0, 255).astype(np.uint8)
    image = tmp_path / "red.png"
    cv2.imwrite(str(image), bgr)
    out = tmp_path / "out"
    assert main(["inspect", str(image), "-o", str(out), "--colour-range", "170", "100", "100", "10", "255", "255",
                 "--cell-size", str(max(SHAPE))]) == 0
    rows = table(out / "inspect.csv")
    assert [r["method"] for r in rows] == ["colour range"] and not rows[0]["flags"]
    sheet = cv2.imread(str(out / "inspect.png"))
    top = sheet.shape[0] - inspect.cell_shape(SHAPE, max(SHAPE))[0]  # one cell (drawn 1:1), below the title
    x, y = 60, 120 + 30 * np.sin(np.pi * 20 / 320) + 9  # on the body, 9 px off the curve
    b, g, r = sheet[top + int(round(y)), x].astype(int)
    assert r > 180 and b < 90 and g < 90


def test_zoom_box_holds_the_bodies_at_the_frame_aspect():
    def cell(box, flags=()):
        result = FrameResult(np.zeros((1, 2, 2)), np.zeros(2), np.zeros((1, 2)), [list(flags)], np.ones(1),
                             100, box=box)
        return inspect.Cell("m", 0, result)

    cells = [cell((100, 50, 160, 90)), cell((150, 60, 200, 100)), cell((0, 0, 400, 240), ["low_contrast"])]
    x0, y0, x1, y1 = inspect.zoom_box(cells, SHAPE)
    assert x0 <= 100 and y0 <= 50 and x1 >= 200 and y1 >= 100          # both bodies, not the noise mask
    assert abs((x1 - x0) / (y1 - y0) - SHAPE[1] / SHAPE[0]) < 0.02
    assert 0 <= x0 and 0 <= y0 and x1 <= SHAPE[1] and y1 <= SHAPE[0]
    assert inspect.zoom_box([cells[2]], SHAPE) is None                   # no body: the whole frame
