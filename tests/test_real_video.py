"""Real recordings of C. elegans (../shared/realdata), automatic start, no clicks."""
import zipfile
from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pytest

from sss.params import SkeletonParams
from sss.run import skeletonize_video

REAL = Path(__file__).resolve().parents[2] / "shared" / "realdata"
pytestmark = pytest.mark.skipif(not REAL.exists(), reason="../shared/realdata is not beside the checkout")


def test_tierpsy_worm_with_a_coil(tmp_path):
    npz = skeletonize_video(REAL / "tierpsy" / "test.avi", tmp_path, SkeletonParams(threshold="triangle"),
                            progress=False)
    table = pd.read_csv(tmp_path / "frames.csv")
    ok = table.status == "ok"
    assert ok.mean() >= 0.9
    # the omega turn (the head touches the body, frames 109-111, seen in the video) is flagged
    assert not ok[table.frame.between(109, 111)].any()
    # a worm keeps its length: the ok curves agree with each other
    lengths = table.length_px[ok]
    assert (abs(lengths - lengths.median()) < 0.15 * lengths.median()).mean() > 0.97
    assert np.load(npz)["points"].shape == (563, 1, 1000, 2)


def test_wormtracer_curves_lie_in_the_published_masks(tmp_path):
    """WormTracer ships its own binary masks of the same frames: an independent reference."""
    npz = skeletonize_video(REAL / "wormtracer" / "WT_grayscale.avi", tmp_path, SkeletonParams(frames=(0, 300)),
                            progress=False)
    data = np.load(npz)
    ok = data["ok"][:, 0]
    assert ok.mean() >= 0.85
    archive = zipfile.ZipFile(REAL / "wormtracer" / "WT_binary_image_sequence.zip")
    inside = []
    for k in np.nonzero(ok)[0]:
        mask = cv2.imdecode(np.frombuffer(archive.read(f"WT_binary/WT{data['frame'][k]:04d}.png"), np.uint8), 0)
        p = np.round(data["points"][k, 0]).astype(int)
        inside.append((mask[p[:, 1], p[:, 0]] > 0).mean())
    assert np.mean(inside) > 0.995
