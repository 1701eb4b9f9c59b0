"""What a new user gets: every shared recording, and every tenth frame of each as a single image,
skeletonized with no options at all. None may stop with an error about the body in one frame (a
partial or empty early frame, a speck, a body shorter than the search radius): such frames are flagged
with a reason and the run goes on.

Long recordings are cut to their first MAX_FRAMES frames (the run is the same code on every frame);
the recordings are read from ../shared/realdata, never copied here.
"""
from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pytest

from sss.io.video import open_frames
from sss.params import SkeletonParams
from sss.run import skeletonize_video
from sss.track.flags import REASONS

REAL = Path(__file__).resolve().parents[2] / "shared" / "realdata"
RECORDINGS = ["tierpsy/test.avi", "wormtracer/WT_grayscale.avi", "trackter/trout.avi", "trackter/sunfish_pect.avi",
              "zebrafish_larva", "zebrafish_dish", "inoue/dead_trout.gif", "inoue/hydra.gif"]
MAX_FRAMES = 200
EVERY = 10

pytestmark = pytest.mark.skipif(not REAL.exists(), reason="../shared/realdata is not beside the checkout")


def frames_csv(outdir: Path) -> pd.DataFrame:
    return pd.read_csv(outdir / "frames.csv", keep_default_na=False)


def assert_every_frame_has_a_row_and_known_reasons(outdir: Path, n_frames: int):
    table = frames_csv(outdir)
    assert sorted(set(table.frame)) == list(range(n_frames))
    reasons = {r for cell in table.reason for r in cell.split(";") if r}
    assert reasons <= set(REASONS), reasons - set(REASONS)


@pytest.mark.parametrize("recording", RECORDINGS)
def test_recording_runs_with_the_defaults(recording, tmp_path):
    source = REAL / recording
    n = min(len(open_frames(source)), MAX_FRAMES)
    skeletonize_video(source, tmp_path, SkeletonParams(frames=(0, n)), progress=False, preview=False)
    assert_every_frame_has_a_row_and_known_reasons(tmp_path, n)


@pytest.mark.parametrize("recording", RECORDINGS)
def test_every_tenth_frame_as_a_single_image_runs_with_the_defaults(recording, tmp_path):
    source = REAL / recording
    frames = open_frames(source, frames=(0, MAX_FRAMES), channel="bgr")
    for index, frame in frames:
        if index % EVERY:
            continue
        image = tmp_path / f"{index:04d}.png"
        cv2.imwrite(str(image), frame)
        out = tmp_path / f"out{index}"
        data = np.load(skeletonize_video(image, out, progress=False, preview=False))
        assert data["points"].shape[0] == 1
        assert_every_frame_has_a_row_and_known_reasons(out, 1)
