"""Where a body may be and what colours mean: include / exclude regions, HSV colour ranges, an
overlay's colour inpainted away, morphological opening and closing."""
from __future__ import annotations

import cv2
import numpy as np


def region_mask(shape, include=None, exclude=None) -> np.ndarray | None:
    """Bool [H, W]: the pixels that may be body, or None when no region is given.

    ``include`` and ``exclude`` are lists of regions in pixels: a rectangle [x, y, w, h] or a polygon
    [[x, y], [x, y], [x, y], ...]. With ``include`` only pixels inside an include region may be body;
    pixels inside an exclude region never are (burned-in text, a dish rim, a cylinder in the flow).
    """
    if not include and not exclude:
        return None
    allowed = np.zeros(shape, np.uint8) if include else np.ones(shape, np.uint8)
    for regions, value in ((include or [], 1), (exclude or [], 0)):
        for region in regions:
            cv2.fillPoly(allowed, [_polygon(region)], value)
    return allowed.view(bool)


def _polygon(region) -> np.ndarray:
    """int32 [n, 2] vertices (x, y) of a rectangle [x, y, w, h] or a polygon [[x, y], ...]."""
    region = np.asarray(region, float)
    if region.ndim == 1:  # a rectangle: pixel centres x .. x + w - 1
        x, y, w, h = region
        region = np.array([[x, y], [x + w - 1, y], [x + w - 1, y + h - 1], [x, y + h - 1]])
    return np.round(region).astype(np.int32)


def hsv_mask(bgr: np.ndarray, lower, upper) -> np.ndarray:
    """uint8 0/255 [H, W]: the pixels whose HSV colour (OpenCV: H 0-179, S and V 0-255) lies in
    [lower, upper]. A hue range that wraps round red is given with lower H > upper H."""
    hsv = cv2.cvtColor(bgr, cv2.COLOR_BGR2HSV)
    lower, upper = np.asarray(lower, np.uint8), np.asarray(upper, np.uint8)
    if lower[0] <= upper[0]:
        return cv2.inRange(hsv, lower, upper)
    low_hue = cv2.inRange(hsv, lower, np.array([179, upper[1], upper[2]], np.uint8))
    high_hue = cv2.inRange(hsv, np.array([0, lower[1], lower[2]], np.uint8), upper)
    return cv2.bitwise_or(low_hue, high_hue)


def remove_colour(bgr: np.ndarray, lower, upper, radius: int = 3) -> np.ndarray:
    """``bgr`` with the pixels in the HSV range [lower, upper] (e.g. a line drawn over the body)
    replaced by inpainting from their surroundings (OpenCV's Telea method)."""
    drawn = hsv_mask(bgr, lower, upper)
    if not drawn.any():
        return bgr
    drawn = cv2.dilate(drawn, np.ones((3, 3), np.uint8))  # the drawn line's anti-aliased rim
    return cv2.inpaint(bgr, drawn, radius, cv2.INPAINT_TELEA)


def morphology(fg: np.ndarray, opening: int = 0, closing: int = 0) -> np.ndarray:
    """uint8 0/255 ``fg`` opened (removes parts thinner than ``opening`` px, e.g. fins) and then
    closed (bridges gaps narrower than ``closing`` px) with elliptical kernels."""
    for size, op in ((opening, cv2.MORPH_OPEN), (closing, cv2.MORPH_CLOSE)):
        if size and size > 1:
            fg = cv2.morphologyEx(fg, op, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (size, size)))
    return fg
