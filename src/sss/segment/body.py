"""From a foreground to the body mask Omega_t: the component that holds the seed (else the largest),
4-connected for the fast-marching stencil, holes filled, self-contact told from texture."""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np


@dataclass
class Segmentation:
    """The body mask of one frame.

    Attributes
    ----------
    mask : bool [h, w], the body inside ``box``.
    box : (x0, y0, x1, y1), the bounding box of the body plus a margin, in frame pixels (x1, y1 exclusive).
    area : number of body pixels (after hole filling).
    largest_hole : pixels of the largest hole that hole filling closed.
    self_contact : that hole is larger than ``hole_fraction`` of the area and than four times the
        squared half-width of the body before filling: the body touches itself (a coiled worm),
        rather than showing a little internal texture.
    touches_border : the body reaches the edge of the frame.
    low_contrast : the body's grey level hardly differs from the background around it (set by the
        tracker; a noise blob or a blank frame, not a body).
    contrast : how much it differs, in robust standard deviations of the background's noise around
        it (NaN where it is not judged: external masks, colour ranges, background models).
    partial : the frame itself shows a body much larger than the mask (set by the tracker for
        background models, whose image may hold part of the body: :func:`part_of_a_larger_body`).
    holes : bool [h, w], the pixels hole filling added (None where it added none): the floor seen
        through a loop of a body touching itself (:mod:`sss.track.self_contact`).
    """

    mask: np.ndarray
    box: tuple[int, int, int, int]
    area: int
    largest_hole: int
    touches_border: bool
    self_contact: bool = False
    low_contrast: bool = False
    partial: bool = False
    contrast: float = float("nan")
    holes: np.ndarray | None = None


def body_mask(fg: np.ndarray, seed_xy=None, margin: int = 3, min_area: int = 20,
              origin=(0, 0), frame_shape=None, hole_fraction: float = 0.02) -> Segmentation | None:
    """The connected component of ``fg`` that holds ``seed_xy`` (else the largest), holes filled.

    ``fg`` may be a window of the frame whose top-left corner is ``origin`` (x, y) in a frame of
    ``frame_shape`` (H, W); ``seed_xy`` and the returned box are in frame coordinates.
    Returns None when no component of at least ``min_area`` pixels exists (an empty mask).
    Components smaller than ``min_area`` (specks) are never chosen.
    """
    ox, oy = origin
    H, W = frame_shape or fg.shape
    # 8-connected components, then 4-connected parts (the fast-marching stencil cannot cross a
    # diagonal-only link; see _four_connected)
    found = _seed_component(fg, seed_xy, origin, min_area) or _labelled_component(fg, seed_xy, origin, min_area)
    if found is None:
        return None
    x, y, w, h, inside = found  # the component's box (frame px) and its pixels in that box
    touches = x == 0 or y == 0 or x + w == W or y + h == H
    x0, y0 = max(x - margin, 0), max(y - margin, 0)
    x1, y1 = min(x + w + margin, W), min(y + h + margin, H)
    component = np.zeros((y1 - y0, x1 - x0), bool)
    component[y - y0:y - y0 + h, x - x0:x - x0 + w] = inside
    seed_in_box = None if seed_xy is None else (seed_xy[0] - x0, seed_xy[1] - y0)
    component = _four_connected(component, seed_in_box)
    filled = fill_holes(component)
    area = int(np.count_nonzero(filled))
    holes = filled & ~component
    hole = _largest_hole(holes)
    contact = False
    if hole > hole_fraction * area:
        half_width = cv2.distanceTransform(component.view(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE).max()
        contact = hole > 4 * float(half_width) ** 2
    return Segmentation(filled, (x0, y0, x1, y1), area, hole, bool(touches), contact,
                        holes=holes if hole else None)


def _seed_component(fg, seed_xy, origin, min_area):
    """The 8-connected component of ``fg`` under the seed, by a flood fill from it (its own pixels
    visited, not the window's): (x, y, w, h, bool pixels in that box), or None when the seed is not
    on the foreground or its component is a speck (then :func:`_labelled_component` decides)."""
    if seed_xy is None:
        return None
    ox, oy = origin
    x, y = int(round(seed_xy[0] - ox)), int(round(seed_xy[1] - oy))  # as _label_near rounds
    if not (0 <= x < fg.shape[1] and 0 <= y < fg.shape[0]) or not fg[y, x]:
        return None
    filled = np.zeros((fg.shape[0] + 2, fg.shape[1] + 2), np.uint8)
    area, _, _, (bx, by, bw, bh) = cv2.floodFill(fg, filled, (x, y), 255, 0, 0,
                                                 8 | cv2.FLOODFILL_MASK_ONLY | (1 << 8))
    if area < min_area:
        return None
    return bx + ox, by + oy, bw, bh, filled[1 + by:1 + by + bh, 1 + bx:1 + bx + bw].view(bool)


def _labelled_component(fg, seed_xy, origin, min_area):
    """:func:`_seed_component` by labelling every component: the one near the seed, else the largest."""
    ox, oy = origin
    # only the box of the foreground's pixels is labelled: the same components, in the same (raster)
    # order, at a fraction of the cost when the foreground is a small part of the window
    # (grown by the seed's search radius, so that a seed next to the foreground finds it as before,
    # from an even corner, so that the seed's coordinates round as before, half to even)
    bx, by, bw, bh = cv2.boundingRect(fg)
    if bw == 0:
        return None
    cx0, cy0 = max(bx - 4, 0) & ~1, max(by - 4, 0) & ~1
    cx1, cy1 = min(bx + bw + 4, fg.shape[1]), min(by + bh + 4, fg.shape[0])
    if cx1 - cx0 < fg.shape[1] or cy1 - cy0 < fg.shape[0]:
        fg, ox, oy = fg[cy0:cy1, cx0:cx1], ox + cx0, oy + cy0
    n, labels, stats, _ = cv2.connectedComponentsWithStats(fg, connectivity=8)
    if n <= 1:
        return None
    areas = stats[1:, cv2.CC_STAT_AREA]
    label = 0
    if seed_xy is not None:
        label = _label_near(labels, (seed_xy[0] - ox, seed_xy[1] - oy), radius=3)
        if label and stats[label, cv2.CC_STAT_AREA] < min_area:
            label = 0
    if not label:
        label = 1 + int(np.argmax(areas))
        if areas[label - 1] < min_area:
            return None
    x, y, w, h = (int(v) for v in stats[label, :4])
    return x + ox, y + oy, w, h, labels[y:y + h, x:x + w] == label


def _four_connected(component: np.ndarray, seed_xy=None) -> np.ndarray:
    """The 4-connected body of an 8-connected ``component`` (bool).

    Its 4-connected part that holds ``seed_xy`` (else the largest), when that part is at least two
    thirds of it: specks touching the body only at a corner are left out, as before. Else the body is
    thin enough to be split by its own diagonal steps (a body one pixel wide), and the whole
    component is bridged at every diagonal-only link instead.
    """
    if bridge_diagonals(component) is component:  # no diagonal-only link: 4-connected already
        return component
    n, labels, stats, _ = cv2.connectedComponentsWithStats(component.view(np.uint8), connectivity=4)
    if n <= 2:
        return component
    label = _label_near(labels, seed_xy, radius=3) if seed_xy is not None else 0
    label = label or 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    if stats[label, cv2.CC_STAT_AREA] >= 2 / 3 * stats[1:, cv2.CC_STAT_AREA].sum():
        return labels == label
    return bridge_diagonals(component)


def bridge_diagonals(mask: np.ndarray) -> np.ndarray:
    """Bool ``mask`` with a pixel added at each diagonal-only link, so that 8-connected parts are
    4-connected (the pixel above the lower one of the pair)."""
    a, b, c, d = mask[:-1, :-1], mask[:-1, 1:], mask[1:, :-1], mask[1:, 1:]  # top-left, top-right, ...
    falling = a & d & ~b & ~c   # a diagonal step down to the right
    rising = b & c & ~a & ~d    # down to the left
    if not (falling.any() or rising.any()):
        return mask
    out = mask.copy()
    out[:-1, 1:] |= falling     # fill the top-right pixel of the 2x2 block
    out[:-1, :-1] |= rising     # fill the top-left pixel
    return out


def _largest_hole(holes: np.ndarray) -> int:
    if not holes.any():
        return 0
    _, _, stats, _ = cv2.connectedComponentsWithStats(holes.view(np.uint8), connectivity=4)
    return int(stats[1:, cv2.CC_STAT_AREA].max())


def _label_near(labels: np.ndarray, xy, radius: int) -> int:
    """Label under the point, else the most common non-zero label within ``radius`` pixels."""
    x, y = int(round(xy[0])), int(round(xy[1]))
    H, W = labels.shape
    if not (0 <= x < W and 0 <= y < H):
        return 0
    if labels[y, x]:
        return int(labels[y, x])
    window = labels[max(y - radius, 0):y + radius + 1, max(x - radius, 0):x + radius + 1]
    found = window[window > 0]
    return int(np.bincount(found).argmax()) if found.size else 0


def fill_holes(mask: np.ndarray) -> np.ndarray:
    """Fill the holes of a bool mask: background not connected to the border becomes body."""
    padded = np.zeros((mask.shape[0] + 2, mask.shape[1] + 2), np.uint8)
    padded[1:-1, 1:-1] = mask
    flood = padded.copy()
    cv2.floodFill(flood, None, (0, 0), 1)
    return (padded[1:-1, 1:-1] > 0) | (flood[1:-1, 1:-1] == 0)
