"""The paper's own recordings (data/inoue) against the authors' drawn skeletons, and the extraction of
drawn curves by colour (sss.cases.drawn).

Tolerances of the real excerpts come from the whole-video runs (docs/paper_cases.md). Trout (135 ok
frames of 178): ours -> theirs median 1.02 px, 95th percentile 1.38 px (our curve lies on their line);
theirs -> ours median 4.14 px, 95th percentile 6.82 px and length ratio 0.79 (their line runs on along
the tail, which their green line hides from us); basal ends 2.75 px apart (median). Hydra: see
test_hydra_excerpt_agrees_with_authors_tentacles.
"""
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from sss.curve import arc_length
from sss.cases.agreement import (
    agreement_table,
    arm_contacts,
    compare,
    shared_paths,
    shared_stretch,
    shared_tips,
    summary,
)
from sss.cases.drawn import (
    DrawnColour,
    DrawnSpec,
    drawn_curves,
    drawn_video,
    nearest_distances,
    prefix_stem,
)

ROOT = Path(__file__).resolve().parents[1]
TROUT = ROOT / "data/inoue/dead_trout.gif"
HYDRA = ROOT / "data/inoue/hydra.gif"
GREEN = DrawnColour("green", (45, 120, 100), (75, 255, 255))


def _drawn_frame(curves_bgr, size=(200, 300), seed=0):
    """A noisy grey frame with polylines [(points [n, 2], BGR colour)] drawn 3 px wide, anti-aliased."""
    rng = np.random.default_rng(seed)
    image = np.clip(rng.normal(120, 12, size), 0, 255).astype(np.uint8)
    bgr = cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
    for points, colour in curves_bgr:
        cv2.polylines(bgr, [np.round(points * 16).astype(np.int32)], False, colour, 3, cv2.LINE_AA, 4)
    return bgr


def _sine(n=400):
    x = np.linspace(40, 260, n)
    return np.column_stack((x, 100 + 30 * np.sin((x - 40) / 50)))


def test_drawn_curve_is_recovered_in_order():
    truth = _sine()
    bgr = _drawn_frame([(truth, (0, 230, 0))])
    spec = DrawnSpec([GREEN], start=(40.0, 100.0))
    curve = drawn_curves(bgr, spec)["green"]
    assert curve is not None
    assert nearest_distances(curve, truth).mean() < 0.5          # on the line's centre
    assert nearest_distances(truth, curve).max() < 3.0           # the whole line, ends included
    assert abs(arc_length(curve)[-1] / arc_length(truth)[-1] - 1) < 0.03
    assert np.hypot(*(curve[0] - truth[0])) < 2.5                 # ordered from the start point


def test_hub_orders_curves_and_splits_a_shared_colour():
    hub = np.array([150.0, 100.0])
    t = np.linspace(0, 1, 200)[:, None]
    up, left, down = (hub + t * np.array(d) for d in ([0, -80], [-110, 10], [40, 85]))
    bgr = _drawn_frame([(up, (0, 230, 0)), (left, (200, 60, 30)), (down, (200, 60, 30))])
    spec = DrawnSpec([GREEN, DrawnColour("blue", (100, 120, 100), (125, 255, 255), split=("long", "short"))])
    curves = drawn_curves(bgr, spec)
    for name, truth in (("green", up), ("long", left), ("short", down)):
        assert curves[name] is not None, name
        assert nearest_distances(curves[name], truth).mean() < 0.7, name
        # every curve starts at the hub, within a line width or two (the lines drawn later hide it there)
        assert np.hypot(*(curves[name][0] - hub)) < 6, name


def _case(name):
    return yaml.safe_load((ROOT / "config/config.yaml").read_text())["cases"][name]


@pytest.mark.skipif(not TROUT.exists(), reason="data/inoue/dead_trout.gif missing")
def test_trout_excerpt_agrees_with_authors_centreline(tmp_path):
    from sss.io.skeleton_file import load_skeleton
    from sss.run import skeletonize_video
    from sss.cases.config import skeleton_params

    case = _case("paper_dead_trout")
    params = skeleton_params(None, {**case["skeletonize"], "frames": [0, 20]}, search_dirs=[ROOT])
    skeleton = load_skeleton(skeletonize_video(TROUT, tmp_path, params, progress=False, preview=False))
    spec = DrawnSpec.from_config(case["agreement"], case["skeletonize"]["roi"])
    frames, curves = drawn_video(TROUT, spec, (0, 20))
    s = summary(compare(skeleton, frames, curves, spec.names)).iloc[0]
    # most frames ok: the frames whose grey caudal fin the mask leaves out are faint_extension (6 of 20)
    assert s.compared >= 12
    assert s.mean_ours_to_theirs_px_median <= 1.5      # our curve on their line
    assert s.mean_ours_to_theirs_px_p95 <= 2.0
    assert s.mean_theirs_to_ours_px_median <= 8.0      # their tail beyond our end (hidden by their line)
    assert 0.6 <= s.length_ratio_median <= 1.0
    assert s.basal_distance_median <= 6.0              # the same head end
    assert s.ok_ends_swapped == 0


@pytest.mark.skipif(not HYDRA.exists(), reason="data/inoue/hydra.gif missing")
def test_hydra_drawn_curves_start_at_the_hypostome():
    colours = {"blue": ((92, 100, 60), (110, 255, 255)), "orange": ((10, 150, 60), (24, 255, 255)),
               "green": ((45, 90, 60), (80, 255, 255)), "red": ((170, 141, 60), (8, 255, 255)),
               "purple": ((120, 40, 60), (155, 255, 255))}
    spec = DrawnSpec([DrawnColour(k, *v) for k, v in colours.items()] +
                     [DrawnColour("brown", (170, 40, 60), (14, 140, 255), split=("brown", "body"))],
                     drawn_roi=(480, 0, 480, 480), reference_roi=(0, 0, 480, 480))
    _, curves = drawn_video(HYDRA, spec, (0, 8))
    hypostome = np.array([232.0, 289.0])   # read off frame 0 (left half), where the tentacles join the body
    for frame in curves:
        found = [n for n in spec.names if frame[n] is not None]
        assert set(spec.names) - set(found) <= {"body"}, found
        for name in found:
            assert np.hypot(*(frame[name][0] - hypostome)) < 15, name
            assert arc_length(frame[name])[-1] > (60 if name == "body" else 140), name
    # the body-column curve runs down into the body where it is found. In frames 0-3 it is not: its
    # start is hidden at the hub, and the red line's rim, which falls in the brown range there, is
    # kept out of the split colour (before, that rim was taken for the body curve)
    body = [frame["body"] for frame in curves]
    assert all(b[-1][1] > hypostome[1] + 40 for b in body if b is not None)
    assert sum(b is not None for b in body) >= 4


def test_stem_is_put_in_front_of_every_curve():
    hub, basal = np.array([100.0, 100.0]), np.array([130.0, 160.0])
    t = np.linspace(0, 1, 50)[:, None]
    stem = hub + t * (basal - hub)                      # drawn from the hub down to the basal point
    arm = hub + t * np.array([-80.0, -60.0])
    out = prefix_stem({"stem": stem, "arm": arm, "lost": None}, "stem")
    assert np.allclose(out["arm"][0], basal) and np.allclose(out["arm"][-1], arm[-1])
    assert abs(arc_length(out["arm"])[-1] - (arc_length(stem)[-1] + 100.0)) < 1e-6
    assert out["stem"] is stem and out["lost"] is None
    assert all(v is None for v in prefix_stem({"stem": None, "arm": arm}, "stem").values())


def test_arms_ending_on_one_tip_are_not_ok():
    # three arms from the origin; in frame 1 arm 3 has taken arm 1's tip (3 px off), arm 2 is lost (NaN)
    tips = np.array([[[30, 0], [0, 30], [-30, 0]], [[30, 0], [np.nan, np.nan], [27, 0]]], float)
    assert shared_tips(tips).tolist() == [[False, False, False], [True, False, True]]
    t = np.linspace(0, 1, 20)[:, None]
    points = np.stack([np.stack([t * tip for tip in np.nan_to_num(f, nan=10.0)]) for f in tips])
    curves = [{"a": points[k, 0], "b": points[k, 1], "c": points[k, 2]} for k in range(2)]
    table = agreement_table(points, np.ones((2, 3), bool), np.arange(2), curves, {0: "a", 1: "b", 2: "c"},
                            arm_contacts(tips, points))
    assert table["ours_ok"].tolist() == [True, True, True, False, True, False]
    assert table["reason"].tolist()[3:] == ["arms_share_tip", "", "arms_share_tip"]


def test_an_arm_along_another_arms_path_is_not_ok():
    # arm 2 runs along arm 1 for 90 % of its length, then 10 px aside; arm 3 shares only the first 30 %
    s = np.linspace(0, 100, 101)[:, None]
    one = np.hstack((s, np.zeros_like(s)))
    two = one.copy()
    two[91:, 1] = 10.0
    three = np.hstack((s, np.where(s > 30, s - 30, 0)))
    assert shared_paths(np.stack([one, two, three])[None], stride=1).tolist() == [[True, True, False]]


def test_shared_stretch_is_the_common_trunk():
    trunk = np.column_stack((np.zeros(41), np.linspace(0, -40, 41)))      # 40 px straight up
    arms = []
    for angle in (-60.0, 0.0, 60.0):                                      # then three ways, 60 deg apart
        a = np.radians(angle)
        out = trunk[-1] + np.linspace(0, 80, 81)[1:, None] * np.array([np.sin(a), -np.cos(a)])
        arms.append(np.vstack((trunk, out)))
    # each arm leaves the nearest other where their gap exceeds 2 px: 2 / (2 sin 30 deg) = 2 px on
    assert 40.0 <= shared_stretch(arms, tol=2.0) <= 44.0
    assert np.isnan(shared_stretch(arms[:1]))


@pytest.mark.skipif(not HYDRA.exists(), reason="data/inoue/hydra.gif missing")
def test_hydra_excerpt_agrees_with_authors_tentacles(tmp_path):
    """Frames 0-39 of the real hydra, end to end with the case's config. Tolerances from the whole
    video (docs/paper_cases.md): per tentacle, the median of either directed mean distance is
    0.66-1.20 px and the length ratio 0.99-1.02 over the ok frames; on these 40 frames every arm
    is ok and the 95th percentile is at most 1.56 px. The basal points (ours: eq. A1; theirs: the end
    of their drawn stem) lie 1.9 px apart (median), the tips 2.6-3.9 px."""
    from sss.io.skeleton_file import load_skeleton
    from sss.run import skeletonize_video
    from sss.cases.config import skeleton_params

    case = _case("paper_hydra")
    params = skeleton_params(None, {**case["skeletonize"], "frames": [0, 40]}, search_dirs=[ROOT])
    skeleton = load_skeleton(skeletonize_video(HYDRA, tmp_path, params, progress=False, preview=False))
    spec = DrawnSpec.from_config(case["agreement"], case["skeletonize"]["roi"])
    frames, curves = drawn_video(HYDRA, spec, (0, 40))
    s = summary(compare(skeleton, frames, curves, spec.names))
    # each of our six arms follows one of the six drawn tentacles, none the drawn stem alone
    assert sorted(s["curve"]) == sorted(n for n in spec.names if n != spec.stem)
    assert (s["compared"] >= 25).all()                         # 8 frames: their stem is not found
    assert (s["mean_ours_to_theirs_px_median"] <= 2.0).all()   # within the drawn line's width
    assert (s["mean_theirs_to_ours_px_median"] <= 2.0).all()
    assert (s["mean_ours_to_theirs_px_p95"] <= 2.5).all()
    assert (s["mean_theirs_to_ours_px_p95"] <= 2.5).all()
    assert s["length_ratio_median"].between(0.9, 1.1).all()
    assert (s["basal_distance_median"] <= 5.0).all()            # the same basal point (eq. A1)
    assert (s["tip_distance_median"] <= 6.0).all()
