"""A real recording seen another way gives the same skeletons (:mod:`sss.synth.transformed`): the free
larva's first frames rotated by a quarter turn, inverted in grey level, or with a border round them,
run with no options, against the original frames' run mapped through the transform (the known answer:
the geometry of the transform). How the body is found must not depend on the frame's orientation,
the body's polarity, the scene's border or the body's size in pixels (twice as large). The full
table, with the sizes that still fail, is benchmarks/bench_metamorphic.py.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sss.io.video import open_frames
from sss.params import SkeletonParams
from sss.run import skeletonize_video
from sss.synth.transformed import TRANSFORMS, compare, write_transformed

REAL = Path(__file__).resolve().parents[2] / "shared" / "realdata"
LARVA = REAL / "zebrafish_larva"
FRAMES = 30

pytestmark = pytest.mark.skipif(not LARVA.exists(), reason="../shared/realdata is not beside the checkout")


def _run(frames, name: str, tmp: Path) -> dict:
    folder = write_transformed(frames, TRANSFORMS[name], tmp / name)
    with np.load(skeletonize_video(folder, tmp / f"{name}_run", SkeletonParams(), progress=False,
                                   preview=False, workers=1)) as npz:
        return {"points": npz["points"], "ok": npz["ok"]}


@pytest.fixture(scope="module")
def larva(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("metamorphic")
    frames = [frame for _, frame in open_frames(LARVA, frames=(0, FRAMES))]
    return frames, tmp, _run(frames, "original", tmp)


@pytest.mark.parametrize("name", ["rotated", "inverted", "padded"])
def test_the_larva_seen_another_way_gives_the_same_curves(larva, name):
    frames, tmp, original = larva
    assert original["ok"].mean() >= 0.9  # (the original run itself is right: tests/test_real_references.py)
    seen = compare(original, _run(frames, name, tmp), TRANSFORMS[name], frames[0].shape, far=1.0)
    assert seen["far"] == []  # every frame ok in both: the same curve, within a pixel
    assert seen["median"] < 0.2
    assert len(seen["only_here"]) + len(seen["only_original"]) <= 1


def test_the_larva_at_twice_its_size_is_found(larva):
    # at 174 px the sensitive candidate's 51 px window hollowed the head between the eyes, threshold
    # auto chose hysteresis and every frame was flagged faint_extension: the window follows the
    # body's greatest half-width (sss.segment.choose.body_block)
    frames, tmp, original = larva
    seen = compare(original, _run(frames, "double", tmp), TRANSFORMS["double"], frames[0].shape)
    assert seen["ok"] >= 0.9 * seen["ok_original"] and seen["far"] == []
