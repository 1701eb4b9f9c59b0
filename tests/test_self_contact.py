"""A body that touches itself, tracked through the contact from its last good curve
(sss.track.self_contact): the geometry on analytic curves, and the generated crawling worm's turns
against the generator's true centrelines."""
import numpy as np
import pytest

from sss.curve import arc_length, of_length
from sss.params import SkeletonParams
from sss.synth.coiling import through_turns, truth, frame
from sss.synth.variations.scoring import frame_score
from sss.track.self_contact import contact_pairs, cut_points, ends_at_contact
from sss.track.tracker import Tracker


def loop_curve(gap: float, n: int = 400) -> np.ndarray:
    """A straight stem (y = 0, x from -60 to 0), a circle of radius 15 round to where it began, then
    on along a line that passes ``gap`` px above the stem's start: a curve that comes within ``gap``
    of itself once, where the loop closes."""
    stem = np.column_stack([np.linspace(-60, 0, n // 4), np.zeros(n // 4)])
    t = np.linspace(0, 2 * np.pi, n // 2)[1:]
    loop = np.column_stack([15 * np.sin(t), 15 - 15 * np.cos(t) + gap * t / (2 * np.pi)])
    tail = np.column_stack([np.linspace(0, 40, n // 4)[1:], np.full(n // 4 - 1, gap)])
    return np.vstack([stem, loop, tail])


def test_a_straight_curve_touches_itself_nowhere():
    line = np.column_stack([np.linspace(0, 100, 200), np.zeros(200)])
    assert len(contact_pairs(line, 4.0)) == 0 and cut_points(line, 4.0) == []
    assert not ends_at_contact(line, 4.0).any()


def test_a_loop_is_cut_once_on_its_far_side_clear_of_the_contact():
    curve = loop_curve(gap=6.0)  # the loop closes 6 px apart: two half-widths of 3 touch
    pairs = contact_pairs(curve, 3.0)
    assert len(pairs)
    cuts = cut_points(curve, 3.0)
    assert len(cuts) == 1
    s = arc_length(curve)
    # every contact pair is parted by the cut, which lies on the loop's far side: half way round it
    assert all(i < cuts[0] < j for i, j in pairs)
    loop_start, loop_end = s[len(curve) // 4 - 1], s[len(curve) // 4 + len(curve) // 2 - 2]
    assert abs(s[cuts[0]] - 0.5 * (loop_start + loop_end)) < 0.2 * (loop_end - loop_start)
    # a hairpin whose arms lie two half-widths plus a body width apart touches; five widths apart not
    assert len(cut_points(hairpin(11.0), 3.0)) == 1 and cut_points(hairpin(30.0), 3.0) == []


def hairpin(apart: float) -> np.ndarray:
    """Two straight arms 50 px long, ``apart`` px apart, joined by a half circle."""
    r = apart / 2
    t = np.linspace(0, np.pi, 60)[1:-1]
    arm = np.linspace(-50, 0, 100)
    return np.vstack([np.column_stack([arm, np.full(100, -r)]), np.column_stack([r * np.sin(t), -r * np.cos(t)]),
                      np.column_stack([arm[::-1], np.full(100, r)])])


def test_a_curve_is_held_to_its_length_from_the_end_that_is_free():
    line = np.column_stack([np.linspace(0, 100, 201), np.zeros(201)])
    kept = of_length(line, 90.0, from_start=True)
    assert np.allclose(kept[0], (0, 0)) and np.allclose(kept[-1], (90, 0)) and len(kept) == 201
    kept = of_length(line, 90.0, from_start=False)
    assert np.allclose(kept[0], (10, 0)) and np.allclose(kept[-1], (100, 0))
    longer = of_length(line, 104.0, from_start=True)  # continued straight on
    assert np.allclose(longer[-1], (104, 0), atol=1e-6)


def run_turn(turns):
    """Per frame of the generated worm's clip: (contact, ok, wrong, mean error)."""
    worm = through_turns(turns)
    true = truth(worm)
    tracker = Tracker(SkeletonParams())
    rows = []
    for k in range(np.flatnonzero(true["contact"])[-1] + 10):  # through the turn and a little after
        result = tracker(frame(worm, k), k)
        ok = not result.reasons[0]
        score = frame_score(result.points[0], true["centrelines"][k], true["radius"][k]) if ok else None
        rows.append((bool(true["contact"][k]), ok, bool(score and score["wrong"]),
                     score["mean_error"] if ok else np.nan))
    return rows


@pytest.mark.parametrize("turn, right_at_least", [("omega", 6), ("coil", 10)])
def test_the_crawling_worm_is_tracked_through_its_turn(turn, right_at_least):
    """Before the tracker went through contacts 1 of the omega's 27 contact frames and 1 of the
    coil's 60 were ok (the shortest path cut across the contact: ``length_change``)."""
    rows = run_turn((turn,))
    contact = [r for r in rows if r[0]]
    right = [r for r in contact if r[1] and not r[2]]
    wrong = [r for r in contact if r[1] and r[2]]
    assert len(right) >= right_at_least
    assert np.mean([r[3] for r in right]) <= 1.5
    assert len(wrong) <= 2
    others = [r for r in rows if not r[0]]
    assert sum(r[1] for r in others) >= 0.98 * len(others)
