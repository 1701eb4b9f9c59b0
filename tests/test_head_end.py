"""A fish's head end is on the midline between its eyes, not on the rim of one eye, and it holds still.

The synthetic larva: a tapered trunk whose head cap reaches x = 65 on the axis y = 100, and two eye
discs (radius 6 px) beside the axis at y = 92 and y = 108 that reach 3 px further forward (x = 56):
the thick end splits into two lobes with a notch between them. The head end must be the notch on the
axis, (65, 100), on every frame, while the body behind it swims.
"""
import cv2
import numpy as np
import pytest

from sss.params import SkeletonParams
from sss.synth.render import body_coverage, compose_frame
from sss.synth.shapes import STYLE
from sss.fields import distance_field
from sss.track import Tracker
from sss.track.curves import end_between_eyes, end_on_axis

SHAPE = (200, 300)
NOTCH = np.array([65.0, 100.0])
EYES = [np.array([[62.0, y], [63.0, y]]) for y in (92.0, 108.0)]


def larva(phase, rng):
    s = np.linspace(0, 1, 300)
    trunk = np.column_stack([70 + 160 * s, 100 + 12 * np.sin(1.5 * np.pi * s + phase) * s])
    cover = body_coverage([trunk] + EYES, [5.0 - 4.0 * s, np.full(2, 6.0), np.full(2, 6.0)], SHAPE)
    return compose_frame(cover, STYLE, rng)


@pytest.mark.parametrize("threshold", ["auto", "hysteresis", "otsu"])
def test_head_end_sits_between_the_eyes_on_every_frame(threshold):
    rng = np.random.default_rng(0)
    tracker = Tracker(SkeletonParams(threshold=threshold))
    heads = []
    for k in range(12):
        result = tracker(larva(0.25 * k, rng), k)
        assert result.ok.all(), (k, result.reasons)
        heads.append(result.points[0, 0])
    heads = np.array(heads)
    assert np.hypot(*(heads - NOTCH).T).max() < 1.5, heads


def flat_fronted_head(eye_darkness: float):
    """A larva's head as the dish's larvae show it (box coordinates): a trunk along y = 40 from
    x = 30 (4 px half-width) and two eye discs (radius 6) at (24, 32) and (24, 48) whose fronts are
    level with the trunk's cap (x = 18 and 26: a flat front, no notch), the eyes ``eye_darkness``
    grey levels darker than the body. Returns (D, body image with the body bright, the midline's
    front (x, y))."""
    yy, xx = np.mgrid[0:80, 0:140].astype(float)
    trunk = (xx >= 26) & (xx <= 130) & (np.abs(yy - 40) <= 4) | (np.hypot(xx - 26, yy - 40) <= 4)
    eyes = (np.hypot(xx - 24, yy - 32) <= 6) | (np.hypot(xx - 24, yy - 48) <= 6)
    head = (xx >= 18) & (xx <= 30) & (np.abs(yy - 40) <= 8)  # the head between and around the eyes
    mask = trunk | eyes | head
    body = np.where(mask, 120.0, 20.0) + np.where(eyes, eye_darkness, 0.0)
    return distance_field(mask), body, np.array([18.0, 40.0])


def path_to_an_eye_rim():
    """A backtracked path from the far rim of the upper eye (x = 19, y = 27) along the head's front
    to the midline, then back along the trunk (x, y; from the end)."""
    rim = np.linspace([19.0, 27.0], [22.0, 38.0], 12)
    trunk = np.linspace([22.0, 40.0], [120.0, 40.0], 200)
    return np.vstack((rim, trunk))


def test_a_head_end_on_an_eye_rim_moves_to_the_snout_between_the_eyes():
    D, body, front = flat_fronted_head(eye_darkness=100.0)
    path = path_to_an_eye_rim()
    assert end_on_axis(path, D)[0].tolist() == path[0].tolist()  # no notch ahead: the notch rule cannot help
    moved = end_between_eyes(path, D, 255 - body, "dark")
    assert np.hypot(*(moved[0] - front)) <= 1.5, moved[0]
    assert np.allclose(moved[-1], path[-1])  # the trunk is kept


def test_two_dark_blobs_along_the_head_are_no_pair_of_eyes():
    # a small larva's eye and its trunk's dark core behind it: two blobs of its most contrasted
    # pixels (4 px discs at (24, 35) and (36, 41)) one behind the other along the head; their bisector
    # runs across the body, and the "snout" on it was the body's side (26, 46). Eyes lie side by side
    # across the head: the end is left alone
    yy, xx = np.mgrid[0:80, 0:140].astype(float)
    blobs = (np.hypot(xx - 24, yy - 35) <= 4) | (np.hypot(xx - 36, yy - 41) <= 4)
    mask = (xx >= 26) & (xx <= 130) & (np.abs(yy - 40) <= 6) | (np.hypot(xx - 26, yy - 40) <= 6) | blobs
    body = np.where(mask, 120.0, 20.0) + np.where(blobs, 100.0, 0.0)
    path = np.vstack((np.linspace([21.0, 35.0], [26.0, 40.0], 8)[:-1], np.linspace([26.0, 40.0], [120.0, 40.0], 190)))
    assert end_between_eyes(path, distance_field(mask), 255 - body, "dark") is path


def test_without_dark_eyes_the_head_end_is_left_alone():
    # a head whose most contrasted pixels are not two blobs darker than the rest (a worm, a trout)
    D, body, _ = flat_fronted_head(eye_darkness=0.0)
    body = body + np.random.default_rng(1).normal(0, 3, body.shape)
    path = path_to_an_eye_rim()
    assert end_between_eyes(path, D, 255 - body, "dark") is path


def test_no_eyes_are_looked_for_round_a_centre_off_the_box():
    from sss.track.curves import _two_eyes
    D = np.ones((20, 20), np.float32)
    assert _two_eyes(D, np.zeros((20, 20), np.float32), np.array([-50.0, -50.0]), 5.0, 2.0) is None


def capsule_frame(blur: float, rng=None, contrast: float = 100.0):
    """A dark bar of half-width 4 px on the axis y = 40 from x = 30 to x = 90 (its round cap reaches
    x = 26), blurred ``blur`` px, on a floor of 200; the mask held at a twentieth of its contrast (a
    threshold set low for a faint part: it holds the blur's halo)."""
    yy, xx = np.mgrid[0:80, 0:120].astype(float)
    inside = np.hypot(np.clip(xx, 30, 90) - xx, yy - 40) <= 4.0
    frame = 200.0 - contrast * inside
    if blur:
        frame = cv2.GaussianBlur(frame, (0, 0), blur)
    if rng is not None:
        frame = frame + rng.normal(0, 1, frame.shape)
    frame = np.clip(np.round(frame), 0, 255).astype(np.uint8)
    mask = 200.0 - frame >= 0.05 * contrast
    return frame, mask


def path_from_the_left_end(mask):
    row = np.flatnonzero(mask[40])
    return np.column_stack([np.arange(row[0], 60.0), np.full(60 - row[0], 40.0)])


def test_a_blurred_end_is_pulled_back_from_the_halo_onto_its_edge():
    from sss.track.curves import EDGE_SLACK, end_at_edge

    frame, mask = capsule_frame(blur=3.0, rng=np.random.default_rng(1))
    path = path_from_the_left_end(mask)
    assert path[0, 0] < 26.0 - 2.5  # the low threshold's mask reaches well into the halo
    moved = end_at_edge(path, distance_field(mask), frame, "dark")
    # the half-maximum of the blurred cap (a little inside the cap's extreme: blur rounds it) + the slack
    assert 26.0 - 1.5 <= moved[0, 0] <= 26.0 + EDGE_SLACK, moved[0]
    assert np.allclose(moved[1:, 1], 40.0) and np.all(np.diff(moved[:, 0]) > 0)


def test_a_sharp_end_and_a_bright_body_on_its_dark_floor_are_handled_alike():
    from sss.track.curves import end_at_edge

    frame, mask = capsule_frame(blur=0.0)
    path = path_from_the_left_end(mask)
    assert end_at_edge(path, distance_field(mask), frame, "dark") is path  # the mask's end is the edge
    blurred, mask = capsule_frame(blur=3.0)
    path = path_from_the_left_end(mask)
    dark = end_at_edge(path, distance_field(mask), blurred, "dark")
    bright = end_at_edge(path, distance_field(mask), 255 - blurred, "bright")
    assert np.allclose(dark, bright)


def test_an_end_whose_contrast_is_in_the_noise_is_left_alone():
    from sss.track.curves import end_at_edge

    frame, _ = capsule_frame(blur=3.0, rng=np.random.default_rng(2), contrast=3.0)  # 3 grey levels, noise 1
    mask = np.zeros(frame.shape, bool)
    mask[34:47, 18:95] = True  # a mask far larger than the body
    path = path_from_the_left_end(mask)
    assert end_at_edge(path, distance_field(mask), frame, "dark") is path
