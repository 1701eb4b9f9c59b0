"""Hysteresis: a strict core plus every faint part connected to it (a larva's transparent tail), and
the more sensitive references that tell when a mask misses part of a body (faint_extension,
part_of_a_larger_body)."""
from __future__ import annotations

import cv2
import numpy as np

from .body import Segmentation
from .levels import body_bright, keep_connected, local_background, quick_median, robust_stats

#: hysteresis: a faint part stands out from the background by at least this fraction of the
#: core's median contrast (else a clean background's low noise would admit the halo that blur and
#: compression leave around a high-contrast body)
FAINT_CONTRAST = 0.25


#: faint_extension: extra Gaussian smoothing, px, of the reference it checks the mask against
REFERENCE_SMOOTH = 1.5
#: faint_extension: px from the end within which a region leaves it
NEAR_END = 6.0


#: hysteresis: px around the core within which the lenient level adds nothing (see hysteresis_foreground)
CORE_BAND = 2
#: hysteresis: the fewest pixels of a crack inside the core (:func:`cracks`). A noisy outline's notches
#: reach 1-3 px in; Tierpsy's dark midline runs 8-15 px. Of 2, 3, 4 and 6 on the robustness and
#: animal grids and Tierpsy: 3 or fewer turned a faint larva's head between its eyes, 6 lost 8 of
#: Tierpsy's frames, 4 neither.
CRACK_LEAST = 4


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
    body = body_bright(gray, polarity)
    if otsu_bright is None:
        _, otsu_bright = cv2.threshold(gray, 0, 255, cv2.THRESH_BINARY | cv2.THRESH_OTSU)
    otsu_body = (otsu_bright > 0) if polarity == "bright" else (otsu_bright == 0)
    level, spread = robust_stats(body)
    core = otsu_body & (body > level + 2 * noise_sigmas * spread)
    near_core = cv2.dilate(core.view(np.uint8), np.ones((7, 7), np.uint8)).view(bool)
    body = body.astype(np.float32)
    residual = body - local_background(body, near_core, level)
    r_level, r_spread = robust_stats(residual, ~near_core) if (~near_core).any() else (0.0, spread)
    contrast = float(quick_median(residual[core])) - r_level if core.any() else 0.0
    lenient = (residual > r_level + max(noise_sigmas * r_spread, FAINT_CONTRAST * contrast)) | core
    connected = keep_connected(lenient, core) > 0
    # the core keeps its own outline: the lenient level adds only what reaches beyond a band of
    # CORE_BAND px around it (a faint tail, a fin), with the lenient pixels that join it to the
    # core, so a blurred or noisy edge does not fatten the body
    band = 2 * CORE_BAND + 1
    near = cv2.dilate(core.view(np.uint8), np.ones((band, band), np.uint8)).view(bool)
    core = core | cracks(core, residual > r_level + noise_sigmas * r_spread)  # no halo inside the core
    beyond = connected & ~near
    if not beyond.any():
        return core.astype(np.uint8) * 255
    joins = connected & near & cv2.dilate(beyond.view(np.uint8), np.ones((band + 2, band + 2), np.uint8)).view(bool)
    return (core | beyond | joins).astype(np.uint8) * 255


def _between(labels: np.ndarray) -> np.ndarray:
    """[H, W] of ``labels``' dtype: at each pixel, the label its left and right neighbours share, else
    the one its upper and lower neighbours share (0: neither pair in one labelled part)."""
    out = np.zeros_like(labels)
    side = labels[:, :-2]
    out[:, 1:-1] = np.where((side > 0) & (side == labels[:, 2:]), side, 0)
    up, middle = labels[:-2, :], out[1:-1, :]
    out[1:-1, :] = np.where((middle == 0) & (up > 0) & (up == labels[2:, :]), up, middle)
    return out


def cracks(core: np.ndarray, above_noise: np.ndarray) -> np.ndarray:
    """bool [H, W]: the one-pixel cracks inside ``core`` (bool) that stand out of the noise
    (``above_noise``): the pixels off it between two opposite neighbours (left and right, or above
    and below) of one of its connected parts, a darker midline or the rows an interlaced field
    leaves. Inside the core they are no halo round it, so they need not stand out by a share of the
    core's contrast. A crack's diagonal steps fill once the pixels beside them have; a crack counts
    from CRACK_LEAST pixels (a notch a few pixels deep in an outline is its edge's noise). A gap
    between two parts (a body and a speck beside it) and the steps of an outline (neighbours side by
    side or across a corner, not opposite) are left out. Computed in the core's box."""
    out = np.zeros(core.shape, bool)
    x, y, w, h = cv2.boundingRect(core.view(np.uint8))
    out[y:y + h, x:x + w] = _cracks_in(core[y:y + h, x:x + w], above_noise[y:y + h, x:x + w])
    return out


def _cracks_in(core: np.ndarray, above_noise: np.ndarray) -> np.ndarray:
    """:func:`cracks` of a ``core`` that fills its box."""
    if np.count_nonzero((_between(core.view(np.uint8)) > 0) & ~core & above_noise) < CRACK_LEAST:
        return np.zeros(core.shape, bool)
    _, labels = cv2.connectedComponents(core.view(np.uint8), connectivity=8)
    found = np.zeros(core.shape, bool)
    for _ in range(4):  # each pass gives the pixels it fills their part's label, for the next
        pair = _between(labels)
        more = (pair > 0) & (labels == 0) & above_noise
        if not more.any():
            break
        labels[more] = pair[more]
        found |= more
    if np.count_nonzero(found) < CRACK_LEAST:
        return np.zeros(core.shape, bool)
    _, parts, stats, _ = cv2.connectedComponentsWithStats(found.view(np.uint8), connectivity=8)
    return (stats[:, cv2.CC_STAT_AREA] >= CRACK_LEAST)[parts] & (parts > 0)


def faint_extension(gray: np.ndarray, seg: "Segmentation", end: np.ndarray, direction: np.ndarray,
                    reach: float, polarity: str, noise_sigmas: float = 3.0) -> bool:
    """True when a faint part of the body continues beyond ``end`` (x, y, frame px) by more than
    ``reach`` px along its outward unit ``direction``: a lenient hysteresis of the frame ``gray``,
    smoothed by REFERENCE_SMOOTH px more than the mask's (so a thin, faint, grainy tail joins up
    even where the mask's own threshold lost it), connects a region to the mask ``seg`` that starts
    at the end and reaches that far ahead (a larva's tail that a global threshold dropped).

    Regions beside the body (fins) do not count, nor debris that the lenient level merely joins to it:
    a region whose contrast rises again away from the end, by ``noise_sigmas`` of the smoothed
    window's noise above where it leaves the end (a body's faint part fades or stays level as it goes
    out; a speck beyond a faint bridge is darker than the bridge). Computed on a square around the end only.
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
    smoother = body_bright(window, polarity, np.hypot(1.0, REFERENCE_SMOOTH))
    level, spread = robust_stats(smoother, ~body.view(bool))
    lenient = smoother > level + noise_sigmas * spread
    ex, ey = end[0] - X0, end[1] - Y0
    ahead = (np.arange(X1 - X0)[None, :] - ex) * direction[0] + (np.arange(Y1 - Y0)[:, None] - ey) * direction[1]
    if not (lenient & (ahead > reach)).any():
        return False  # nothing lenient that far ahead: no region can reach it (the common case, cheaply)
    region = keep_connected(lenient | body.view(bool), body.view(bool)) > 0
    extra = region & ~cv2.dilate(body, np.ones((5, 5), np.uint8)).view(bool)
    if not extra.any():
        return False
    _, labels = cv2.connectedComponents(extra.view(np.uint8), connectivity=8)
    ys, xs = np.nonzero(extra)
    pieces = labels[ys, xs]
    near_end = np.hypot(xs - ex, ys - ey) < NEAR_END
    for label in np.unique(pieces[near_end]):
        piece = pieces == label
        if ((xs[piece] - ex) * direction[0] + (ys[piece] - ey) * direction[1]).max() <= reach:
            continue
        # its ridge (the top tenth of its values) where it leaves the end and farther out
        values = smoother[ys[piece], xs[piece]].astype(np.float32)
        join, away = values[near_end[piece]], values[~near_end[piece]]
        if away.size and np.percentile(away, 90) > np.percentile(join, 90) + noise_sigmas * spread:
            continue  # debris beyond a faint bridge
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
