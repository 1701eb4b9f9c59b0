"""The preview image: one frame with the mask outline, the basal point, the tips and the curves."""
from __future__ import annotations

import cv2
import numpy as np

from .palette import PALETTE, bgr

#: one colour per arm (BGR): sss.plots.palette.PALETTE, whose first ten are matplotlib's tab10
ARM_COLOURS = [bgr(c) for c in PALETTE]


def draw_skeleton(gray: np.ndarray, result, scale: int = 1) -> np.ndarray:
    """BGR uint8 image of ``gray`` (grey [H, W] or BGR [H, W, 3]) with the skeleton of ``result``
    (a FrameResult) drawn on it."""
    image = cv2.cvtColor(gray, cv2.COLOR_GRAY2BGR) if gray.ndim == 2 else gray.copy()
    if scale > 1:
        image = cv2.resize(image, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)
    shift = 4  # sub-pixel drawing
    k = scale * (1 << shift)

    def pts(xy):
        return np.round((np.asarray(xy) + 0.5) * k - 0.5 * (1 << shift)).astype(np.int32)

    if result.mask is not None:
        contours, _ = cv2.findContours(result.mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        x0, y0 = result.box[:2]
        for c in contours:
            cv2.polylines(image, [pts(c[:, 0] + (x0, y0))], True, (0, 200, 255), 1, cv2.LINE_AA, shift)
    for arm, curve in enumerate(result.points):
        colour = ARM_COLOURS[arm % len(ARM_COLOURS)]
        good = np.isfinite(curve[:, 0])
        if good.any():
            cv2.polylines(image, [pts(curve[good])], False, colour, max(1, scale), cv2.LINE_AA, shift)
        if np.isfinite(result.tips[arm]).all():
            cv2.circle(image, tuple(pts(result.tips[arm])), 3 * k // (1 << shift) * (1 << shift) or k,
                       colour, 1, cv2.LINE_AA, shift)
    if np.isfinite(result.basal).all():
        cv2.drawMarker(image, tuple(np.round(result.basal * scale).astype(int)), (0, 0, 255),
                       cv2.MARKER_CROSS, 8 * scale, 1)
    return image


def save_preview(path, gray: np.ndarray, result) -> None:
    """Write the preview PNG (upscaled for small frames so the curves are visible)."""
    scale = max(1, int(np.ceil(480 / max(gray.shape))))
    cv2.imwrite(str(path), draw_skeleton(gray, result, scale))
