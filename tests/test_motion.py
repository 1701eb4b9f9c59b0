"""Each end's search disc and jump limit (sss.track.motion) against steps and lengths given by hand."""
from collections import deque

import numpy as np

from sss.track import flags
from sss.track.motion import JUMP_SHARE, MARGIN, EndMotion


def motion_of(steps, length=100.0, epsilon=20.0, max_tip_jump=None):
    """An end-mode EndMotion whose tip took ``steps`` (px, one per frame) on a body of ``length`` px."""
    lengths = [deque([length] * 5)]
    motion = EndMotion(epsilon, max_tip_jump, True, lengths)
    position = np.zeros(2)
    for step in steps:
        motion.carried([np.zeros(2), position], [np.zeros(2), position + [step, 0.0]])
        position = position + [step, 0.0]
    return motion


def test_a_still_end_keeps_epsilon_and_a_steady_fast_end_gets_twice_its_step():
    motion = motion_of([8.0] * 5)
    assert motion.radius(0) == 20.0                  # the basal end did not move
    assert motion.radius(1) == 20.0                  # twice 8 px is under epsilon
    assert motion_of([15.0] * 5).radius(1) == MARGIN * 15.0


def test_the_disc_stops_at_half_the_body_and_the_jump_limit_is_half_the_body():
    motion = motion_of([40.0] * 5, length=100.0)
    assert motion.radius(1) == JUMP_SHARE * 100.0
    assert motion.jump(1) == JUMP_SHARE * 100.0 and motion.jump(0) == JUMP_SHARE * 100.0
    assert motion_of([40.0] * 5, max_tip_jump=12.0).jump(1) == 12.0


def test_one_slip_does_not_widen_the_disc_and_unknown_ends_are_no_step():
    motion = motion_of([2.0, 2.0, 25.0, 2.0, 2.0])
    assert motion.radius(1) == 20.0                  # median step 2 px: epsilon
    motion.carried([None, np.array([np.nan, 0.0])], [np.zeros(2), np.zeros(2)])
    assert [len(s) for s in motion.steps] == [5, 5]  # nothing recorded from an unknown position


def bent_body(tip_angle: float, shift=(0.0, 0.0), length: float = 100.0, n: int = 100) -> np.ndarray:
    """A body [n, 2] held at (0, 0) pointing right, straight over its basal third, then bending on a
    circular arc so that its tangent turns by ``tip_angle`` (radians) at the tip; moved by ``shift``."""
    s = np.linspace(0.0, length, n)
    angle = np.where(s < length / 3, 0.0, tip_angle * (s - length / 3) / (2 * length / 3))
    steps = np.diff(s)[:, None] * np.column_stack((np.cos(angle[:-1]), np.sin(angle[:-1])))
    return np.vstack(([0.0, 0.0], np.cumsum(steps, axis=0))) + shift


def test_a_tail_swinging_from_a_still_head_is_no_jump_but_a_moved_body_is():
    before, after = bent_body(1.6), bent_body(-1.6)  # a C-bend to one side, then the other
    swing = float(np.hypot(*(after[-1] - before[-1])))
    assert swing > JUMP_SHARE * 100.0                # beyond half the body: tip_jump before
    assert flags.held_still(after, before)           # the basal third did not move
    assert not flags.held_still(bent_body(-1.6, shift=(0.0, 3.0)), before)  # the whole body moved 3 px
    assert not flags.held_still(after, None)         # no good frame before: nothing to compare
    motion = motion_of([5.0] * 5, length=100.0)
    assert motion.jump(1) == JUMP_SHARE * 100.0 < swing <= motion.jump(1, swinging=True) == 100.0
