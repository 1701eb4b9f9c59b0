"""A fish's head end is on the midline between its eyes, not on the rim of one eye, and it holds still.

The synthetic larva: a tapered trunk whose head cap reaches x = 65 on the axis y = 100, and two eye
discs (radius 6 px) beside the axis at y = 92 and y = 108 that reach 3 px further forward (x = 56):
the thick end splits into two lobes with a notch between them. The head end must be the notch on the
axis, (65, 100), on every frame, while the body behind it swims.
"""
import numpy as np
import pytest

from sss.params import SkeletonParams
from sss.synth.render import body_coverage, compose_frame
from sss.synth.shapes import STYLE
from sss.track import Tracker

SHAPE = (200, 300)
NOTCH = np.array([65.0, 100.0])
EYES = [np.array([[62.0, y], [63.0, y]]) for y in (92.0, 108.0)]


def larva(phase, rng):
    s = np.linspace(0, 1, 300)
    trunk = np.column_stack([70 + 160 * s, 100 + 12 * np.sin(1.5 * np.pi * s + phase) * s])
    cover = body_coverage([trunk] + EYES, [5.0 - 4.0 * s, np.full(2, 6.0), np.full(2, 6.0)], SHAPE)
    return compose_frame(cover, STYLE, rng)


@pytest.mark.parametrize("threshold", ["auto", "hysteresis", "otsu"])
def test_head_end_sits_between_the_eyes_on_every_frame(threshold):
    rng = np.random.default_rng(0)
    tracker = Tracker(SkeletonParams(threshold=threshold))
    heads = []
    for k in range(12):
        result = tracker(larva(0.25 * k, rng), k)
        assert result.ok.all(), (k, result.reasons)
        heads.append(result.points[0, 0])
    heads = np.array(heads)
    assert np.hypot(*(heads - NOTCH).T).max() < 1.5, heads
