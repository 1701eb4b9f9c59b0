"""A worm's orientation through a turn (issue 29): its ends are alike, so after a restart the end it
crawls towards tells its head (sss.track.orientation). Checked on the motion of a curve moved by hand
and on the generated crawling worm (sss.synth.coiling), scored against the generator's truth."""
from __future__ import annotations

import numpy as np
import pytest

from sss.synth import coiling
from sss.synth.variations import run_sss, score_run
from sss.track.orientation import leading_end


def _arc(shift: float, lateral: float = 0.0) -> np.ndarray:
    """An arc of a circle of radius 50 px, basal end first, slid along itself by ``shift`` px towards
    its basal end and moved ``lateral`` px outwards."""
    s = (np.linspace(0.0, 60.0, 200) - shift) / 50.0
    return np.column_stack([(50.0 + lateral) * np.cos(s), (50.0 + lateral) * np.sin(s)])


@pytest.mark.parametrize("shift, lateral, expected", [(1.0, 0.0, 1), (-1.0, 0.0, -1), (1.0, 0.3, 1),
                                                     (0.2, 2.0, 0), (0.0, 0.0, 0)])
def test_the_leading_end_is_where_the_body_slides_along_itself(shift, lateral, expected):
    assert leading_end(_arc(0.0), _arc(shift, lateral)) == expected


def run_through(turn: str, folder) -> tuple[dict, dict]:
    """(the truth, the defaults' run) of the generated worm crawling through one ``turn``."""
    worm = coiling.through_turns((turn,))
    data, error = run_sss(coiling.write_clip(worm, folder / "clip"), folder / "run")
    assert error == ""
    return coiling.truth(worm), data


@pytest.mark.parametrize("turn", ["omega", "coil"])
def test_after_a_turn_no_ok_frame_is_head_to_tail(tmp_path, turn):
    true, data = run_through(turn, tmp_path)
    scored = score_run(data["points"][:, 0], data["ok"][:, 0], data["frame"].astype(int), true)
    assert len(scored["swap_frames"]) == 0, list(scored["swap_frames"])[:10]
    after = data["frame"] > np.argmax(true["contact"])
    assert data["ok"][after, 0].mean() >= 0.5  # the crawl after the turn is tracked, not all flagged


@pytest.mark.parametrize("turn", ["delta", "coil"])
def test_a_worm_keeps_its_length_so_a_curve_cut_short_in_a_contact_is_flagged(tmp_path, turn):
    # where the body crosses itself the mask's longest path is a lap or a loop short of the worm; its
    # length varies by a fraction of a pixel, not by the 25 % a larva's or a fish's may
    from sss.synth.variations.scoring import frame_score

    true, data = run_through(turn, tmp_path)
    wrong = [int(k) for row, k in enumerate(data["frame"].astype(int))
             if data["ok"][row, 0] and true["contact"][k]
             and frame_score(data["points"][row, 0].astype(float), true["centrelines"][k], true["radius"][k])["wrong"]]
    assert wrong == []
