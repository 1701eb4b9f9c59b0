"""The end's walk along the ridge (sss.backtrack.refine_end) on an analytic body: a stadium (a band
with round caps), whose extreme points are known."""
import numpy as np

from sss import backtrack as bt
from sss.fields import distance_field

#: the stadium: its axis from (X0, Y) to (X1, Y), radius R (pixel centres within R are body)
X0, X1, Y, R = 15.0, 60.0, 20.0, 6.0
#: its left extreme point: the silhouette's edge, half a pixel beyond the last body pixel on the axis
EXTREME = (X0 - R - 0.5, Y)


def stadium() -> np.ndarray:
    yy, xx = np.mgrid[0:41, 0:76].astype(float)
    along = np.clip(xx, X0, X1)
    return np.hypot(xx - along, yy - Y) <= R


def test_an_end_on_the_caps_rim_is_walked_to_the_extreme_point():
    D = distance_field(stadium())
    rim = (X0 - R * np.cos(0.8), Y - R * np.sin(0.8) + 0.3)  # a raw maximum of T may sit there
    path = np.vstack([np.linspace(rim, (X0, Y), 12), np.column_stack((np.arange(X0 + 0.5, 50.0, 0.5),
                                                                      np.full(69, Y)))])
    refined = bt.refine_end(path, D, 0.5)
    assert np.hypot(*(refined[0] - EXTREME)) < 0.3


def test_a_path_that_circles_at_the_join_is_walked_from_where_it_leaves():
    # a descent that stalled at its goal circles there: reversed (the automatic start's second end), the
    # path starts with those turns, and the chord over a radius ahead is zero; the end stays unrefined
    # unless the heading is taken to where the path leaves them
    D = distance_field(stadium())
    start = np.array([X0 - R * np.cos(0.8), Y - R * np.sin(0.8) + 0.3])
    join = np.array([X0 + 8.0, Y])  # beyond twice the radius from the start: where the ridge is joined
    lead = np.linspace(start, join, 20)
    circling = np.array([join + (0.25, 0.1), join] * 12)
    onwards = np.column_stack((np.arange(join[0] + 0.5, 55.0, 0.5), np.full(63, Y)))
    path = np.vstack([lead, circling, onwards])
    refined = bt.refine_end(path, D, 0.5)
    assert refined is not path
    assert np.hypot(*(refined[0] - EXTREME)) < 0.3
