"""The paper's own recordings (data/inoue) against the authors' drawn skeletons, and the extraction of
drawn curves by colour (sss.agreement).

Tolerances of the real excerpt come from the whole-video run (docs/paper_cases.md, 140 ok frames of
178): ours -> theirs median 1.00 px, 95th percentile 1.35 px (our curve lies on their line);
theirs -> ours median 4.25 px, 95th percentile 7.16 px and length ratio 0.79 (their line runs on
along the tail, which their green line hides from us); basal ends 2.7 px apart (median).
"""
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from sss.agreement import (DrawnColour, DrawnSpec, compare, drawn_curves, drawn_video, nearest_distances,
                           summary)
from sss.curve import arc_length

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
    from sss.skeletonize import skeletonize_video
    from sss.workflow_config import load_skeleton, skeleton_params

    case = _case("paper_dead_trout")
    params = skeleton_params(None, {**case["skeletonize"], "frames": [0, 20]}, search_dirs=[ROOT])
    skeleton = load_skeleton(skeletonize_video(TROUT, tmp_path, params, progress=False, preview=False))
    spec = DrawnSpec.from_config(case["agreement"], case["skeletonize"]["roi"])
    frames, curves = drawn_video(TROUT, spec, (0, 20))
    s = summary(compare(skeleton, frames, curves, spec.names)).iloc[0]
    assert s.compared >= 15                            # most frames ok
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
        assert all(frame[n] is not None for n in spec.names), [n for n in spec.names if frame[n] is None]
        for name in spec.names:
            assert np.hypot(*(frame[name][0] - hypostome)) < 15, name
            assert arc_length(frame[name])[-1] > (60 if name == "body" else 140), name
    # the body-column curve runs down into the body; in frames 0-3 a faint stretch of brown-range pixels
    # along an undrawn short tentacle is taken instead (docs/paper_cases.md, known limitation)
    down = [frame["body"][-1][1] > hypostome[1] + 40 for frame in curves]
    assert sum(down) >= 4, down
