"""Segmentation: from a grayscale frame to the body mask Omega_t.

The paper binarises with one threshold; here the threshold may also come from Otsu's method, the
polarity (dark body on bright background or the reverse) is chosen automatically, and an optional
background model removes uneven illumination. The mask is the connected component that holds the
basal point (else the largest), with holes filled because the method assumes a simply connected body.
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from .errors import InputError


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
    """

    mask: np.ndarray
    box: tuple[int, int, int, int]
    area: int
    largest_hole: int
    touches_border: bool
    self_contact: bool = False


def foreground(gray: np.ndarray, threshold="otsu", polarity="auto", seed_xy=None) -> tuple[np.ndarray, str]:
    """Threshold a frame into foreground (uint8 0/255) and say which polarity was used.

    Parameters
    ----------
    gray : uint8 [H, W].
    threshold : a grey level in [0, 255] (the paper's fixed threshold), "otsu" (two classes of
        similar spread), or "triangle" (a small body on a dominant, uniform background, e.g. a
        masked background at 0 or a body with its own dark and bright parts).
    polarity : "dark" (body darker than background), "bright", or "auto": the class that holds
        ``seed_xy`` when it is given and not on the boundary, else the minority class (bodies are
        smaller than backgrounds).
    seed_xy : optional (x, y) point known to lie on the body.
    """
    if threshold in ("otsu", "triangle"):
        method = cv2.THRESH_OTSU if threshold == "otsu" else cv2.THRESH_TRIANGLE
        level, bright = cv2.threshold(gray, 0, 255, cv2.THRESH_BINARY | method)
    else:
        level, bright = cv2.threshold(gray, float(threshold), 255, cv2.THRESH_BINARY)
    if polarity == "auto":
        polarity = _auto_polarity(bright, seed_xy)
    if polarity == "bright":
        return bright, polarity
    if polarity == "dark":
        return cv2.bitwise_not(bright), polarity
    raise InputError(f"polarity must be auto, dark or bright, got {polarity!r}")


def _auto_polarity(bright: np.ndarray, seed_xy) -> str:
    """The class around ``seed_xy`` when its 3x3 neighbourhood is all one class, else the minority class."""
    if seed_xy is not None:
        x, y = int(round(seed_xy[0])), int(round(seed_xy[1]))
        window = bright[max(y - 1, 0):y + 2, max(x - 1, 0):x + 2]
        if window.size and (window.min() == window.max()):
            return "bright" if window[0, 0] else "dark"
    return "bright" if cv2.countNonZero(bright) < bright.size / 2 else "dark"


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
    # 4-connectivity: the fast-marching stencil cannot cross a diagonal-only link
    n, labels, stats, _ = cv2.connectedComponentsWithStats(fg, connectivity=4)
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
    x, y, w, h = stats[label, :4]
    x, y = x + ox, y + oy
    touches = x == 0 or y == 0 or x + w == W or y + h == H
    x0, y0 = max(x - margin, 0), max(y - margin, 0)
    x1, y1 = min(x + w + margin, W), min(y + h + margin, H)
    window = labels[max(y0 - oy, 0):y1 - oy, max(x0 - ox, 0):x1 - ox] == label
    component = np.zeros((y1 - y0, x1 - x0), bool)
    component[max(oy - y0, 0):max(oy - y0, 0) + window.shape[0],
              max(ox - x0, 0):max(ox - x0, 0) + window.shape[1]] = window
    filled = fill_holes(component)
    area = int(np.count_nonzero(filled))
    hole = _largest_hole(filled & ~component)
    contact = False
    if hole > hole_fraction * area:
        half_width = cv2.distanceTransform(component.view(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE).max()
        contact = hole > 4 * float(half_width) ** 2
    return Segmentation(filled, (x0, y0, x1, y1), area, hole, bool(touches), contact)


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


class MedianBackground:
    """Median background image from frames spread over the video; a frame minus it is the body.

    The difference image is rescaled to [0, 255] so the usual thresholds apply; the body is bright
    in the difference image whatever its polarity in the video.
    """

    def __init__(self, frames: list[np.ndarray]):
        if not frames:
            raise InputError("the median background needs at least one frame")
        self.image = np.median(np.stack(frames), axis=0).astype(np.int16)

    def __call__(self, gray: np.ndarray) -> np.ndarray:
        return np.clip(np.abs(gray.astype(np.int16) - self.image), 0, 255).astype(np.uint8)


class Mog2Background:
    """OpenCV's adaptive Gaussian-mixture background model (MOG2); the body is bright in its output."""

    def __init__(self, history: int = 500):
        self.model = cv2.createBackgroundSubtractorMOG2(history=history, detectShadows=False)

    def __call__(self, gray: np.ndarray) -> np.ndarray:
        return self.model.apply(gray)
