"""Grey thresholds: a fixed level, Otsu, triangle, hysteresis and adaptive, and the body's polarity."""
from __future__ import annotations

import cv2
import numpy as np

from ..errors import InputError
from ..params import METHODS
from .adaptive import adaptive_foreground
from .hysteresis import hysteresis_foreground
from .levels import robust_stats


def foreground(gray: np.ndarray, threshold="otsu", polarity="auto", seed_xy=None, noise_sigmas: float = 3.0,
               block: int = 51, where: np.ndarray | None = None) -> tuple[np.ndarray, str]:
    """Threshold a frame into foreground (uint8 0/255) and say which polarity was used.

    Parameters
    ----------
    gray : uint8 [H, W].
    threshold : a grey level in [0, 255] (the paper's fixed threshold), "otsu" (two classes of
        similar spread), "triangle" (a small body on a dominant, uniform background),
        "hysteresis" (:func:`hysteresis_foreground`: a strict core plus every faint part connected to
        it above the background's noise) or "adaptive" (:func:`adaptive_foreground`: a local
        threshold, for uneven light).
    polarity : "dark" (body darker than background), "bright", or "auto": the class that holds
        ``seed_xy`` when it is given and not on the boundary, else the minority class (bodies are
        smaller than backgrounds).
    seed_xy : optional (x, y) point known to lie on the body.
    noise_sigmas : hysteresis and adaptive: how many robust standard deviations of the background's
        noise a faint body pixel must stand out by (the core needs twice as many).
    block : adaptive: side of the local window, px (odd).
    where : adaptive: bool [H, W], the pixels whose local contrast sets the noise (None: all).
    """
    if polarity not in ("auto", "dark", "bright"):
        raise InputError(f"polarity must be auto, dark or bright, got {polarity!r}")
    if threshold in METHODS:
        method = cv2.THRESH_TRIANGLE if threshold == "triangle" else cv2.THRESH_OTSU
        _, bright = cv2.threshold(gray, 0, 255, cv2.THRESH_BINARY | method)
    else:
        _, bright = cv2.threshold(gray, float(threshold), 255, cv2.THRESH_BINARY)
    if polarity == "auto":
        polarity = auto_polarity(gray, seed_xy, threshold, bright)
    if threshold == "hysteresis":
        return hysteresis_foreground(gray, polarity, noise_sigmas, bright), polarity
    if threshold == "adaptive":
        return adaptive_foreground(gray, polarity, noise_sigmas, block, where), polarity
    return (bright if polarity == "bright" else cv2.bitwise_not(bright)), polarity


def auto_polarity(gray: np.ndarray, seed_xy, threshold="otsu", bright: np.ndarray | None = None) -> str:
    """The body's polarity for ``threshold``: hysteresis and adaptive take the side of the strong
    outliers (a seed point is checked against the body later: a point on the background would make
    the background the body, and its core empty); the others the class under the seed, else the
    minority class (see :func:`_auto_polarity`). ``bright``: Otsu's split of ``gray``, if computed."""
    if bright is None:
        _, bright = cv2.threshold(gray, 0, 255, cv2.THRESH_BINARY | cv2.THRESH_OTSU)
    if threshold in ("hysteresis", "adaptive"):
        return _auto_polarity(bright, None, gray)
    return _auto_polarity(bright, seed_xy)


def _auto_polarity(bright: np.ndarray, seed_xy, gray: np.ndarray | None = None) -> str:
    """The class around ``seed_xy`` when its 3x3 neighbourhood is all one class; else, given the
    frame ``gray``, the side of its grey levels with more pixels far (6 robust standard deviations)
    from the median (a small body on a noisy background, where Otsu splits the noise itself); else
    the minority class."""
    if seed_xy is not None:
        x, y = int(round(seed_xy[0])), int(round(seed_xy[1]))
        window = bright[max(y - 1, 0):y + 2, max(x - 1, 0):x + 2]
        if window.size and (window.min() == window.max()):
            return "bright" if window[0, 0] else "dark"
    if gray is not None:
        level, spread = robust_stats(gray)
        sample = gray[::2, ::2]
        dark = np.count_nonzero(sample < level - 6 * spread)
        light = np.count_nonzero(sample > level + 6 * spread)
        if dark != light:
            return "dark" if dark > light else "bright"
    return "bright" if cv2.countNonZero(bright) < bright.size / 2 else "dark"
