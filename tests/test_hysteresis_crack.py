"""A one-pixel crack inside a body is body: a worm in a masked video (Tierpsy's: a black floor, the
worm's rim bright, its midline dark) keeps its whole tip in the hysteresis mask.

The generated worm: a bright tube on a black floor whose midline, from its tip back over a third of
its length, is a line one pixel wide at a fifth of the rim's brightness (far above the floor's noise,
below a quarter of the core's contrast, which the lenient level asks of a part outside the core).
"""
import numpy as np

from sss.segment.hysteresis import cracks, hysteresis_foreground
from sss.synth.render import body_coverage

SHAPE = (120, 200)
HALF_WIDTH = 4.0


def test_a_crack_is_filled_not_a_gap_or_an_outline_step():
    comb = np.zeros((7, 12), bool)
    comb[1:6, 1:11] = True
    comb[3, 5:11] = False  # a crack from the right end into the body
    inside = cracks(comb, np.ones_like(comb))
    assert inside[3, 5:11].all() and inside.sum() == 6  # the whole crack, to its open end
    apart = np.zeros((5, 9), bool)
    apart[1:4, 0:4] = apart[1:4, 5:9] = True  # two parts a pixel apart: a gap, no crack
    assert not cracks(apart, np.ones_like(apart)).any()
    steps = np.tril(np.ones((8, 8), bool))  # a staircase outline
    assert not cracks(steps, np.ones_like(steps)).any()


def test_a_notch_a_few_pixels_deep_is_no_crack():
    block = np.zeros((7, 12), bool)
    block[1:6, 1:11] = True
    block[3, 8:11] = False  # a notch in the outline, three pixels deep
    assert not cracks(block, np.ones_like(block)).any()
    block[3, 7] = False  # now a crack four pixels long
    assert cracks(block, np.ones_like(block))[3, 7:11].all()
    assert not cracks(block, np.zeros_like(block)).any()  # a crack as dark as the floor stays out


def worm_frame(rng) -> tuple[np.ndarray, np.ndarray]:
    """(frame uint8, true centreline [M, 2]): a bright worm of HALF_WIDTH on a black floor."""
    s = np.linspace(0.0, 1.0, 400)
    centre = np.column_stack([30 + 140 * s, 60 + 12 * np.sin(2 * np.pi * s)])
    cover = body_coverage([centre], [np.full(len(s), HALF_WIDTH)], SHAPE)
    frame = 180.0 * cover
    # the dark midline crack over the tip's third, one pixel wide (the pixels nearest the centreline)
    for x, y in centre[s > 2 / 3]:
        frame[int(round(y)), int(round(x))] = 36.0
    frame += rng.normal(0.0, 1.5, SHAPE).clip(0, None)
    return np.clip(frame, 0, 255).astype(np.uint8), centre


def test_the_crack_is_in_the_mask():
    frame, centre = worm_frame(np.random.default_rng(1))
    mask = hysteresis_foreground(frame, "bright") > 0
    crack = [(int(round(y)), int(round(x))) for x, y in centre[np.linspace(0, 1, len(centre)) > 0.7]]
    assert all(mask[r, c] for r, c in crack[:-3])
