"""The adaptive threshold's noise inside include regions (sss.segment.adaptive): outside them the
frame is filled with one grey level (never body, and no threshold of its own), and that fill, which
has no noise, must not lower the level (on the dish, a larva near its rectangle's edge took the grain
beside its tail)."""
import cv2
import numpy as np
import pytest

from sss.segment.adaptive import adaptive_foreground


def test_the_adaptive_noise_is_measured_inside_the_include_regions_only():
    # pure grain: at 3 robust sigmas about 0.1 % of it is foreground (the Gaussian tail); measured
    # over the flat fill as well, the level falls and 40 % would be
    rng = np.random.default_rng(0)
    grain = cv2.GaussianBlur(rng.normal(0, 1, (200, 300)).astype(np.float32), (0, 0), 1.2)
    gray = np.clip(150 + 8 * grain / grain.std(), 0, 255).astype(np.uint8)
    inside = np.zeros(gray.shape, bool)
    inside[:, :80] = True
    filled = np.where(inside, gray, np.uint8(np.median(gray[inside])))
    noise_only = (adaptive_foreground(filled, "dark", 3.0, 51, inside) > 0)[inside].mean()
    assert noise_only < 0.005
    assert noise_only == pytest.approx((adaptive_foreground(gray, "dark", 3.0, 51) > 0)[inside].mean(), abs=0.002)
    assert (adaptive_foreground(filled, "dark", 3.0, 51) > 0)[inside].mean() > 0.1  # what the fill did
