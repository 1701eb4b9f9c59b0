"""The ``retraced`` check (sss.track.flags.retraced): a curve that runs down a tube and back up it,
told from bodies that bend, touch or cross themselves, on tubes drawn with a known half-width."""
import cv2
import numpy as np
import pytest

from sss.curve import resample
from sss.fields import distance_field
from sss.track.flags import retraced

HALF_WIDTH = 5


def tube(*polylines, half_width: int = HALF_WIDTH, shape=(120, 160)) -> np.ndarray:
    """The distance field of tubes of ``half_width`` along ``polylines`` (each [n, 2], x y)."""
    mask = np.zeros(shape, np.uint8)
    for line in polylines:
        cv2.polylines(mask, [np.round(line).astype(np.int32)], False, 1, 2 * half_width + 1)
    return distance_field(mask.astype(bool))


def line(*points, n: int = 400) -> np.ndarray:
    return resample(np.array(points, float), n)


def arc(centre, radius: float, start: float, stop: float, n: int = 200) -> np.ndarray:
    t = np.linspace(start, stop, n)
    return np.column_stack([centre[0] + radius * np.cos(t), centre[1] + radius * np.sin(t)])


def test_a_curve_down_a_tube_and_back_up_it_is_retraced():
    D = tube(line((20, 60), (130, 60)))
    # the curve runs to x = 120 on the tube's axis, turns, and comes back 2 px to its side
    down = line((20, 60), (120, 60), n=300)
    back = line((120, 62), (90, 62), n=100)
    assert retraced(np.vstack([down, arc((120, 61), 1.0, -np.pi / 2, np.pi / 2, 20), back]), D, (0, 0))


@pytest.mark.parametrize("gap", [0, 2])
def test_a_body_bent_back_on_itself_that_touches_is_not_retraced(gap):
    # a hairpin whose two legs lie two half-widths (+ gap) apart: the tightest a body can bend
    radius = HALF_WIDTH + gap / 2
    legs = [line((20, 60 - radius), (100, 60 - radius), n=200),
            arc((100, 60), radius, -np.pi / 2, np.pi / 2),
            line((100, 60 + radius), (20, 60 + radius), n=200)]
    curve = np.vstack(legs)
    assert not retraced(curve, tube(curve), (0, 0))


def test_a_body_that_crosses_itself_is_not_retraced():
    # a loop whose two passes cross at a right angle (a coil seen from above)
    curve = np.vstack([line((20, 100), (80, 40), n=200), arc((95, 55), 21.2, -3 * np.pi / 4, 3 * np.pi / 4, 300),
                       line((80, 70), (140, 10), n=200)])
    assert not retraced(curve, tube(curve), (0, 0))


def test_a_straight_and_a_curled_body_are_not_retraced():
    straight = line((20, 60), (140, 60))
    assert not retraced(straight, tube(straight), (0, 0))
    spiral = np.vstack([line((10, 60), (60, 60), n=100), arc((60, 40), 20, np.pi / 2, -np.pi, 300)])
    assert not retraced(spiral, tube(spiral), (0, 0))


def test_the_curve_is_read_in_frame_pixels_against_the_fields_box():
    D = tube(line((20, 60), (130, 60)))
    down, back = line((20, 60), (120, 60), n=300), line((120, 62), (90, 62), n=100)
    curve = np.vstack([down, back]) + (300, 200)
    assert retraced(curve, D, (300, 200)) and not retraced(curve, D, (0, 0))


def test_a_thin_tip_pressed_against_the_bodys_side_is_not_retraced():
    # a body of half-width 5 whose last stretch, 1.5 px in half-width, turns and runs back along its
    # side, touching it: their axes 6.5 px apart, more than the wider half-width
    body = line((20, 60), (110, 60), n=300)
    tip = line((110, 66.5), (60, 66.5), n=150)
    D = tube(body, half_width=5)
    thin = tube(tip, half_width=1)  # (a 3 px wide line: half-width 1.5 between pixel centres)
    D = distance_field((D > 0) | (thin > 0))
    curve = np.vstack([body, arc((110, 63.25), 3.25, -np.pi / 2, np.pi / 2, 20), tip])
    assert not retraced(curve, D, (0, 0))
