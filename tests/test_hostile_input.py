"""Hostile input to the tracker (issue 10, items 2, 5, 6, 7, 8, 15, 16, 18), and property-based tests:
a frame reported ok is a promise that its curve is the body's midline, and nothing ends in a traceback.

Every input is generated here: tapered tubes along known centrelines (sss.synth.shapes renders them on a
lit, textured, noisy background), blank and noise frames, bodies drawn with OpenCV. Points are (x, y) px.
"""
import os
import re
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from conftest import write_video
from sss.errors import InputError
from sss.skeletonize import SkeletonParams, Tracker, skeletonize_video
from sss.synth import shapes
from sss.synth.render import Style, body_coverage, compose_frame
from sss.workflow_config import schema_errors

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
    """``python -m sss.cli skeletonize ARGS`` in a subprocess: the CompletedProcess."""
    return subprocess.run([sys.executable, "-m", "sss.cli", "skeletonize", *map(str, args), "--no-progress"],
                          capture_output=True, text=True, timeout=120, env={**os.environ, "PYTHONWARNINGS": "ignore"})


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


@pytest.mark.parametrize("case", [
    "epsilon 150",
    pytest.param("epsilon 150, fast wave", marks=pytest.mark.xfail(strict=True, reason=(
        "frame 10 is ok with its basal point at (94, 83), 48 px from the true basal end in the body's middle "
        "(a 111 px curve on the 121 px worm, 79 % of the midline covered): a half-undone fold passes the "
        "length and end-distance checks"))),
    pytest.param("alpha 5", marks=pytest.mark.xfail(strict=True, reason=(
        "frames 4-6, 11, 12 and 14-16 are ok with curves of 6-18 px on the 121 px worm, both ends at one end "
        "of the body: frames 0-2 are backtrack_stalled, so the first ok curve is already short and _folded "
        "compares the later ones with it"))),
    "hairpin",
])
def test_item2_folded_curve_is_flagged(case, rng):
    params, make = FOLDING[case]
    truths = [make(k) for k in range(20)]
    results = track([render(arms, rng) for arms in truths], **params)
    assert wrong_ok_frames(results, truths, ordered=False) == []


@pytest.mark.xfail(strict=True, reason=(
    "frames 11-13 and 15-19 are ok with basal and tip swapped (each 114 px from its true end): frame 10, "
    "flagged folded, carries its basal point (found at the tip end) on to the next frames"))
def test_item2_orientation_survives_a_folded_frame(rng):
    """After a frame flagged folded, the ends are found again the right way round (basal at the thick end)."""
    truths = [worm(k, length=108.0, thick=4.0, thin=3.0) for k in range(20)]
    results = track([render(arms, rng) for arms in truths], epsilon=150)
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
    pytest.param("wiggling in place", marks=pytest.mark.xfail(strict=True, reason=(
        "22 frames ok, 19 of them (3-8, 12-14, 18-21, 25-27, 31-33, 37-39) covering 0-34 % of the midline, "
        "with basal jumps of 12-66 px (frames 12, 13, 18, 25, 26, 31, 37): the signed difference leaves the "
        "ghost out, but the part of the body that the median image holds is missing and nothing flags it"))),
    pytest.param("crossing the frame", marks=pytest.mark.xfail(strict=True, reason=(
        "all 14 ok frames (0, 1, 3-7, 11-14, 19, 25, 26) cover 35-68 % of the midline; basal jumps of 25 "
        "and 118 px (frames 19, 25) are ok"))),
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
    off_body = [(k, round(float(shapes.curve_errors(r.points[0], *a[0], exclude_start=6).max()), 1))
                for k, (r, a) in enumerate(zip(results, truths)) if r.ok[0] and
                shapes.curve_errors(r.points[0], *a[0], exclude_start=6).max() > 3.0]
    assert off_body == []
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
    """The worm jumps 43 px in one frame (beyond epsilon): the tracker restarts, and the jump is flagged
    against the last good ends, then tracking goes on from there."""
    truths = [worm(k) for k in range(5)] + [[(c + [15.0, 40.0], r) for c, r in worm(k)] for k in range(5, 10)]
    results = track([render(arms, rng) for arms in truths])
    assert [r.ok[0] for r in results[:5]] == [True] * 5
    assert not results[5].ok[0] and {"basal_jump", "tip_jump"} & set(results[5].reasons[0]), results[5].reasons
    assert wrong_ok_frames(results, truths) == []
    assert all(r.ok[0] for r in results[6:]), [r.reasons[0] for r in results[6:]]
