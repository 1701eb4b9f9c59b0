"""The floor's light (``background: light``, :class:`sss.segment.background.LightBackground`) against a
known lamp: the light recovered, the resting and the moving body both left in the difference."""
from __future__ import annotations

import numpy as np

from sss.segment.background import OFFSET, LightBackground

H, W = 240, 320


def lamp(fall: float = 0.6) -> np.ndarray:
    """float [H, W]: a floor of 200 lit from above the top edge, its light falling by ``fall`` to the
    far corners (quadratically in the distance from the lamp)."""
    y, x = np.mgrid[0:H, 0:W].astype(float)
    far = (x - W / 2) ** 2 + (y + 0.1 * H) ** 2
    return 200.0 * (1.0 - fall * far / far.max())


def frames_with(rng, resting=(80, 180), count: int = 9) -> list[np.ndarray]:
    """``count`` noisy frames of the lamp-lit floor with a dark bar that rests at ``resting`` and
    one that crosses the frame, both 60 grey levels darker than the floor under them."""
    out = []
    for k in range(count):
        image = lamp()
        for x, y in (resting, (30 + 30 * k, 60)):
            image[y - 4:y + 5, x - 25:x + 26] -= 60
        out.append(np.clip(np.round(image + rng.normal(0, 2.0, image.shape)), 0, 255).astype(np.uint8))
    return out


def test_the_light_is_the_lamp_and_not_the_bodies(rng):
    frames = frames_with(rng)
    light = LightBackground(frames).image.astype(float)
    inner = np.s_[30:H - 30, 40:W - 40]  # the spatial median's edge (replicated) left out
    assert np.percentile(np.abs(light - lamp())[inner], 95) <= 4.0  # the light falls by 120 across the frame
    # under the resting bar the floor, not the bar (60 darker): the bar is a sixth of the median's
    # window, which moves the median by a fraction of the light's slope across it
    assert abs(light[180, 80] - lamp()[180, 80]) <= 8.0


def test_the_frame_less_its_light_holds_both_bodies_at_their_contrast(rng):
    frames = frames_with(rng)
    background = LightBackground(frames, offset=OFFSET)
    difference = background(frames[4], "dark").astype(float) - OFFSET
    assert np.median(difference[177:184, 60:100]) >= 50  # the resting bar
    assert np.median(difference[57:64, 130:170]) >= 50  # the moving one (x 125-175 on frame 4)
    floor = np.ones((H, W), bool)
    floor[170:191, 50:111] = floor[50:71, 115:186] = False
    level = np.median(difference[floor])
    assert abs(level) <= 2.0 and np.percentile(np.abs(difference[floor] - level), 99) <= 10.0  # even: noise only
