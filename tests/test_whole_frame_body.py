"""The body found on the whole frame with no point to start from (the automatic start, the survey, the
threshold's decision): the largest component of the foreground that stands out from the background around
it and lies wholly in the frame, not a larger line of the scene that runs off the frame (the head-fixed
larva's agarose edge) nor a larger faint blob (the edge of a band of light in an adaptive mask); and a
curve of the fewest points allowed."""
from __future__ import annotations

import cv2
import numpy as np

from sss.params import SkeletonParams
from sss.run import skeletonize_video
from sss.segment.segmenter import Segmenter

SHAPE = (200, 300)
FLOOR, NOISE = 200.0, 3.0
#: the body: a capsule from (BODY_FROM) to (BODY_TO) of half-width RADIUS, 80 grey levels dark
BODY_FROM, BODY_TO, RADIUS = (100.0, 140.0), (170.0, 140.0), 4


def frame_with_a_line(seed: int) -> np.ndarray:
    """The floor, a dark line 3 px thick from the frame's left edge at y = 60 (more pixels than the
    body), and the body wholly in view below it."""
    image = np.full(SHAPE, FLOOR, np.float32)
    cv2.line(image, (0, 60), (250, 60), FLOOR - 45, 3)
    cv2.line(image, tuple(int(v) for v in BODY_FROM), tuple(int(v) for v in BODY_TO), FLOOR - 80, 2 * RADIUS + 1)
    noise = np.random.default_rng(seed).normal(0, NOISE, SHAPE)
    return np.clip(image + noise, 0, 255).astype(np.uint8)


def test_the_automatic_start_takes_the_body_wholly_in_view_not_a_larger_line_that_runs_off_the_frame(tmp_path):
    frames = tmp_path / "frames"
    frames.mkdir()
    for k in range(6):
        cv2.imwrite(str(frames / f"{k:03d}.png"), frame_with_a_line(k))
    params = SkeletonParams(threshold="hysteresis", polarity="dark")
    data = np.load(skeletonize_video(frames, tmp_path / "out", params, progress=False, preview=False))
    assert data["ok"].all()
    ends = data["points"][:, 0, [0, -1]]  # [frames, 2 ends, (x, y)]
    truth = np.array([BODY_FROM, BODY_TO])
    # each curve's ends are the capsule's: within its round cap (RADIUS) and a pixel, either order
    off = np.minimum(np.hypot(*(ends - truth).transpose(2, 0, 1)).max(1),
                     np.hypot(*(ends - truth[::-1]).transpose(2, 0, 1)).max(1))
    assert off.max() <= RADIUS + 1.5


def test_a_larger_part_of_the_foreground_that_does_not_stand_out_is_passed_over():
    rng = np.random.default_rng(0)
    image = np.clip(FLOOR + rng.normal(0, NOISE, SHAPE), 0, 255).astype(np.uint8)
    foreground = np.zeros(SHAPE, np.uint8)
    foreground[20:80, 30:130] = 255  # 6,000 px of floor that a threshold took (no contrast at all)
    body = np.zeros(SHAPE, np.uint8)
    cv2.line(body, (100, 140), (170, 140), 255, 2 * RADIUS + 1)
    image[body > 0] -= 80
    foreground |= body
    segmenter = Segmenter(SkeletonParams(threshold="hysteresis", polarity="dark"))
    seg = segmenter._standing_out(foreground, None, 20, (0, 0), SHAPE, image, "dark", None)
    x0, y0, x1, y1 = seg.box
    assert not seg.low_contrast and x0 <= 100 - RADIUS and x1 >= 170 + RADIUS and y0 >= 140 - RADIUS - 4
    # with nothing else in the frame, the part that does not stand out is what there is (flagged)
    alone = segmenter._standing_out(foreground & ~body, None, 20, (0, 0), SHAPE, image, "dark", None)
    assert alone.low_contrast and alone.area == 6000


def test_a_curve_of_two_points_is_the_body_s_two_ends(tmp_path):
    # n_points = 2 (the least allowed): each frame's curve is its two ends (a head-fixed check took
    # the "basal third" of the curve, none of two points, and stopped the run)
    frames = tmp_path / "frames"
    frames.mkdir()
    for k in range(4):
        image = np.full(SHAPE, FLOOR, np.float32)
        cv2.line(image, (100, 140 + k), (170, 140 + k), FLOOR - 80, 2 * RADIUS + 1)
        noise = np.random.default_rng(k).normal(0, NOISE, SHAPE)
        cv2.imwrite(str(frames / f"{k:03d}.png"), np.clip(image + noise, 0, 255).astype(np.uint8))
    params = SkeletonParams(n_points=2)
    data = np.load(skeletonize_video(frames, tmp_path / "out", params, progress=False, preview=False))
    assert data["ok"].all() and data["points"].shape[-2] == 2
    for k, ends in enumerate(data["points"][:, 0]):
        truth = np.array([[100.0, 140 + k], [170.0, 140 + k]])
        off = min(np.hypot(*(ends - truth).T).max(), np.hypot(*(ends - truth[::-1]).T).max())
        assert off <= RADIUS + 1.5


def test_a_body_that_enters_from_the_frame_s_edge_stays_the_body_beside_a_speck_wholly_in_view():
    rng = np.random.default_rng(1)
    image = np.clip(FLOOR + rng.normal(0, NOISE, SHAPE), 0, 255).astype(np.uint8)
    foreground = np.zeros(SHAPE, np.uint8)
    cv2.line(foreground, (0, 100), (120, 110), 255, 11)  # an arm from the left edge, about 1,400 px
    cv2.circle(foreground, (220, 60), 5, 255, -1)  # a dark speck, 80 px, wholly in view
    image[foreground > 0] -= 80
    seg = Segmenter(SkeletonParams(threshold="hysteresis", polarity="dark"))._standing_out(
        foreground, None, 20, (0, 0), SHAPE, image, "dark", None)
    assert seg.touches_border and seg.box[0] == 0 and seg.area > 1000
