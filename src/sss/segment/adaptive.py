"""The adaptive threshold: a pixel is body where it stands out from its neighbourhood's mean by the
frame's own local-contrast noise (uneven light, a faint tail on a grainy floor)."""
from __future__ import annotations

import cv2
import numpy as np

from .levels import body_bright, robust_stats


def adaptive_foreground(gray: np.ndarray, polarity: str, noise_sigmas: float = 3.0, block: int = 51,
                        where: np.ndarray | None = None) -> np.ndarray:
    """Local threshold (uint8 0/255): a pixel is body when it stands out from the Gaussian mean of its
    ``block`` x ``block`` neighbourhood by ``noise_sigmas`` robust standard deviations of the frame's
    local contrast (so the offset follows the noise, not a hand-set grey level), measured at the
    pixels of bool ``where`` (None: all; the include regions: the grey fill outside has no noise)."""
    body = body_bright(gray, polarity).astype(np.float32)
    block = max(3, block | 1)
    contrast = body - cv2.GaussianBlur(body, (block, block), 0)
    level, spread = robust_stats(contrast, where)
    return (contrast > level + noise_sigmas * spread).astype(np.uint8) * 255
