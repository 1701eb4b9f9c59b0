"""How many animals a recording holds (``animals: auto``): counted on frames spread over it, segmented
as the run segments them, and whether that count is certain enough to track several."""
from __future__ import annotations

import cv2
import numpy as np

from ..segment.body import fill_holes
from ..segment.regions import region_mask
from ..segment.segmenter import Segmenter

#: the count is certain when it is the same on this share of all the frames or more (animals that
#: leave the view lower it on some; a body broken into parts, or static shapes of the background about
#: an animal's size that only some frames' levels join, change it from frame to frame)
CERTAIN = 0.75
#: px: the band inside the include regions' edge that is their rim; a body most of which lies in it
#: follows the edge (the dark outside showing where a found dish is a little larger than its floor)
RIM = 5


def arena_rim(params, shape) -> np.ndarray:
    """bool [H, W]: the band of RIM px inside the edge of ``params``' include regions (none without)."""
    inside = region_mask(shape, params.include, None) if params.include else None
    if inside is None:
        return np.zeros(shape, bool)
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * RIM + 1, 2 * RIM + 1))
    # the frame's edge is an edge of the regions too (a region cut by it)
    inner = cv2.erode(inside.view(np.uint8), kernel, borderType=cv2.BORDER_CONSTANT, borderValue=0)
    return inside & ~inner.view(bool)


def count_animals(frames, params, background=None) -> tuple[int, bool, list[int]]:
    """(the number of animals, whether it is certain, the count per frame) on ``frames`` (spread over
    the recording, grey or BGR, segmented as the run segments them: ``params``' threshold and include
    regions, :meth:`sss.segment.segmenter.Segmenter.everywhere`): the most frequent count of the
    frames with a body, certain when it is that of CERTAIN of all the frames (a frame with no body
    counts against it).

    A body cut by the frame's edge is not a whole animal (a grating's stripes, a wall's shading, an
    animal half out of view), and one most of which lies along the edge of the include regions is
    their rim (:func:`arena_rim`). An animal's area is the median of the bodies of a quarter of the
    frames' usual largest or more (the largest may be two animals that touch), bodies under half of it
    are dirt and specks, and each body holds as many animals as its area holds that area, and at least
    one (animals that touch or cross are one body of about their summed area; rounded per body, not
    per frame, so that six animals a little larger than the median are six, not seven)."""
    segmenter = Segmenter(params, background)
    areas, rim = [], None
    for frame in frames:
        fg, (x0, y0) = segmenter.everywhere(*segmenter.grey(frame))
        if rim is None:
            rim = arena_rim(params, frame.shape[:2])[y0:y0 + fg.shape[0], x0:x0 + fg.shape[1]]
        areas.append(whole_bodies(fg, (x0, y0), frame.shape[:2], rim, params.min_area))
    largest = [max(a) for a in areas if a]
    if not largest:
        return 1, False, [0] * len(areas)
    # the frames' largest body is an animal, or two that touch (on most frames where they cross for
    # long): the bodies of a quarter of it or more are animals, pairs and large dirt; their median is
    # the animal most often seen, and bodies under half of it are dirt and specks
    animal = float(np.median([a for frame in areas for a in frame if a >= 0.25 * np.median(largest)]))
    bodies = [[a for a in frame if a >= 0.5 * animal] for frame in areas]
    counts = [sum(max(1, int(round(a / animal))) for a in frame) for frame in bodies]
    seen = [c for c in counts if c > 0]
    values, times = np.unique(seen, return_counts=True)
    return int(values[np.argmax(times)]), bool(times.max() >= CERTAIN * len(counts)), counts


def whole_bodies(fg, corner, shape, rim, min_area: int) -> list[int]:
    """The areas (holes filled) of the components of the foreground ``fg`` (its pixel (0, 0) at frame
    pixel ``corner``; the frame of ``shape``) that are whole bodies: ``min_area`` or more, not cut by
    the frame's edge, not lying mostly on the ``rim`` (bool, ``fg``'s size)."""
    x0, y0 = corner
    H, W = shape
    n, labels, stats, _ = cv2.connectedComponentsWithStats(fg, connectivity=8)
    areas = []
    for i, (x, y, w, h, area) in enumerate(stats[1:], 1):
        if area < min_area or x + x0 == 0 or y + y0 == 0 or x + x0 + w == W or y + y0 + h == H:
            continue
        part = labels[y:y + h, x:x + w] == i
        if 2 * np.count_nonzero(part & rim[y:y + h, x:x + w]) <= np.count_nonzero(part):
            areas.append(int(fill_holes(part).sum()))
    return areas
