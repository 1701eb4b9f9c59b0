"""Unit tests of the building blocks against analytic answers."""
import numpy as np
import pytest

from sss.curve import curve_length, moving_average, resample
from sss.fields import distance_field, extend_outside, travel_time
from sss.segment import body_mask, foreground


def test_moving_average_is_eq5_with_clamped_indices():
    p = np.column_stack([np.arange(6.0) ** 2, np.zeros(6)])
    K = 2
    expected = [np.mean([p[min(max(i + j, 0), 5), 0] for j in range(-K, K + 1)]) for i in range(6)]
    assert np.allclose(moving_average(p, K, ends="clamp")[:, 0], expected)


def test_moving_average_with_reflected_ends_keeps_the_ends_and_straight_lines():
    t = np.linspace(0, 1, 30) ** 2  # uneven spacing along a straight line
    line = np.column_stack([3 + 40 * t, 5 - 20 * t])
    smoothed = moving_average(line, 4)
    assert np.allclose(smoothed[[0, -1]], line[[0, -1]])
    d, e = smoothed - line[0], line[-1] - line[0]
    assert np.allclose(d[:, 0] * e[1] - d[:, 1] * e[0], 0, atol=1e-9)  # on the line


def test_resample_circle_arc_equal_spacing_and_length():
    t = np.linspace(0, np.pi, 80)
    arc = 50 * np.column_stack([np.cos(t), np.sin(t)])
    r = resample(arc, 201)
    steps = np.hypot(*np.diff(r, axis=0).T)
    assert np.allclose(steps, steps.mean(), rtol=1e-3)
    assert curve_length(r) == pytest.approx(50 * np.pi, rel=1e-4)
    assert np.allclose(np.hypot(*r.T), 50, atol=5e-3)  # on the circle


def test_distance_field_of_a_disc():
    yy, xx = np.mgrid[:101, :101]
    mask = (xx - 50) ** 2 + (yy - 50) ** 2 <= 40 ** 2
    D = distance_field(mask)
    # exact Euclidean distance to the nearest background pixel centre (just beyond radius 40)
    assert D[50, 50] == pytest.approx(40, abs=0.1)
    assert D[50, 70] == pytest.approx(20, abs=0.1)


def test_travel_time_with_unit_speed_is_the_euclidean_distance():
    mask = np.zeros((60, 120), bool)
    mask[5:55, 5:115] = True
    T = travel_time(mask, np.zeros(mask.shape, np.float32), (20.0, 30.0), alpha=0.0)
    # second-order FMM from a disc of radius 1 around the source
    assert T[30, 100] == pytest.approx(80 - 1, abs=0.3)
    assert T[50, 20] == pytest.approx(20 - 1, abs=0.3)
    assert np.isnan(T[0, 0])
    filled = extend_outside(T, mask)
    assert np.isfinite(filled).all() and filled[4, 50] > filled[5, 50]


def test_fill_holes_and_component_choice():
    fg = np.zeros((50, 50), np.uint8)
    fg[10:30, 10:30] = 255
    fg[15:20, 15:20] = 0           # a hole
    fg[40:42, 40:42] = 255         # a speck
    seg = body_mask(fg, seed_xy=None, min_area=20)
    assert seg.area == 400 and seg.largest_hole == 25


def test_polarity_auto_picks_the_minority_class():
    gray = np.full((40, 40), 200, np.uint8)
    gray[10:20, 10:30] = 50
    fg, polarity = foreground(gray, "otsu", "auto")
    assert polarity == "dark" and fg[15, 15] == 255 and fg[0, 0] == 0
