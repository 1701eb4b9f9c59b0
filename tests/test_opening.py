"""An opening without the body changes nothing after it (issue 27): frames of the empty floor, a blurred
or a dark opening before a swimming body give, on every frame after them, the curves of the run that
starts at the first frame with a body (to 0.01 px), and those curves lie on the generator's centreline.

The state a run learns (the segmentation's choice, the polarity, the search window, the start) comes
from frames that hold the body: the run surveys the recording's body (:mod:`sss.run.survey`) and the
automatic start waits for a body of its size (``not_the_body``).
"""
from __future__ import annotations

import cv2
import numpy as np
import pytest

from sss.params import SkeletonParams
from sss.run import skeletonize_video
from sss.synth.render import Style, body_coverage, compose_frame
from sss.synth.shapes import curve_errors

SHAPE = (160, 240)
STYLE = Style(background=200.0, body=60.0, gradient=0.1, texture=6.0, noise_sigma=3.0, blur_sigma=0.8)
OPENING, BODY_FRAMES = 6, 24
SPECK = ((200.0, 120.0), 3.5)  # a dark speck of the floor (x, y, radius px): in every frame


def centreline(k: int) -> np.ndarray:
    """[300, 2] (x, y) of a 110 px body swimming to the right with a travelling wave, frame ``k``."""
    s = np.linspace(0.0, 1.0, 300)
    x = 50 + 2.0 * k + 110 * s
    y = 80 + 10 * s * np.sin(2 * np.pi * (1.2 * s - 0.08 * k))
    return np.column_stack((x, y))


def radius(n: int = 300) -> np.ndarray:
    """Half-width px along the body, head first: 6 px at the head tapering to 1.5 px."""
    return 6.0 - 4.5 * np.linspace(0.0, 1.0, n)


def frame(k: int, rng, body: bool = True) -> np.ndarray:
    tubes, radii = [np.array([SPECK[0], SPECK[0]])], [np.full(2, SPECK[1])]
    if body:
        tubes.append(centreline(k))
        radii.append(radius())
    return compose_frame(body_coverage(tubes, radii, SHAPE), STYLE, rng)


def opening_frames(kind: str, rng) -> list[np.ndarray]:
    """OPENING frames without a usable body: the empty floor, the body heavily blurred, or dark."""
    if kind == "empty":
        return [frame(0, rng, body=False) for _ in range(OPENING)]
    if kind == "blurred":
        return [cv2.GaussianBlur(frame(0, rng), (0, 0), 12.0) for _ in range(OPENING)]
    return [(frame(0, rng, body=False) * 0.08).astype(np.uint8) for _ in range(OPENING)]  # the lamp off


def write_folder(folder, frames) -> None:
    folder.mkdir(parents=True)
    for k, f in enumerate(frames):
        cv2.imwrite(str(folder / f"{k:03d}.png"), f)


@pytest.mark.parametrize("kind", ["empty", "blurred", "dark"])
def test_an_opening_without_the_body_changes_nothing_after_it(tmp_path, kind):
    rng = np.random.default_rng(3)
    frames = opening_frames(kind, rng) + [frame(k, rng) for k in range(BODY_FRAMES)]
    write_folder(tmp_path / "clip", frames)
    whole = np.load(skeletonize_video(tmp_path / "clip", tmp_path / "whole", SkeletonParams(), progress=False,
                                      preview=False))
    cut = np.load(skeletonize_video(tmp_path / "clip", tmp_path / "cut", SkeletonParams(frames=(OPENING, None)),
                                    progress=False, preview=False))
    assert not whole["ok"][:OPENING].any()  # nothing on the opening is reported ok
    after = whole["points"][OPENING:]
    assert np.array_equal(whole["ok"][OPENING:], cut["ok"])
    assert np.nanmax(np.abs(after - cut["points"])) <= 0.01
    # and the curves are the body's: whole, on its centreline
    assert cut["ok"].mean() >= 0.95
    for k in np.flatnonzero(cut["ok"][:, 0]):
        errors = curve_errors(cut["points"][k, 0], centreline(k), radius(), exclude_start=radius()[0] + 1)  # the head cap
        assert errors.mean() <= 0.6 and errors.max() <= 2.5, (k, errors.mean(), errors.max())
