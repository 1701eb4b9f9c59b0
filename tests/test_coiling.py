"""The coiling worm's generator (sss.synth.coiling, issue 29) against facts known without it: where the
rendered body is darkest, its length, where its silhouette overlaps itself and a hand-built hairpin's gap."""
from __future__ import annotations

import cv2
import numpy as np
import pytest

from sss.synth import coiling
from sss.synth.render import body_coverage, tube_area

#: a worm of 100 px (half-width 3.8 px) crawling fast, so a clip through a turn is 70-90 frames
FAST = dict(length=100.0, speed=4.0)


def _length(points):
    return float(np.hypot(*np.diff(points, axis=0).T).sum())


def test_truth_lies_on_the_darkest_ridge():
    worm = coiling.CoilingWorm(turns=(), frames=3, length=80.0, seed=3)
    true = coiling.truth(worm)
    for k in range(worm.frames):
        image = coiling.clean_frame(worm, k).astype(np.float32)
        centre = true["centrelines"][k]
        tangent = np.gradient(centre, axis=0)
        normal = np.column_stack([-tangent[:, 1], tangent[:, 0]]) / np.hypot(*tangent.T)[:, None]
        inner = slice(int(0.15 * len(centre)), int(0.85 * len(centre)), 10)  # clear of the round ends
        offsets = np.linspace(-6.0, 6.0, 121)
        samples = centre[inner, None, :] + offsets[None, :, None] * normal[inner, None, :]
        maps = samples.astype(np.float32)
        profile = cv2.remap(image, maps[..., 0], maps[..., 1], cv2.INTER_LINEAR)
        near = np.abs(offsets) <= 2.0  # the ridge's bottom, a parabola fitted across it
        a, b, _ = np.polyfit(offsets[near], profile[:, near].T, 2)
        darkest = -b / (2 * a)
        assert np.all(a > 0) and np.max(np.abs(darkest)) <= 0.25 and np.mean(np.abs(darkest)) <= 0.1, darkest
        # the body is dark on a light floor: its midline at least 100 grey levels below the floor 6 px off
        assert np.all(profile[:, 60] < profile[:, [0, -1]].min(axis=1) - 100)


def test_the_body_keeps_its_length_and_crawls_at_its_speed():
    worm = coiling.through_turns(("delta",), **FAST)
    true = coiling.truth(worm)
    lengths = np.array([_length(c) for c in true["centrelines"]])
    assert np.all(np.abs(lengths - 100.0) < 0.3), (lengths.min(), lengths.max())
    head_steps = np.hypot(*np.diff(true["centrelines"][:, 0], axis=0).T)
    assert np.all(np.abs(head_steps - 4.0) < 0.1)
    # the half-width: uniform in the middle, both ends alike
    radius = true["radius"][0]
    assert np.allclose(radius, radius[::-1]) and np.isclose(radius[len(radius) // 2], 0.038 * 100.0)


def _hairpin(gap: float, radius: float = 3.0):
    """A straight leg of 100 px, a half circle and the leg back, the legs' edges ``gap`` px apart."""
    d = 2 * radius + gap
    leg = np.column_stack([np.linspace(0.0, 100.0, 200), np.zeros(200)])
    angle = np.linspace(-np.pi / 2, np.pi / 2, 60)[1:-1]
    bend = np.column_stack([100.0 + d / 2 * np.cos(angle), d / 2 + d / 2 * np.sin(angle)])
    back = leg[::-1] + [0.0, d]
    points = np.vstack([leg, bend, back])
    return points, np.full(len(points), radius)


@pytest.mark.parametrize("gap, touching", [(1.0, True), (2.0, False), (-2.0, True), (5.0, False)])
def test_self_contact_on_a_hand_built_hairpin(gap, touching):
    points, radius = _hairpin(gap)
    contact, measured = coiling.self_contact(points, radius)
    assert contact is touching
    assert measured == pytest.approx(gap, abs=0.05)


def test_self_contact_of_a_straight_body_and_of_a_crossing():
    straight = np.column_stack([np.linspace(0, 100, 300), np.zeros(300)])
    contact, gap = coiling.self_contact(straight, np.full(300, 3.0))
    assert not contact and gap == pytest.approx(3 * 6.0 - 6.0, abs=0.5)  # the nearest pair 3 widths apart
    line = np.linspace(0.0, 60.0, 150)
    crossing = np.vstack([np.column_stack([line, line]),  # down the diagonal, up the side, back across
                          np.column_stack([np.full(150, 60.0), 60.0 - line])[1:],
                          np.column_stack([60.0 - line, line])[1:]])
    contact, gap = coiling.self_contact(crossing, np.full(len(crossing), 3.0))
    assert contact and gap < -5.5  # the diagonals cross at (30, 30): the parts overlap by their width, 6 px


@pytest.mark.parametrize("turn", coiling.TURN_KINDS)
def test_contact_where_the_silhouette_overlaps_itself(turn):
    """Where the drawn body covers less floor than its tube's area, parts of it overlap: contact; where
    ``contact`` is false no part overlaps (the silhouette's area is the tube's). The delta turn and the
    coil cross the body; the omega turn's head only touches it."""
    worm = coiling.through_turns((turn,), **FAST)
    true = coiling.truth(worm)
    shape = true["shape"]
    deficit = []
    for centre, radius in zip(true["centrelines"], true["radius"]):
        s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(centre, axis=0).T))])
        deficit.append(tube_area(radius, s) - body_coverage([centre], [radius], shape).sum())
    deficit = np.array(deficit)
    area = tube_area(true["radius"][0], np.linspace(0.0, 100.0, len(true["radius"][0])))
    overlapping = deficit > 0.02 * area  # the drawing's own error stays within 1 % of the area
    assert overlapping.sum() >= (0 if turn == "omega" else 4)  # a crossing does make the body overlap itself
    assert np.all(true["contact"][overlapping])
    assert np.all(np.abs(deficit[~true["contact"]]) < 0.015 * area)
    assert np.all(true["turn"][true["contact"]] == turn)  # contacts only while the body is in the turn
    assert not true["contact"][0] and not true["contact"][-1]  # it crawls in and out


def test_no_contact_on_the_plain_crawl():
    true = coiling.truth(coiling.through_turns((), **FAST))
    assert not true["contact"].any() and np.all(true["gap"] > 5.0) and np.all(true["turn"] == "")


def test_the_same_seed_gives_the_same_clip(tmp_path):
    worm = coiling.CoilingWorm(turns=("coil",), frames=4, seed=7, **FAST)
    first = [coiling.frame(worm, k) for k in range(worm.frames)]
    coiling._layout.cache_clear()
    again = coiling.CoilingWorm(turns=("coil",), frames=4, seed=7, **FAST)
    assert all(np.array_equal(a, b) for a, b in zip(first, (coiling.frame(again, k) for k in range(4))))
    other = coiling.CoilingWorm(turns=("coil",), frames=4, seed=8, **FAST)
    assert not np.array_equal(first[0], coiling.frame(other, 0))
    # the noise is the camera's: about its sigma round the noiseless frame
    assert np.std(first[0].astype(float) - coiling.clean_frame(worm, 0)) == pytest.approx(3.0, abs=0.3)
    folder = coiling.write_clip(worm, tmp_path / "clip")
    files = sorted(folder.iterdir())
    assert len(files) == 4 and np.array_equal(cv2.imread(str(files[2]), cv2.IMREAD_GRAYSCALE), first[2])


def test_a_body_that_crosses_itself_is_drawn_whole():
    """A tube whose centreline crosses itself (a loop, as a delta turn or a coil draws it) covers its
    crossing fully: its outline is no simple polygon, and one filled even-odd would leave the overlap
    as a hole of floor."""
    t = np.linspace(-1.0, 1.0, 400)
    loop = np.column_stack([60 + 40 * np.sin(np.pi * t), 60 + 25 * np.sin(2 * np.pi * t)])  # a figure eight
    cover = body_coverage([loop], [4.0], (120, 120))
    assert cover[60, 60] == 1.0  # the crossing, where both passes lie
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(loop, axis=0).T))])
    overlap = tube_area(np.full(len(loop), 4.0), s) - cover.sum()
    assert 0 < overlap < 2 * (2 * 4.0) ** 2  # what it lacks of the tube's area: the crossing's square, about
