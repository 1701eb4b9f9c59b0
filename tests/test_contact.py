"""The geometry that tracks animals through a contact (sss.track.contact), on shapes whose answer is
known: straight lines, their Voronoi split, their continuation ahead, masks they do or do not explain."""
import numpy as np

from sss.track.contact import at_the_contact, continued, explained, held_to_length, own_side, parted_by_curves
from sss.track.result import FrameResult


def line(x0, y0, x1, y1, n=50):
    return np.column_stack((np.linspace(x0, x1, n), np.linspace(y0, y1, n)))


def test_a_pixel_belongs_to_the_nearer_curve():
    parts = parted_by_curves([line(0, 10, 39, 10), line(0, 20, 39, 20)], (0, 0, 40, 30))
    rows = np.arange(30)
    assert (parts[rows < 15] == 0).all() and (parts[rows > 15] == 1).all()


def test_a_curve_continues_straight_ahead_at_both_ends():
    ahead = continued(line(10, 5, 20, 5), 4.0)
    assert np.isclose(ahead[:, 0].max(), 24.0) and np.isclose(ahead[:, 0].min(), 6.0)
    assert np.allclose(ahead[:, 1], 5.0)


def test_an_end_within_the_two_half_widths_of_the_other_way_is_at_the_contact():
    ways = [line(0, 10, 30, 10), line(40, 0, 40, 30)]  # a horizontal body heading at a vertical one
    ends = np.array([[36.0, 10.0], [0.0, 10.0]])  # its head 4 px from the other's axis, its tail far
    at = at_the_contact(ends, ways, 0, widths=[6.0, 6.0])  # half-widths 3 + 3 + 1 px
    assert at.tolist() == [True, False]
    assert not at_the_contact(np.array([[32.0, 10.0]]), ways, 0, [6.0, 6.0]).any()  # 8 px off: clear


def test_the_own_side_keeps_a_crossing_overlap_and_no_more_of_the_other_body_than_the_slack():
    allowed = np.ones((41, 41), bool)
    ways = [line(0, 20, 40, 20), line(20, 0, 20, 40)]  # an X
    side = own_side(allowed, ways, 0, width=3.0)
    assert side[20, :].all()  # the whole horizontal axis, the crossing included
    assert side[18:23, 20].all()  # the overlap: within the slack of the other's axis
    assert not side[30, 20] and not side[5, 20]  # the other body's arms beyond the slack


def result_with(mask, box):
    return FrameResult(np.zeros((1, 2, 2)), np.zeros(2), np.zeros((1, 2)), [[]], np.zeros(1), int(mask.sum()),
                       mask=mask, box=box)


def test_a_merged_mask_is_explained_only_where_every_pixel_lies_near_a_curve():
    mask = np.zeros((20, 40), bool)
    mask[8:13, :] = True  # a bar 5 px wide along y = 10
    curves = [line(0, 10, 39, 10)[None]]
    assert explained([result_with(mask, (0, 0, 40, 20))], curves, reach=3.0)
    mask[13:19, 30:35] = True  # a lobe no curve runs into
    assert not explained([result_with(mask, (0, 0, 40, 20))], curves, reach=3.0)


def test_an_end_hidden_at_the_contact_is_held_to_the_body_length_from_the_free_end():
    from collections import deque
    from types import SimpleNamespace

    # a 100 px body whose tip ran 6 px on into the other body (the travel time's farthest point)
    line = np.column_stack([np.linspace(10, 116, 1000), np.full(1000, 20.0)])
    mask = np.zeros((40, 140), bool)
    mask[15:26, 5:125] = True
    result = FrameResult(line[None], line[0], line[-1:], [[]], np.array([106.0]), int(mask.sum()), mask=mask,
                         box=(0, 0, 140, 40))
    tracker = SimpleNamespace(recent_lengths=[deque([100.0] * 5 + [106.0])], tips=np.zeros((1, 2)),
                              basal=np.zeros(2), anchor=None, last_curve=None, prior=None)
    way = np.column_stack([np.linspace(10, 112, 200), np.full(200, 20.0)])
    held = held_to_length(tracker, result, np.array([False, True]), 8.0, way)
    assert held is not None and held.lengths[0] == 100.0
    assert np.allclose(held.points[0, 0], (10, 20)) and np.allclose(held.points[0, -1], (110, 20), atol=1e-6)
    assert np.allclose(tracker.tips[0], (110, 20), atol=1e-6) and tracker.recent_lengths[0][-1] == 100.0
    # both ends at the contact, or a curve a width off the body's length: which body is which is not sure
    tracker.recent_lengths = [deque([100.0] * 5 + [106.0])]
    assert held_to_length(tracker, result, np.array([True, True]), 8.0, way) is None
    assert held_to_length(tracker, result, np.array([False, True]), 5.0, way) is None
    # an end off its own way (drawn sideways into the other body) is not held
    aside = way + (0.0, 6.0)
    assert held_to_length(tracker, result, np.array([False, True]), 8.0, aside) is None
