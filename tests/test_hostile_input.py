"""Hostile input to the tracker (issue 10, items 2, 5, 6, 7, 8, 15, 16, 18), and property-based tests:
a frame reported ok is a promise that its curve is the body's midline, and nothing ends in a traceback.

Every input is generated here: tapered tubes along known centrelines (sss.synth.shapes renders them on a
lit, textured, noisy background), blank and noise frames, bodies drawn with OpenCV. Points are (x, y) px.
"""
import contextlib
import io
import re
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pytest
import yaml
from conftest import write_video
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from sss.cli import main
from sss.curve import resample
from sss.errors import InputError
from sss.params import SkeletonParams
from sss.run import skeletonize_video
from sss.synth import shapes
from sss.synth.render import Style, body_coverage, compose_frame
from sss.track import Tracker
from sss.cases.config import schema_errors

ROOT = Path(__file__).resolve().parents[1]
SIZE = (160, 240)  # (H, W) of most frames here
FAST = dict(n_points=100)
#: how far (px) an ok frame's ends may lie from the silhouette's true ends
END_TOLERANCE = 4.0
#: a smooth, noisy background with no texture: the blank frames of items 7 and 16
PLAIN = Style(noise_sigma=10, texture=0, gradient=0, blur_sigma=1)


# -- bodies and their truth --------------------------------------------------------------------

def tube(centreline, thick=5.0, thin=2.5):
    """One arm [(centreline [M, 2], half-width [M])], tapering linearly from ``thick`` to ``thin`` px."""
    s = np.linspace(0, 1, len(centreline))
    return [(np.asarray(centreline, float), thick + (thin - thick) * s)]


def worm(frame, length=114.0, x0=50.0, y0=80.0, amplitude=4.0, speed=0.3, thick=5.0, thin=2.5):
    """A worm-like tube (centreline of about ``length`` px plus its caps), one sine wave along it that
    travels by ``speed`` rad per frame."""
    s = np.linspace(0, 1, 400)
    return tube(np.column_stack([x0 + length * s, y0 + amplitude * np.sin(2 * np.pi * s + speed * frame)]),
                thick, thin)


def hairpin(frame, leg=70.0, gap=14.0):
    """A worm bent into a U: two parallel legs ``gap`` px apart (centrelines) joined by a half circle;
    both ends lie ``gap`` px apart, inside one default search disc."""
    n, r = 300, gap / 2
    top = np.column_stack([50 + np.linspace(0, leg, n), np.full(n, 60.0)])
    t = np.linspace(-np.pi / 2, np.pi / 2, 100)[1:-1]
    bend = np.column_stack([50 + leg + r * np.cos(t), 60 + r + r * np.sin(t)])
    bottom = np.column_stack([50 + np.linspace(leg, 0, n), np.full(n, 60.0 + gap)])
    return tube(np.vstack([top, bend, bottom]) + [0.5 * frame, 0.3 * np.sin(frame)])


def true_ends(arm):
    """The silhouette's two extreme points (basal end, tip end) of one arm (centreline, radius)."""
    centreline, radius = arm
    back = centreline[0] - centreline[1]
    return centreline[0] + radius[0] * back / np.linalg.norm(back), shapes.extreme_point(centreline, radius)


def coverage(curve, centreline, tolerance=3.0) -> float:
    """Fraction of the true ``centreline`` [M, 2] that lies within ``tolerance`` px of ``curve`` [N, 2]."""
    if not np.isfinite(curve).all():
        return 0.0
    distance, _ = cKDTree(curve).query(centreline)
    return float(np.mean(distance <= tolerance))


def blank(rng, style=PLAIN, shape=SIZE):
    """A frame with no body: the background, its light, texture and noise only."""
    return compose_frame(np.zeros(shape, np.float32), style, rng)


def render(arms, rng, style=shapes.STYLE, shape=SIZE):
    """uint8 [H, W] frame of ``arms`` (the synthetic cases' look by default) on a small frame."""
    return shapes.render(arms, rng, style, shape)


def track(images, **params):
    """FrameResults of a Tracker run over the frames ``images`` (uint8 [H, W] each)."""
    tracker = Tracker(SkeletonParams(**{**FAST, **params}))
    return [tracker(image, k) for k, image in enumerate(images)]


def run_video(images, directory, name="video.mp4", **params):
    """Write ``images`` as a video (an .mp4 name) or an image folder (a folder name), skeletonize it;
    returns (npz contents, frames.csv table)."""
    source = directory / name
    if source.suffix == ".mp4":
        write_video(source, images)
    else:
        write_pngs(source, images)
    outdir = directory / f"out_{source.stem}"
    skeletonize_video(source, outdir, SkeletonParams(**{**FAST, **params}), progress=False, preview=False)
    with np.load(outdir / "skeleton.npz") as data:
        skeleton = {k: data[k] for k in ("points", "basal", "ok")}
    return skeleton, pd.read_csv(outdir / "frames.csv", keep_default_na=False)


def write_pngs(folder, images):
    folder.mkdir()
    for k, image in enumerate(images):
        cv2.imwrite(str(folder / f"frame_{k:03d}.png"), image)
    return folder


def cli(*args):
    """``python -m sss.cli skeletonize ARGS`` in a subprocess, as a user runs it: the CompletedProcess."""
    return subprocess.run([sys.executable, "-m", "sss.cli", "skeletonize", *map(str, args), "--no-progress"],
                          capture_output=True, text=True, timeout=120)


def assert_no_traceback(proc):
    """Exit 0, or exit 2 with one line ``sss: error: ...``; never a Python stack."""
    assert "Traceback" not in proc.stderr, proc.stderr[-2000:]
    assert proc.returncode in (0, 2), (proc.returncode, proc.stderr[-2000:])
    if proc.returncode == 2:
        lines = [line for line in proc.stderr.splitlines() if line.strip()]
        assert len(lines) == 1 and lines[0].startswith("sss: error:"), proc.stderr


def wrong_ok_frames(results, truths, ordered=True, tolerance=END_TOLERANCE):
    """(frame, basal error, tip error) of every frame reported ok whose ends are not at the body's
    true ends (``ordered``: the basal point at the basal end; else either way round)."""
    wrong = []
    for k, (result, arms) in enumerate(zip(results, truths)):
        if not result.ok[0]:
            continue
        start, end = true_ends(arms[0])
        errors = np.hypot(*(result.basal - start)), np.hypot(*(result.tips[0] - end))
        if not ordered:
            swapped = np.hypot(*(result.basal - end)), np.hypot(*(result.tips[0] - start))
            errors = min(errors, swapped, key=max)
        if max(errors) > tolerance:
            wrong.append((k, round(float(errors[0]), 1), round(float(errors[1]), 1)))
    return wrong


# -- item 2: folded curves (basal = tip) ------------------------------------------------------

FOLDING = {
    # both ends inside one search disc: the whole 121 px worm, its wave travelling slowly, then fast
    "epsilon 150": (dict(epsilon=150), lambda k: worm(k, thick=4.0, thin=3.0)),
    "epsilon 150, fast wave": (dict(epsilon=150), lambda k: worm(k, speed=1.0, thick=4.0, thin=3.0)),
    # speed exp(5 D): the travel time's maxima gather at one end
    "alpha 5": (dict(alpha=5), lambda k: worm(k, thick=4.0, thin=3.0)),
    # a worm bent into a U: its ends 14 px apart, default settings
    "hairpin": ({}, hairpin),
}


@pytest.mark.parametrize("case", ["epsilon 150", "epsilon 150, fast wave"])
def test_item2_search_radius_longer_than_the_body_is_refused(case, rng):
    """Both ends in one search disc from the first frame on: a clear error before any curve."""
    params, make = FOLDING[case]
    with pytest.raises(InputError, match=r"epsilon = 150 px is longer than the body"):
        track([render(make(k), rng) for k in range(3)], **params)


@pytest.mark.parametrize("case", ["alpha 5", "hairpin"])
def test_item2_folded_curve_is_flagged(case, rng):
    params, make = FOLDING[case]
    truths = [make(k) for k in range(20)]
    results = track([render(arms, rng) for arms in truths], **params)
    assert wrong_ok_frames(results, truths, ordered=False) == []


def test_item2_orientation_survives_a_large_search_radius(rng):
    """A search radius of most of the body (just under the refused length): any frame whose ends fold is
    flagged, and the ok frames keep the right orientation (basal at the thick end)."""
    truths = [worm(k, length=108.0, thick=4.0, thin=3.0) for k in range(20)]
    results = track([render(arms, rng) for arms in truths], epsilon=70)
    assert wrong_ok_frames(results, truths, ordered=True) == []


# -- item 5: a median background on a body that stays where it is ------------------------------

MEDIAN_CASES = {
    # a worm wiggling in place by 3 px: the median image holds most of it
    "wiggling in place": (lambda k: worm(k, amplitude=3.0, speed=0.5), SIZE),
    # a worm crawling 2 px per frame across the frame: the median holds where it lingers
    "crossing the frame": (lambda k: worm(k, x0=40.0 + 2 * k, speed=0.5), (160, 280)),
}


def midline_failures(skeleton, truths, min_coverage=0.85, max_jump=10.0):
    """(frame, what) of each frame reported ok whose curve covers less than ``min_coverage`` of the true
    midline, or whose basal point jumped more than ``max_jump`` px beyond the body's own motion since
    the previous ok frame."""
    failures, last = [], None
    for k, arms in enumerate(truths):
        if not skeleton["ok"][k, 0]:
            continue
        covered = coverage(skeleton["points"][k, 0], arms[0][0])
        if covered < min_coverage:
            failures.append((k, f"covers {covered:.0%}"))
        if last is not None:
            moved = np.hypot(*(skeleton["basal"][k] - skeleton["basal"][last]))
            truly = np.hypot(*(true_ends(arms[0])[0] - true_ends(truths[last][0])[0]))
            if moved - truly > max_jump:
                failures.append((k, f"basal jumped {moved:.0f} px"))
        last = k
    return failures


@pytest.mark.parametrize("case", [
    "wiggling in place",
    "crossing the frame",
])
def test_item5_median_background_partial_body_is_flagged(case, tmp_path, rng):
    make, shape = MEDIAN_CASES[case]
    truths = [make(k) for k in range(40)]
    skeleton, _ = run_video([render(arms, rng, shape=shape) for arms in truths], tmp_path, background="median")
    assert midline_failures(skeleton, truths) == []


# -- item 6: two crossing worms, a body 1 px wide, noise, a jump across a restart --------------

def test_item6_curve_running_into_a_crossing_worm_is_flagged(rng):
    """Worm B crawls down across worm A near A's tip: no ok frame's curve may leave A's midline."""
    s = np.linspace(0, 1, 400)
    truths = [worm(k, length=130.0, speed=0.2) for k in range(25)]
    others = [tube(np.column_stack([165 + 3 * np.sin(2 * np.pi * s), -60 + 8 * k + 80 * s]), 3.5, 2.0)
              for k in range(25)]
    results = track([render(a + b, rng) for a, b in zip(truths, others)])
    worst = {k: float(shapes.curve_errors(r.points[0], *a[0], exclude_start=6).max())
             for k, (r, a) in enumerate(zip(results, truths)) if r.ok[0]}
    assert {k: round(error, 1) for k, error in worst.items() if error > 3.0} == {}
    assert sum(r.ok[0] for r in results[:6]) == 6  # before the contact: tracked


def one_pixel_line(rng, start, end, shape=SIZE):
    """A dark line one pixel wide (8-connected: diagonal steps) on a noisy light background."""
    image = np.full(shape, 200, np.uint8)
    cv2.line(image, start, end, 60, 1, cv2.LINE_8)
    return np.clip(image + rng.normal(0, 3, shape), 0, 255).astype(np.uint8)


def test_item6_one_pixel_wide_body_gives_full_length_curves_or_flags(rng):
    """Two runs of 60 px joined by one diagonal step, which 4-connectivity would split in halves."""
    lines = [((40, 80 + k % 2), (160, 81 + k % 2)) for k in range(6)]
    results = track([one_pixel_line(rng, *line) for line in lines])
    length = np.hypot(120, 1)
    assert [(k, round(float(r.lengths[0] / length), 2)) for k, r in enumerate(results)
            if r.ok[0] and r.lengths[0] < 0.9 * length] == []


NOISE = {"grain": Style(noise_sigma=40, blur_sigma=0, texture=0, gradient=0),
         "blurred grain": Style(noise_sigma=20, blur_sigma=2, texture=0, gradient=0)}


@pytest.mark.parametrize("name", NOISE)
def test_item6_pure_noise_frames_are_never_ok(name, rng):
    results = track([blank(rng, NOISE[name]) for _ in range(10)])
    assert [(k, r.reasons[0]) for k, r in enumerate(results) if r.ok[0]] == []
    assert all({"low_contrast", "empty_mask"} & set(r.reasons[0]) for r in results), [r.reasons[0] for r in results]


def test_item6_jump_across_an_end_mode_restart_is_flagged(rng):
    """The worm (114 px) jumps 62 px in one frame (beyond epsilon and half its length, farther than a
    tail beats): the tracker restarts, and the jump is flagged against the last good ends, then tracking
    goes on from there."""
    truths = [worm(k) for k in range(5)] + [[(c + [15.0, 60.0], r) for c, r in worm(k)] for k in range(5, 10)]
    results = track([render(arms, rng) for arms in truths])
    assert [r.ok[0] for r in results[:5]] == [True] * 5
    assert not results[5].ok[0] and {"basal_jump", "tip_jump"} & set(results[5].reasons[0]), results[5].reasons
    assert wrong_ok_frames(results, truths) == []
    assert all(r.ok[0] for r in results[6:]), [r.reasons[0] for r in results[6:]]


# -- item 7: no traceback on the end-mode restart path -----------------------------------------

def blanks_then_worm(rng, blanks=5, frames=15):
    """``blanks`` noisy frames with no body, then a worm (uint8 frames), in the smooth PLAIN look."""
    return [blank(rng) for _ in range(blanks)] + [render(worm(k), rng, PLAIN) for k in range(frames)]


def test_item7_blank_noisy_frames_before_a_worm_no_traceback(tmp_path, rng):
    """In this process (faster): an exception that escapes ``main`` fails the test."""
    folder = write_pngs(tmp_path / "frames", blanks_then_worm(rng))
    stderr = io.StringIO()
    with contextlib.redirect_stderr(stderr), contextlib.redirect_stdout(io.StringIO()):
        code = main(["skeletonize", str(folder), "-o", str(tmp_path / "out"), "--no-progress"])
    assert_no_traceback(subprocess.CompletedProcess([], code, "", stderr.getvalue()))


def sixteen_bit_tiff(path, rng, scale, frames=8):
    """A multi-page 16-bit TIFF of the worm (grey levels times ``scale``) with one hot pixel (65535)."""
    pages = []
    for k in range(frames):
        page = (render(worm(k), rng).astype(np.float64) * scale).astype(np.uint16)
        page[10, 10] = 65535
        pages.append(page)
    assert cv2.imwritemulti(str(path), pages)
    return path


def test_item7_sixteen_bit_tiff_with_a_hot_pixel_and_threshold_128_no_traceback(tmp_path, rng):
    """The hot pixel squeezes the grey levels so that level 128 cuts through the background's noise."""
    tiff = sixteen_bit_tiff(tmp_path / "worm16.tif", rng, scale=180)
    assert_no_traceback(cli(tiff, "-o", tmp_path / "out", "--threshold", "128"))


# -- item 8: unbounded parameters --------------------------------------------------------------

@pytest.mark.parametrize("name, value, bound", [("epsilon", 1e20, "10000"), ("alpha", 20, "10"),
                                                ("alpha", 15.0, "10")])
def test_item8_out_of_range_parameter_is_a_one_line_error(name, value, bound):
    with pytest.raises(InputError) as error:
        SkeletonParams(**{name: value})
    message = str(error.value)
    assert "\n" not in message and name in message and bound in message, message
    config = yaml.safe_load((ROOT / "tests" / "data" / "config_tiny.yaml").read_text())
    config["cases"]["hydra"].setdefault("skeletonize", {})[name] = value
    problems = schema_errors(config, ROOT / "config" / "schema.yaml")
    assert len(problems) == 1 and f"cases.hydra.skeletonize.{name}" in problems[0] and bound in problems[0], problems


# -- item 15: a MOG2 background ----------------------------------------------------------------

@pytest.mark.xfail(strict=True, reason=(
    "every frame is now flagged (partial_body, area_change, ...), none ok and wrong: MOG2, primed on the "
    "video itself, takes much of the slowly moving body for background, so on a short video with a slow "
    "body it gives no usable mask (the median background or a background image does)"))
def test_item15_mog2_background_tracks_a_moving_tube(tmp_path, rng):
    shape = (160, 280)
    truths = [worm(k, x0=30.0 + 3 * k, amplitude=6.0, speed=0.4) for k in range(30)]
    skeleton, _ = run_video([render(arms, rng, shape=shape) for arms in truths], tmp_path, background="mog2")
    assert skeleton["ok"].mean() >= 0.8
    for k, arms in enumerate(truths):
        if skeleton["ok"][k, 0]:
            errors = shapes.curve_errors(skeleton["points"][k, 0], *arms[0], exclude_start=arms[0][1][0] + 1)
            assert errors.mean() < 0.5 and errors.max() < 3.0, (k, errors.mean(), errors.max())
    assert midline_failures(skeleton, truths) == []


# -- item 16: a body that fills the frame, blank first frames ----------------------------------

#: a frames.csv reason: flag names joined by ";"
REASON_TOKENS = re.compile(r"[a-z_]+(;[a-z_]+)*")


def noisy(image, rng, sigma=3.0):
    """uint8 ``image`` plus Gaussian noise of ``sigma`` grey levels."""
    return np.clip(image + rng.normal(0, sigma, image.shape), 0, 255).astype(np.uint8)


def plus_touching_all_borders(rng, shape=(120, 160)):
    """A dark plus sign whose bars run from edge to edge of the frame."""
    H, W = shape
    image = np.full(shape, 200, np.uint8)
    cv2.rectangle(image, (0, 50), (W - 1, 70), 60, -1)
    cv2.rectangle(image, (70, 0), (90, H - 1), 60, -1)
    return noisy(image, rng)


def rectangle_filling_91_percent(rng, shape=(108, 162)):
    """A dark rectangle 3 px from every edge: 91 % of the frame."""
    H, W = shape
    image = np.full(shape, 200, np.uint8)
    cv2.rectangle(image, (3, 3), (W - 4, H - 4), 60, -1)
    assert 0.905 < np.mean(image < 128) < 0.915
    return noisy(image, rng)


@pytest.mark.parametrize("make, basal", [(plus_touching_all_borders, (20.0, 60.0)),
                                         (rectangle_filling_91_percent, (81.0, 54.0))],
                         ids=["touching all four borders", "filling 91 %"])
def test_item16_body_filling_the_frame_with_polarity_dark_is_processed(make, basal, rng):
    """Once rejected with "took the background for the body; set --polarity": now tracked or flagged."""
    results = track([make(rng) for _ in range(3)], polarity="dark", basal=basal)  # no InputError
    assert all(r.ok[0] or REASON_TOKENS.fullmatch(";".join(r.reasons[0])) for r in results)


def test_item16_automatic_start_waits_for_the_body_after_blank_frames(tmp_path, rng):
    skeleton, table = run_video(blanks_then_worm(rng), tmp_path, name="frames")
    assert all(REASON_TOKENS.fullmatch(r) for r in table.reason[table.status == "flagged"]), set(table.reason)
    assert skeleton["ok"][5:, 0].mean() >= 0.8, list(table.reason)


# -- item 18: an inf pixel, a speck left behind ------------------------------------------------

def test_item18_float_tiff_with_an_inf_pixel_is_processed(tmp_path, rng):
    truths = [worm(k) for k in range(8)]
    pages = [render(arms, rng).astype(np.float32) / 255 for arms in truths]
    for page in pages:
        page[10, 10] = np.inf
    assert cv2.imwritemulti(str(tmp_path / "float.tif"), pages)
    skeletonize_video(tmp_path / "float.tif", tmp_path / "out", SkeletonParams(**FAST), progress=False, preview=False)
    with np.load(tmp_path / "out" / "skeleton.npz") as data:
        skeleton = {k: data[k] for k in ("points", "basal", "ok")}
    assert skeleton["ok"].mean() >= 0.8
    assert midline_failures(skeleton, truths) == []


def test_item18_tracker_leaves_a_speck_when_the_body_comes_back_elsewhere(rng):
    """The worm vanishes, leaving a speck (a disc of radius 5 px) where it was; 4 frames later it comes
    back 80 px lower. The tracker must take the worm, not stay on the speck."""
    shape = (200, 280)
    speck = np.zeros(shape, np.float32)
    cv2.circle(speck, (110, 80), 5, 1.0, -1)
    images, truths = [], []
    for k in range(30):
        arms = worm(k) if k < 8 else [(c + [20.0, 80.0], r) for c, r in worm(k)] if k >= 12 else None
        cover = speck.copy() if k >= 8 else np.zeros(shape, np.float32)
        if arms is not None:
            cover = np.maximum(cover, body_coverage([arms[0][0]], [arms[0][1]], shape))
        images.append(compose_frame(cover, shapes.STYLE, rng))
        truths.append(arms)
    results = track(images)
    assert not any(r.ok[0] for r in results[8:12]), [r.reasons[0] for r in results[8:12]]
    back = list(zip(results[12:], truths[12:]))
    assert [coverage(r.points[0], arms[0][0]) >= 0.85 for r, arms in back if r.ok[0]] == [True] * sum(
        r.ok[0] for r, _ in back)
    assert all(r.ok[0] for r, _ in back[2:]), [r.reasons[0] for r, _ in back]


# -- property: every frame is ok and right, or flagged -----------------------------------------

PROPERTY_SIZE = (200, 280)  # (H, W)


def centreline(kind, length, bend, angle, centre, m=600):
    """A centreline [m, 2], equally spaced, through ``centre`` (x, y) and turned by ``angle``:
    "straight" (``length`` px), "arc" (``length`` px turning by ``bend`` rad) or "s" (one sine period
    ``length`` px long whose amplitude is ``bend`` times a sixth of that)."""
    s = np.linspace(-0.5, 0.5, m)
    if kind == "straight":
        xy = np.column_stack([length * s, 0 * s])
    elif kind == "arc":
        radius = length / bend
        xy = np.column_stack([radius * np.sin(bend * s), radius * (1 - np.cos(bend * s))])
    else:
        xy = resample(np.column_stack([length * s, bend * length / 6 * np.sin(2 * np.pi * s)]), m)
    rotation = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    return (xy - xy.mean(axis=0)) @ rotation.T + centre


@st.composite
def tube_scenes(draw, max_noise=8.0, max_blur=1.5):
    """(three frames' arms, style, seed): a tapered tube, straight, arc or S, 4-20 px wide at its thick
    end, moving a little between frames, under noise (grey levels, up to ``max_noise``; the body's
    contrast is 140) and blur (px, up to ``max_blur``)."""
    kind = draw(st.sampled_from(["straight", "arc", "s"]))
    thick = draw(st.floats(2.0, 10.0))                    # half-width, px: widths 4-20 px
    thin = max(1.5, thick * draw(st.floats(0.3, 1.0)))
    length = draw(st.floats(max(60.0, 8 * thick), 150.0))
    # bends whose inner radius of curvature stays above twice the half-width (no self-contact)
    bend = draw(st.floats(0.5, min(np.pi, length / (3 * thick)))) if kind == "arc" else \
        draw(st.floats(0.3, min(1.2, length / (2 * np.pi ** 2 * thick)))) if kind == "s" else 0.0
    angle = draw(st.floats(0, 2 * np.pi))
    style = Style(noise_sigma=draw(st.floats(0.0, max_noise)), blur_sigma=draw(st.floats(0.0, max_blur)),
                  texture=4, gradient=0.2)
    step = np.array([draw(st.floats(-2, 2)), draw(st.floats(-2, 2))])
    centre = np.array(PROPERTY_SIZE[::-1]) / 2
    frames = []
    for k in range(3):
        line = centreline(kind, length, bend, angle + 0.02 * k, centre + k * step)
        frames.append(tube(line, thick, thin))
    return frames, style, draw(st.integers(0, 2 ** 16))


def frame_error(result, arms):
    """(mean, max) distance px of an ok frame's curve to the true midline (one radius left out at each
    end, the curve oriented like the truth), and the larger distance of its two ends to the true ends."""
    curve = result.points[0]
    start, end = true_ends(arms[0])
    if np.hypot(*(curve[0] - start)) > np.hypot(*(curve[-1] - start)):
        curve = curve[::-1]
    errors = shapes.curve_errors(curve, *arms[0], exclude_start=arms[0][1][0] + 1)
    return errors.mean(), errors.max(), max(np.hypot(*(curve[0] - start)), np.hypot(*(curve[-1] - end)))


def assert_ok_frames_accurate(scene):
    """Every frame of the scene is flagged with a reason, or ok with its curve within tolerance: mean
    error < 0.5 px, max < 3 px, both ends within 3 px of the silhouette's ends."""
    truths, style, seed = scene
    rng = np.random.default_rng(seed)
    results = track([render(arms, rng, style, PROPERTY_SIZE) for arms in truths])
    for k, (result, arms) in enumerate(zip(results, truths)):
        if result.ok[0]:
            mean, worst, ends = frame_error(result, arms)
            assert mean < 0.5 and worst < 3.0 and ends < 3.0, (k, round(mean, 2), round(worst, 2), round(ends, 2))
        else:
            assert result.reasons[0], k


#: deterministic (derandomize: the examples follow from the test's code) and quick
PROPERTY = settings(max_examples=25, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


@PROPERTY
@given(tube_scenes())
def test_property_every_frame_is_ok_and_accurate_or_flagged(scene):
    """Noise up to 8 grey levels, blur up to 1.5 px (the synthetic cases use 3 and 0.8)."""
    assert_ok_frames_accurate(scene)


@PROPERTY
@given(tube_scenes(max_noise=15.0, max_blur=2.0))
@example(([tube(np.column_stack([np.linspace(110, 170, 600), np.full(600, 100.0)]), 2.0, 2.0)] * 3,
          Style(noise_sigma=0.0, blur_sigma=2.0, texture=4, gradient=0.2), 0))
def test_property_holds_under_heavier_noise_and_blur(scene):
    """Noise up to 15 grey levels, blur up to 2 px; the example is a counterexample found before the
    hysteresis measured its noise in the search window (a 4 px tube blurred by 2 px with no noise:
    ok, 3.5 px off at the tip)."""
    assert_ok_frames_accurate(scene)


@pytest.mark.xfail(strict=True, reason=(
    "ok on all 6 angles with a mean error of 0.66-0.78 px (max about 2 px): found by a wider search of the "
    "property above (a 60 px arc, 10.5 px wide, bent 165 degrees: mean 0.61 px); the error grows with the "
    "width at a given bend, in the old code as well; nothing flags it"))
def test_property_counterexample_thick_short_arc_is_accurate_or_flagged():
    """A 60 px arc, 13 px wide, turning 2.5 rad (radius of curvature 24 px), at six angles."""
    style = Style(noise_sigma=3.5, blur_sigma=0.0, texture=4, gradient=0.2)
    errors = []
    for angle in np.linspace(0, 2 * np.pi, 6, endpoint=False):
        arms = tube(centreline("arc", 60.0, 2.5, angle, np.array([140.0, 100.0])), 6.5, 6.5)
        (result,) = track([render(arms, np.random.default_rng(1), style, PROPERTY_SIZE)])
        if result.ok[0]:
            errors.append(round(float(frame_error(result, arms)[0]), 2))
    assert all(mean < 0.5 for mean in errors), errors
