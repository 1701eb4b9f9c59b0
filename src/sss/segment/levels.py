"""Grey-level statistics the segmentation methods share: robust noise levels, the body made bright,
the local background under a body, and the regions connected to a seed."""
from __future__ import annotations

import cv2
import numpy as np


def robust_stats(values: np.ndarray, where: np.ndarray | None = None) -> tuple[float, float]:
    """(median, standard deviation estimated as 1.4826 MAD) of ``values`` (at the pixels of bool
    ``where``), at least 0.5 grey levels. uint8 images go through a histogram (exact and cheap);
    other images are subsampled 4 x 4: as good, and far cheaper."""
    values = np.asarray(values)
    if values.dtype == np.uint8 and values.ndim == 2:
        mask = None if where is None else where.view(np.uint8)
        return _histogram_stats(cv2.calcHist([values], [0], mask, [256], [0, 256]).ravel())
    values = values.astype(np.float32, copy=False)
    if values.ndim == 2 and values.size > 4096:
        values = values[::4, ::4]
        where = None if where is None else where[::4, ::4]
    values = values[where] if where is not None else values.ravel()
    if values.size == 0:
        return 0.0, 0.5
    median = float(quick_median(values))
    return median, max(1.4826 * float(quick_median(np.abs(values - median))), 0.5)


def quick_median(values: np.ndarray):
    """``np.median`` of a 1-D float array, the same number, without its overheads (several times
    faster on the few thousand values of a subsampled window)."""
    if np.isnan(values).any():
        return np.median(values)
    k = values.size // 2
    if values.size % 2:
        return np.partition(values, k)[k]
    middle = np.partition(values, [k - 1, k])
    return (middle[k - 1] + middle[k]) / 2


def _histogram_stats(histogram: np.ndarray) -> tuple[float, float]:
    """(median, 1.4826 MAD) of grey levels 0..255 counted in ``histogram``."""
    total = histogram.sum()
    if total == 0:
        return 0.0, 0.5
    median = int(np.searchsorted(np.cumsum(histogram), total / 2))
    deviations = np.bincount(np.abs(np.arange(256) - median), weights=histogram, minlength=256)
    mad = int(np.searchsorted(np.cumsum(deviations), total / 2))
    return float(median), max(1.4826 * mad, 0.5)


def body_bright(gray: np.ndarray, polarity: str, sigma: float = 1.0) -> np.ndarray:
    """uint8 [H, W] in which the body is brighter than its background, smoothed by ``sigma`` px."""
    return cv2.GaussianBlur(gray if polarity == "bright" else cv2.bitwise_not(gray), (0, 0), sigma)


def local_background(image: np.ndarray, exclude: np.ndarray, fallback: float, scale: float = 16.0) -> np.ndarray:
    """The background under and around the body: a Gaussian of width ``scale`` px of ``image``
    [H, W] float32 averaging only the pixels outside bool ``exclude`` (normalised convolution),
    computed at a quarter of the resolution (the background varies slowly); ``fallback`` where no
    background pixel is near."""
    h, w = image.shape
    f = 4 if min(h, w) >= 32 else 1
    small = (max(w // f, 1), max(h // f, 1))
    keep = (~exclude).astype(np.float32)
    if f > 1 and (w % f or h % f) and image.dtype == np.float32:
        # OpenCV's general area resampling: both images in one pass (the same numbers)
        weight, values = cv2.split(cv2.resize(cv2.merge((keep, image * keep)), small, interpolation=cv2.INTER_AREA))
    else:  # its fast path for a whole factor, faster one image at a time
        weight = cv2.resize(keep, small, interpolation=cv2.INTER_AREA)
        values = cv2.resize(image * keep, small, interpolation=cv2.INTER_AREA)
    weight = cv2.GaussianBlur(weight, (0, 0), scale / f)
    values = cv2.GaussianBlur(values, (0, 0), scale / f)
    background = np.where(weight > 1e-3, values / np.maximum(weight, 1e-3), fallback).astype(np.float32)
    return cv2.resize(background, (w, h), interpolation=cv2.INTER_LINEAR)


#: keep_connected: regions flood-filled one by one, up to this many (more: every region labelled)
FLOOD_REGIONS = 6


def keep_connected(candidates: np.ndarray, seeds: np.ndarray) -> np.ndarray:
    """uint8 0/255: the 4-connected regions of bool ``candidates`` that hold a pixel of bool ``seeds``.

    Each such region is flood-filled from its first seed pixel (the pixels of the regions kept are
    visited, not the whole image): the usual case is one body. With more than FLOOD_REGIONS of them
    every region is labelled instead; the same mask either way."""
    if candidates.ndim == 2 and candidates.size and candidates.dtype == np.bool_ and seeds.dtype == np.bool_:
        h, w = candidates.shape
        image = np.ascontiguousarray(candidates).view(np.uint8)
        left = np.ascontiguousarray(seeds & candidates)
        filled = np.zeros((h + 2, w + 2), np.uint8)
        inner = filled[1:-1, 1:-1]
        for _ in range(FLOOD_REGIONS + 1):
            first = int(np.argmax(left))
            if not left.flat[first]:
                return np.ascontiguousarray(inner)
            cv2.floodFill(image, filled, (first % w, first // w), 1, 0, 0, 4 | cv2.FLOODFILL_MASK_ONLY | (255 << 8))
            left &= inner == 0
    return _keep_connected_labelled(candidates, seeds)


def _keep_connected_labelled(candidates: np.ndarray, seeds: np.ndarray) -> np.ndarray:
    """:func:`keep_connected` by labelling every region."""
    n, labels = cv2.connectedComponents(candidates.view(np.uint8), connectivity=4)
    if n <= 1 or not seeds.any():
        return np.zeros(candidates.shape, np.uint8)
    kept = np.unique(labels[seeds & candidates])
    kept = kept[kept > 0]
    if not len(kept):
        return np.zeros(candidates.shape, np.uint8)
    if len(kept) <= 4:  # the usual case: one body; comparisons are cheaper than a lookup table
        out = cv2.compare(labels, int(kept[0]), cv2.CMP_EQ)
        for label in kept[1:]:
            cv2.bitwise_or(out, cv2.compare(labels, int(label), cv2.CMP_EQ), dst=out)
        return out
    keep = np.zeros(n, np.uint8)
    keep[kept] = 255
    return keep[labels]
