"""The baseline (scikit-image skeletonize + skan's longest path) against analytic shapes."""
import numpy as np

from sss.baseline import skimage_arms, skimage_centreline
from sss.synth import shapes
from sss.synth.render import body_coverage


def tube_mask(arms, shape=shapes.SIZE):
    """The exact silhouette of tapered tubes: pixels whose centre is more than half covered."""
    return body_coverage([a[0] for a in arms], [a[1] for a in arms], shape) >= 0.5


def test_horizontal_bar_is_its_middle_row():
    mask = np.zeros((41, 120), bool)
    mask[15:26, 10:110] = True  # rows 15..25: the middle row is y = 20
    curve = skimage_centreline(mask)
    assert curve is not None
    inner = (curve[:, 0] >= 20) & (curve[:, 0] <= 99)  # square corners bend the last few pixels
    assert inner.sum() == 80 and np.allclose(curve[inner, 1], 20.0)
    assert np.all(np.diff(curve[:, 0]) != 0)  # ordered end to end, no back-tracking
    assert curve[:, 0].min() >= 10 and curve[:, 0].max() <= 109


def test_straight_tapered_tube_within_one_pixel():
    arms = shapes.straight(0.0)
    centreline, radius = arms[0]
    curve = skimage_centreline(tube_mask(arms))
    errors = shapes.curve_errors(curve, centreline, radius)
    assert errors.max() <= 1.0
    assert errors.mean() <= 0.5
    # thicker end first, and the path spans nearly the whole tube (ends within a half-width)
    assert np.hypot(*(curve[0] - centreline[0])) <= radius[0]
    assert np.hypot(*(curve[-1] - centreline[-1])) <= 2 * radius[-1] + 1
    steps = np.hypot(*np.diff(curve, axis=0).T)
    assert np.all((steps >= 1.0) & (steps <= np.sqrt(2) + 1e-9))  # 8-connected pixel path


def test_empty_and_tiny_masks_give_none():
    assert skimage_centreline(np.zeros((50, 50), bool)) is None
    dot = np.zeros((50, 50), bool)
    dot[25, 25] = True
    assert skimage_centreline(dot) is None
    assert skimage_arms(np.zeros((50, 50), bool), 5) is None


def test_star_gives_one_path_per_arm_from_the_centre():
    arms = shapes.star(0.0)
    curves = skimage_arms(tube_mask(arms), 5)
    assert curves is not None and len(curves) == 5
    tips = np.array([shapes.extreme_point(*a) for a in arms])
    ends = np.array([c[-1] for c in curves])
    nearest = np.hypot(*(ends[:, None] - tips[None]).transpose(2, 0, 1)).argmin(axis=1)
    assert sorted(nearest) == list(range(5))  # every true arm found once (in no set order)
    for c, k in zip(curves, nearest):
        assert np.hypot(*(c[-1] - tips[k])) <= 6.0
        errors = shapes.curve_errors(c, *arms[k], exclude_start=25.0)  # leave the disc out
        assert errors.mean() <= 0.6
