"""Segmentation: from a frame to the body mask Omega_t.

The paper binarises with one threshold. Here the foreground may come from a fixed grey level, Otsu's
or the triangle method, a hysteresis of a strict core and a lenient, noise-based level (faint parts
such as a larval zebrafish's tail stay connected to the body), a local (adaptive) threshold, a colour
range in HSV, a background model, or a mask made by another tool. Include and exclude regions and
morphological opening / closing clean it up. The mask is the connected component that holds the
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
    low_contrast : the body's grey level hardly differs from the background around it (set by the
        tracker; a noise blob or a blank frame, not a body).
    partial : the frame itself shows a body much larger than the mask (set by the tracker for
        background models, whose image may hold part of the body: :func:`part_of_a_larger_body`).
    """

    mask: np.ndarray
    box: tuple[int, int, int, int]
    area: int
    largest_hole: int
    touches_border: bool
    self_contact: bool = False
    low_contrast: bool = False
    partial: bool = False


#: hysteresis: a faint part stands out from the background by at least this fraction of the
#: core's median contrast (else a clean background's low noise would admit the halo that blur and
#: compression leave around a high-contrast body)
FAINT_CONTRAST = 0.25

#: faint_extension: extra Gaussian smoothing, px, of the reference it checks the mask against
REFERENCE_SMOOTH = 1.5

#: hysteresis: px around the core within which the lenient level adds nothing (see hysteresis_foreground)
CORE_BAND = 2

#: grey-level methods of :func:`foreground` besides a fixed level
METHODS = ("otsu", "triangle", "hysteresis", "adaptive")


def foreground(gray: np.ndarray, threshold="otsu", polarity="auto", seed_xy=None, noise_sigmas: float = 3.0,
               block: int = 51) -> tuple[np.ndarray, str]:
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
    """
    if polarity not in ("auto", "dark", "bright"):
        raise InputError(f"polarity must be auto, dark or bright, got {polarity!r}")
    if threshold in ("otsu", "triangle", "hysteresis", "adaptive"):
        method = cv2.THRESH_TRIANGLE if threshold == "triangle" else cv2.THRESH_OTSU
        _, bright = cv2.threshold(gray, 0, 255, cv2.THRESH_BINARY | method)
    else:
        _, bright = cv2.threshold(gray, float(threshold), 255, cv2.THRESH_BINARY)
    if polarity == "auto":
        polarity = auto_polarity(gray, seed_xy, threshold, bright)
    if threshold == "hysteresis":
        return hysteresis_foreground(gray, polarity, noise_sigmas, bright), polarity
    if threshold == "adaptive":
        return adaptive_foreground(gray, polarity, noise_sigmas, block), polarity
    return (bright if polarity == "bright" else cv2.bitwise_not(bright)), polarity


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
    median = float(np.median(values))
    return median, max(1.4826 * float(np.median(np.abs(values - median))), 0.5)


def _histogram_stats(histogram: np.ndarray) -> tuple[float, float]:
    """(median, 1.4826 MAD) of grey levels 0..255 counted in ``histogram``."""
    total = histogram.sum()
    if total == 0:
        return 0.0, 0.5
    median = int(np.searchsorted(np.cumsum(histogram), total / 2))
    deviations = np.bincount(np.abs(np.arange(256) - median), weights=histogram, minlength=256)
    mad = int(np.searchsorted(np.cumsum(deviations), total / 2))
    return float(median), max(1.4826 * mad, 0.5)


def _body_bright(gray: np.ndarray, polarity: str, sigma: float = 1.0) -> np.ndarray:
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
    weight = cv2.GaussianBlur(cv2.resize(keep, small, interpolation=cv2.INTER_AREA), (0, 0), scale / f)
    values = cv2.GaussianBlur(cv2.resize(image * keep, small, interpolation=cv2.INTER_AREA), (0, 0), scale / f)
    background = np.where(weight > 1e-3, values / np.maximum(weight, 1e-3), fallback).astype(np.float32)
    return cv2.resize(background, (w, h), interpolation=cv2.INTER_LINEAR)


def hysteresis_foreground(gray: np.ndarray, polarity: str, noise_sigmas: float = 3.0,
                          otsu_bright: np.ndarray | None = None) -> np.ndarray:
    """A strict core and every faint part connected to it (uint8 0/255 [H, W]).

    The core is the Otsu class of the body that also stands out from the image's grey levels by
    2 ``noise_sigmas`` robust standard deviations (on a frame with no body, or a body a few pixels
    large, Otsu splits the background's own noise; this keeps that out). A smooth gradient of light
    across the image widens that spread, so a body at its dark end may lose its core: that is what
    ``adaptive`` is for. The lenient level is set from
    the background's own noise: the frame minus its local background (which follows uneven light),
    noise measured by the median and MAD away from the core. A lenient pixel is kept when its
    connected region holds core pixels, so a faint tail stays and isolated specks do not.
    """
    body = _body_bright(gray, polarity)
    if otsu_bright is None:
        _, otsu_bright = cv2.threshold(gray, 0, 255, cv2.THRESH_BINARY | cv2.THRESH_OTSU)
    otsu_body = (otsu_bright > 0) if polarity == "bright" else (otsu_bright == 0)
    level, spread = robust_stats(body)
    core = otsu_body & (body > level + 2 * noise_sigmas * spread)
    near_core = cv2.dilate(core.view(np.uint8), np.ones((7, 7), np.uint8)).view(bool)
    body = body.astype(np.float32)
    residual = body - local_background(body, near_core, level)
    r_level, r_spread = robust_stats(residual, ~near_core) if (~near_core).any() else (0.0, spread)
    contrast = float(np.median(residual[core])) - r_level if core.any() else 0.0
    lenient = (residual > r_level + max(noise_sigmas * r_spread, FAINT_CONTRAST * contrast)) | core
    connected = keep_connected(lenient, core) > 0
    # the core keeps its own outline: the lenient level adds only what reaches beyond a band of
    # CORE_BAND px around it (a faint tail, a fin), with the lenient pixels that join it to the
    # core, so a blurred or noisy edge does not fatten the body
    band = 2 * CORE_BAND + 1
    near = cv2.dilate(core.view(np.uint8), np.ones((band, band), np.uint8)).view(bool)
    beyond = connected & ~near
    if not beyond.any():
        return core.astype(np.uint8) * 255
    joins = connected & near & cv2.dilate(beyond.view(np.uint8), np.ones((band + 2, band + 2), np.uint8)).view(bool)
    return (core | beyond | joins).astype(np.uint8) * 255


def keep_connected(candidates: np.ndarray, seeds: np.ndarray) -> np.ndarray:
    """uint8 0/255: the 4-connected regions of bool ``candidates`` that hold a pixel of bool ``seeds``."""
    n, labels = cv2.connectedComponents(candidates.view(np.uint8), connectivity=4)
    if n <= 1 or not seeds.any():
        return np.zeros(candidates.shape, np.uint8)
    kept = np.unique(labels[seeds & candidates])
    kept = kept[kept > 0]
    if len(kept) <= 4:  # the usual case: one body; comparisons are cheaper than a lookup table
        out = np.zeros(candidates.shape, np.uint8)
        for label in kept:
            out[labels == label] = 255
        return out
    keep = np.zeros(n, np.uint8)
    keep[kept] = 255
    return keep[labels]


def adaptive_foreground(gray: np.ndarray, polarity: str, noise_sigmas: float = 3.0, block: int = 51) -> np.ndarray:
    """Local threshold (uint8 0/255): a pixel is body when it stands out from the Gaussian mean of its
    ``block`` x ``block`` neighbourhood by ``noise_sigmas`` robust standard deviations of the frame's
    local contrast (so the offset follows the noise, not a hand-set grey level)."""
    body = _body_bright(gray, polarity).astype(np.float32)
    block = max(3, block | 1)
    contrast = body - cv2.GaussianBlur(body, (block, block), 0)
    level, spread = robust_stats(contrast)
    return (contrast > level + noise_sigmas * spread).astype(np.uint8) * 255


def faint_extension(gray: np.ndarray, seg: "Segmentation", end: np.ndarray, direction: np.ndarray,
                    reach: float, polarity: str, noise_sigmas: float = 3.0) -> bool:
    """True when a faint part of the body continues beyond ``end`` (x, y, frame px) by more than
    ``reach`` px along its outward unit ``direction``: a lenient hysteresis of the frame ``gray``,
    smoothed by REFERENCE_SMOOTH px more than the mask's (so a thin, faint, grainy tail joins up
    even where the mask's own threshold lost it), connects a region to the mask ``seg`` that starts
    at the end and reaches that far ahead (a larva's tail that a global threshold dropped).

    Regions beside the body (fins) do not count, nor regions as contrasted as the body itself
    (debris that the lenient level merely joins to it). Computed on a square around the end only.
    """
    end, direction = np.asarray(end, float), np.asarray(direction, float)
    if not (np.isfinite(end).all() and np.isfinite(direction).all()):
        return False
    H, W = gray.shape
    x0, y0, x1, y1 = seg.box
    grow = int(reach) + 8
    X0, Y0 = max(int(end[0]) - grow, 0), max(int(end[1]) - grow, 0)
    X1, Y1 = min(int(end[0]) + grow + 1, W), min(int(end[1]) + grow + 1, H)
    body = np.zeros((Y1 - Y0, X1 - X0), np.uint8)
    bx0, by0, bx1, by1 = max(x0, X0), max(y0, Y0), min(x1, X1), min(y1, Y1)
    if bx1 <= bx0 or by1 <= by0:
        return False
    body[by0 - Y0:by1 - Y0, bx0 - X0:bx1 - X0] = seg.mask[by0 - y0:by1 - y0, bx0 - x0:bx1 - x0]
    window = gray[Y0:Y1, X0:X1]
    # the lenient level of the smoother window: its own noise statistics (the window is small, so no
    # local background is needed), then only what connects to the body
    smoother = _body_bright(window, polarity, np.hypot(1.0, REFERENCE_SMOOTH))
    level, spread = robust_stats(smoother, ~body.view(bool))
    lenient = smoother > level + noise_sigmas * spread
    region = keep_connected(lenient | body.view(bool), body.view(bool)) > 0
    extra = region & ~cv2.dilate(body, np.ones((5, 5), np.uint8)).view(bool)
    if not extra.any():
        return False
    values = window.astype(np.float32)
    contrast = values - float(np.median(values[~region])) if (~region).any() else values
    contrast = contrast if polarity == "bright" else -contrast
    faint_limit = 0.5 * float(np.median(contrast[body.view(bool)]))
    _, labels = cv2.connectedComponents(extra.view(np.uint8), connectivity=8)
    ys, xs = np.nonzero(extra)
    pieces = labels[ys, xs]
    ex, ey = end[0] - X0, end[1] - Y0
    for label in np.unique(pieces[np.hypot(xs - ex, ys - ey) < 6.0]):
        piece = pieces == label
        if np.percentile(contrast[ys[piece], xs[piece]], 90) >= faint_limit:
            continue
        if ((xs[piece] - ex) * direction[0] + (ys[piece] - ey) * direction[1]).max() > reach:
            return True
    return False


def part_of_a_larger_body(gray: np.ndarray, seg: "Segmentation", polarity: str, noise_sigmas: float = 3.0,
                          ratio: float = 1.5) -> bool:
    """True when a hysteresis of the frame ``gray`` itself joins the mask ``seg`` to a body more than
    ``ratio`` times its area: a background model (a median image of a body that often sits in the
    same place, MOG2 learning a slow body) left part of the body out."""
    H, W = gray.shape
    x0, y0, x1, y1 = seg.box
    grow = max(x1 - x0, y1 - y0)
    X0, Y0, X1, Y1 = max(x0 - grow, 0), max(y0 - grow, 0), min(x1 + grow, W), min(y1 + grow, H)
    body = np.zeros((Y1 - Y0, X1 - X0), bool)
    body[y0 - Y0:y1 - Y0, x0 - X0:x1 - X0] = seg.mask
    frame_body = hysteresis_foreground(gray[Y0:Y1, X0:X1], polarity, noise_sigmas) > 0
    joined = keep_connected(frame_body | body, body) > 0
    return bool(np.count_nonzero(joined) > ratio * np.count_nonzero(body))


# -- regions, colour and morphology ------------------------------------------------------------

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
    x, y, w, h = stats[label, :4]
    x, y = x + ox, y + oy
    touches = x == 0 or y == 0 or x + w == W or y + h == H
    x0, y0 = max(x - margin, 0), max(y - margin, 0)
    x1, y1 = min(x + w + margin, W), min(y + h + margin, H)
    window = labels[max(y0 - oy, 0):y1 - oy, max(x0 - ox, 0):x1 - ox] == label
    component = np.zeros((y1 - y0, x1 - x0), bool)
    component[max(oy - y0, 0):max(oy - y0, 0) + window.shape[0],
              max(ox - x0, 0):max(ox - x0, 0) + window.shape[1]] = window
    seed_in_box = None if seed_xy is None else (seed_xy[0] - x0, seed_xy[1] - y0)
    component = _four_connected(component, seed_in_box)
    filled = fill_holes(component)
    area = int(np.count_nonzero(filled))
    hole = _largest_hole(filled & ~component)
    contact = False
    if hole > hole_fraction * area:
        half_width = cv2.distanceTransform(component.view(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE).max()
        contact = hole > 4 * float(half_width) ** 2
    return Segmentation(filled, (x0, y0, x1, y1), area, hole, bool(touches), contact)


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


class MedianBackground:
    """A background image (the median of frames spread over the video, or a user's image file); the
    body is where a frame differs from it.

    The difference is signed by the body's polarity: a dark body is where the frame is darker than
    the background. So the ghost that a median leaves where the body often sat (the frame brighter
    than the background there) is not taken for the body. Calling gives uint8 with the body bright.
    """

    def __init__(self, frames: list[np.ndarray]):
        if not frames:
            raise InputError("the median background needs at least one frame")
        shapes = {f.shape for f in frames}
        if len(shapes) > 1:
            raise InputError(f"the median background needs frames of one size; the video has {sorted(shapes)}")
        self.image = np.median(np.stack(frames), axis=0).astype(np.int16)

    @classmethod
    def from_file(cls, path, shape) -> "MedianBackground":
        """The background image in file ``path`` (grey, or converted to grey), of frame ``shape`` (H, W)."""
        image = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
        if image is None:
            raise InputError(f"cannot read the background image {path} (a png, tif, jpg or bmp file)")
        if image.shape != tuple(shape):
            raise InputError(f"the background image {path} is {image.shape[1]}x{image.shape[0]} px but the frames "
                             f"(after the ROI) are {shape[1]}x{shape[0]}; crop it the same way")
        return cls([image])

    def polarity(self, gray: np.ndarray) -> str:
        """"dark" when the frame's strong differences from the background are mostly darker, else "bright"."""
        difference = gray.astype(np.int16) - self.image
        level = max(cv2.threshold(np.abs(difference).astype(np.uint8), 0, 255,
                                  cv2.THRESH_BINARY | cv2.THRESH_OTSU)[0], 1.0)
        return "dark" if np.count_nonzero(difference < -level) > np.count_nonzero(difference > level) else "bright"

    def __call__(self, gray: np.ndarray, polarity: str = "auto") -> np.ndarray:
        if gray.shape != self.image.shape:
            raise InputError(f"a frame of {gray.shape[1]}x{gray.shape[0]} px does not match the background "
                             f"({self.image.shape[1]}x{self.image.shape[0]}); all frames must have one size")
        difference = gray.astype(np.int16) - self.image
        if polarity == "dark":
            difference = -difference
        elif polarity != "bright":
            difference = np.abs(difference)
        return np.clip(difference, 0, 255).astype(np.uint8)


class Mog2Background:
    """OpenCV's adaptive Gaussian-mixture background model (MOG2), primed on frames spread over the
    video (else its first outputs are all foreground); the body is bright in its output."""

    def __init__(self, frames: list[np.ndarray], history: int = 500):
        self.model = cv2.createBackgroundSubtractorMOG2(history=history, detectShadows=False)
        for _ in range(3):  # a few passes: a short video still gives the model its background
            for frame in frames:
                self.model.apply(frame, learningRate=-1)

    def polarity(self, gray: np.ndarray) -> str:
        return "bright"

    def __call__(self, gray: np.ndarray, polarity: str = "auto") -> np.ndarray:
        return self.model.apply(gray)
