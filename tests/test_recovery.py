"""Recovery after a loss (issue 18), on synthetic bodies with known answers: two arms touching and
parting keep their identities, an arm that vanishes for a few frames is found again with its own
identity, and a tail cut for a few frames does not leave the whole frames after it flagged."""
import numpy as np
import pytest

from sss.params import SkeletonParams
from sss.synth import shapes
from sss.track import Tracker

CENTRE = np.array([320.0, 260.0])


def _arm(base: float, bend: float, length: float = 170.0):
    """A star arm from CENTRE at angle ``base`` (rad, image y down) turning by ``bend`` rad along it."""
    s = np.linspace(0, 1, shapes.M)
    heading = base + bend * s
    step = np.column_stack([np.cos(heading), np.sin(heading)]) * (length / (shapes.M - 1))
    xy = CENTRE + np.concatenate(([[0, 0]], np.cumsum(step[1:], axis=0)))
    return xy, np.where(s < 0.12, 22 - 80 * s, 0) + (s >= 0.12) * (12.4 + (2.0 - 12.4) * s)


def _tracker(arms, mode="max-distance", frames=40):
    """Given first-frame points; mode "track": the basal point given on every frame (the hub, so a
    contact's filled loop cannot pull the basal point away and the test is of the tips alone)."""
    params = SkeletonParams(arms=len(arms), basal=tuple(CENTRE), tips=[tuple(a[0][-1]) for a in arms],
                            basal_mode=mode, basal_track="given" if mode == "track" else None)
    return Tracker(params, track={i: tuple(CENTRE) for i in range(frames)} if mode == "track" else None)


def _truth(arms):
    return np.array([shapes.extreme_point(*a) for a in arms])


def _touch(t: float) -> float:
    """0 -> 1 -> 0 over t in [0, 1]: how far two arms bend towards each other."""
    return float(np.clip(1.6 * np.sin(np.pi * t), 0, 1))


def touching(i: int, n: int = 30):
    """Three arms: arms 1 and 2 (60 deg apart) bend towards each other until their tips merge, then part."""
    b = 1.02 * _touch(i / (n - 1))
    return [_arm(-np.pi / 2 - 0.52, b), _arm(-np.pi / 2 + 0.52, -b), _arm(np.pi / 2, 0.3 * np.sin(i / 5))]


def test_two_arms_touching_and_parting_keep_their_identities(rng):
    """Every ok arm is on its own tip; while the tips touch the two arms are never both ok; once the
    tips are apart again (more than 30 px) every arm is ok again, on its own tip."""
    n = 30
    tracker = _tracker(touching(0, n), mode="track")
    merged = parted = 0
    for i in range(n):
        arms = touching(i, n)
        result = tracker(shapes.render(arms, rng), i)
        truth = _truth(arms)
        error = np.hypot(*(result.tips - truth).T)
        assert not (result.ok & ~(error <= 2.0)).any(), (i, error, result.reasons)  # ok means right
        if np.hypot(*(result.tips[0] - result.tips[1])) < 5:
            merged += 1
            assert not (result.ok[0] and result.ok[1]), (i, result.reasons)
        if i > n // 2 and np.hypot(*(truth[0] - truth[1])) > 30:
            parted += 1
            assert result.ok.all(), (i, result.reasons)
    assert merged >= 5 and parted >= 5  # the case does bring the tips together and apart


def vanishing(i: int, gone=range(8, 13)):
    """Three arms turning; arm 2 is gone (cut to the hub) in the frames ``gone``, and swings on by
    0.3 rad meanwhile (its tip comes back about 55 px from where it was last seen, beyond epsilon)."""
    swing = 0.06 * np.clip(i - gone.start + 1, 0, len(gone))
    arms = [_arm(-np.pi / 2 + 2 * np.pi * k / 3 + 0.03 * i + (k == 1) * swing, 0.4 * np.sin(0.2 * i + k))
            for k in range(3)]
    if i in gone:
        xy, radius = arms[1]
        arms[1] = (xy[:60], radius[:60])
    return arms


def test_lost_arm_is_found_again_with_its_identity(rng):
    tracker = _tracker(vanishing(0))
    for i in range(22):
        arms = vanishing(i)
        result = tracker(shapes.render(arms, rng), i)
        truth = _truth(arms)
        if i in range(8, 13):
            assert not result.ok[1], (i, result.reasons)
            assert result.ok[[0, 2]].all(), (i, result.reasons)
            continue
        assert result.ok.all(), (i, result.reasons)
        assert np.hypot(*(result.tips - truth).T).max() <= 1.5, i


def tail_cut(i: int, cut=range(10, 14)):
    """The S-shaped tube (mode end, one arm); its tail (the thin end) cut by 30 % in the frames ``cut``."""
    xy, radius = shapes.s_shape(2 * np.pi * i / 120)[0]
    if i in cut:
        keep = int(0.7 * len(xy))
        xy, radius = xy[:keep], radius[:keep]
    return [(xy, radius)]


def test_whole_frames_after_a_tail_cut_are_ok(rng):
    tracker = Tracker(SkeletonParams())
    for i in range(30):
        arms = tail_cut(i)
        result = tracker(shapes.render(arms, rng), i)
        if i in range(10, 14):
            continue
        assert result.ok.all(), (i, result.reasons)
        ends = sorted([result.basal, result.tips[0]], key=lambda p: p[0])
        truth = sorted([arms[0][0][0], shapes.extreme_point(*arms[0])], key=lambda p: p[0])
        assert np.hypot(*(ends[1] - truth[1])) <= 2.0, i  # the tail end is the whole tail again


def teleported(i: int, thin: float = 2.0):
    """A straight tube (thick end first) that, from frame 6 on, lies across the frame elsewhere,
    turned by 90 degrees: its new ends are as near to the last head as to the last tail, so the
    positions cannot orient it."""
    s = np.linspace(0, 1, shapes.M)
    if i < 6:
        xy = np.column_stack([170 + 300 * s, np.full_like(s, 120.0 + i)])
    else:
        xy = np.column_stack([np.full_like(s, 320.0 + i), 90 + 300 * s])
    return [(xy, 10.0 + (thin - 10.0) * s)]


@pytest.mark.parametrize("thin", [2.0, 10.0], ids=["tapered", "even-width"])
def test_orientation_after_a_restart_is_decided_over_a_stretch(rng, thin):
    """Tapered: after the jump, the first frames are orientation_unsure, then ok with the thick end
    basal. Even width: the body has no thick end, so no head to get wrong: the frames after the jump
    are ok again with the ends the positions give (as a worm's first frame)."""
    tracker = Tracker(SkeletonParams(max_tip_jump=400.0))
    oks = []
    for i in range(14):
        arms = teleported(i, thin)
        result = tracker(shapes.render(arms, rng), i)
        if i < 6:
            assert result.ok.all(), (i, result.reasons)
            continue
        oks.append(bool(result.ok[0]))
        if result.ok[0] and thin < 10:
            assert np.hypot(*(result.basal - arms[0][0][0])) < 12, (i, result.basal)  # the thick end
    if thin < 10:
        assert not oks[0] and all(oks[4:]), oks
    else:
        assert all(oks[2:]), oks
