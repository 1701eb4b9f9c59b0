"""The rule of ``threshold: auto`` (sss.segment.choose): which candidate it takes from the decision
frames' evidence, and that stopping early once the frames left cannot change the outcome gives the
outcome of all frames, for every sequence of evidence (up to LONGEST frames)."""
from itertools import product

import pytest

from sss.params import SkeletonParams
from sss.segment.choose import BLOCK_HALF_WIDTHS, DECISION_FRAMES, Evidence, body_block, choose, decided


def evidence(misses) -> list[Evidence]:
    return [Evidence(5 * k, 100.0, 30.0 if m else 0.0, 1.0, 3.0 if m else 0.0, m) for k, m in enumerate(misses)]


@pytest.mark.parametrize("misses, expected", [
    ([], "hysteresis"), ([True], "adaptive"), ([True, False], "hysteresis"), ([True, True], "adaptive"),
    ([True] + [False] * 7, "hysteresis"),
    ([True, True] + [False] * 6, "hysteresis"), ([True] * 4 + [False] * 4, "adaptive"),
])
def test_the_sensitive_candidate_needs_half_the_frames_and_two(misses, expected):
    assert choose(SkeletonParams(), evidence(misses))[1]["chosen"] == expected


def test_the_sensitive_window_follows_a_wide_body_and_keeps_a_users():
    default = SkeletonParams()
    assert body_block(default, 51 / BLOCK_HALF_WIDTHS) == 51  # no body narrower than the default's own changes it
    assert body_block(default, 2.0) == 51
    assert body_block(default, 12.4) == 87  # 7 half-widths of 12.4 px: 86.8, the next odd size
    assert body_block(SkeletonParams(adaptive_block=31), 12.4) == 31  # a user's block is the user's
    frames = [Evidence(k, 100.0, 30.0, 1.0, 3.0, True, block) for k, block in enumerate([75, 87, 91, 0])]
    chosen, record = choose(default, frames)
    assert chosen.threshold == "adaptive" and chosen.adaptive_block == record["adaptive_block"] == 87


#: every sequence of evidence up to this many frames is tried (2^13 sequences; all 16 would take minutes)
LONGEST = 12


def test_stopping_early_gives_the_outcome_of_every_frame():
    params = SkeletonParams()
    stopped_early = 0
    for n in range(min(DECISION_FRAMES, LONGEST) + 1):
        for misses in product([False, True], repeat=n):
            full = choose(params, evidence(misses))[1]["chosen"]
            for k in range(n + 1):           # the loop of sss.run.choice.resolve: stop when decided
                if decided(evidence(misses[:k]), n - k):
                    assert choose(params, evidence(misses[:k]))[1]["chosen"] == full, misses
                    stopped_early += k < n
                    break
    assert stopped_early > 100   # it does stop early on clear cases (e.g. 5 frames without a miss of 8)
    assert decided(evidence([False] * 5), 3) and not decided(evidence([False] * 4), 4)
    assert decided(evidence([True] * 4), 4) and not decided(evidence([True] * 3), 5)


def test_a_body_whose_frame_a_strong_gradient_leaves_without_a_core_is_a_miss():
    # a generated larva (ground truth: the body is there, 25 noise sigmas at its faint part) under a
    # 60 % gradient of light: the strict mask's core needs 6 sigmas of the whole frame's spread, which
    # the gradient widens, so it holds nothing; the sensitive mask finds the body, which stands out
    # from the pixels around it by more than that. The same floor without the body is no evidence.
    from dataclasses import replace

    from sss.segment.choose import frame_evidence
    from sss.synth import variations as v

    rec = replace(v.default_recording("larva", 2), gradient=0.6, empty_start=1)
    empty, with_body = (v.recorded_frame(rec, v.clean_frame(rec, k), k) for k in (0, 1))
    evidence = frame_evidence(with_body, 1, SkeletonParams())
    assert evidence is not None and evidence.misses_body and evidence.strict_length == 0
    assert evidence.reach_beyond == pytest.approx(v.truth(rec)["length"][1], rel=0.15)
    assert frame_evidence(empty, 0, SkeletonParams()) is None


def test_a_static_shape_of_the_scene_is_no_missed_body_and_a_moving_larva_is():
    # under a moving projected grating the strict mask holds no core; the sensitive mask finds the
    # generated larva (ground truth: 23 noise sigmas), which swims off its place over the recording:
    # evidence. The same frame with the other frames of the recording showing the larva in the same
    # place (a static shape: the recording's first frame given again) is the scene's, no evidence.
    from dataclasses import replace

    from sss.segment.choose import SpreadMasks, frame_evidence
    from sss.synth import variations as v

    rec = replace(v.default_recording("larva", 40), background="projected")
    frames = [v.recorded_frame(rec, v.clean_frame(rec, k), k) for k in (0, 20, 39)]
    params = SkeletonParams()
    moving = frame_evidence(frames[0], 0, params, spread=SpreadMasks(zip((0, 20, 39), frames), params))
    assert moving is not None and moving.misses_body and moving.strict_length == 0
    assert moving.reach_beyond == pytest.approx(v.truth(rec)["length"][0], rel=0.15)
    assert frame_evidence(frames[0], 0, params, spread=SpreadMasks([(20, frames[0]), (39, frames[0])], params)) is None
