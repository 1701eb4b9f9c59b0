"""Several animals in one frame: a Segmenter restricted to one animal's window, and the bodies of a
region found all at once (to count the animals, number them and find them again).

:class:`WindowSegmenter` is the :class:`~sss.segment.segmenter.Segmenter` of one animal: its include /
exclude regions are replaced by an ``allowed`` mask the multi-animal tracker sets before every frame
(the arena, around the animal's last body, without the other animals' bodies), so everything else
the Segmenter does (polarity, search window, contrast) is as for a single body.
:func:`find_bodies` thresholds a box of the frame once and returns its connected components.
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from .body import fill_holes
from .regions import morphology
from .segmenter import Segmenter, outside_neutral
from .threshold import foreground


class WindowSegmenter(Segmenter):
    """A Segmenter whose body may lie only where ``allowed`` (bool [H, W], set by :meth:`restrict`) is
    True; with no ``allowed`` set it is the plain Segmenter (include / exclude of the parameters)."""

    def __init__(self, params, background=None):
        super().__init__(params, background)
        self.allowed = None

    def restrict(self, allowed: np.ndarray | None) -> None:
        """Where the next frames' body may be (None: the parameters' regions)."""
        self.allowed = allowed

    def _regions(self, shape):
        if self._restricted(shape):
            return self.allowed
        return super()._regions(shape)

    def _restricted(self, shape) -> bool:
        return self.allowed is not None and self.allowed.shape == tuple(shape[:2])

    def _inside_sets_levels(self, shape) -> bool:
        """``allowed`` too: where the window reaches past the animal's well or arena (the dark plastic
        between wells), those pixels must not set the levels a faint animal has to pass."""
        return self._restricted(shape) or super()._inside_sets_levels(shape)


@dataclass
class Body:
    """One connected component of the foreground: ``mask`` bool in ``box`` (x0, y0, x1, y1, frame px,
    exclusive ends), ``area`` px (holes filled), ``centre`` (x, y), ``axis`` a unit vector along its
    long axis (sign arbitrary) and ``length`` its extent along that axis, px."""

    mask: np.ndarray
    box: tuple
    area: int
    centre: np.ndarray
    axis: np.ndarray
    length: float


def find_bodies(gray: np.ndarray, params, allowed: np.ndarray | None, box=None, polarity: str = "auto",
                background=None) -> tuple[list[Body], str]:
    """(the components of the foreground in ``box`` (x0, y0, x1, y1; None: the frame) at least
    ``params.min_area`` px large, largest first; the polarity used).

    The foreground is the parameters' threshold of the box (``background``: a background model whose
    image is thresholded instead), limited to ``allowed`` (bool [H, W]) and cleaned by the
    parameters' opening / closing.
    """
    H, W = gray.shape[:2]
    x0, y0, x1, y1 = box or (0, 0, W, H)
    inside = None if allowed is None else allowed[y0:y1, x0:x1]
    image = gray[y0:y1, x0:x1]
    if background is not None:
        if polarity == "auto":
            polarity = background.polarity(gray)
        image = background(gray, polarity)[y0:y1, x0:x1]
    if inside is not None and params.threshold != "adaptive":
        # the dark outside of a dish must not set the levels a faint body has to pass (an adaptive
        # threshold's levels are local: the outside reaches only the bodies within a block of it)
        image = outside_neutral(image, inside)
    fg, found = foreground(image, params.threshold, "bright" if background is not None else polarity, None,
                           params.noise_sigmas, params.adaptive_block)
    used = polarity if background is not None else found
    if inside is not None:
        fg = np.where(inside, fg, 0).astype(np.uint8)
    fg = morphology(fg, params.opening, params.closing)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(fg, connectivity=8)
    bodies = []
    for i in range(1, n):
        if stats[i, cv2.CC_STAT_AREA] < params.min_area:
            continue
        x, y, w, h = stats[i, :4]
        mask = fill_holes(labels[y:y + h, x:x + w] == i)
        bodies.append(body_of(mask, (x0 + x, y0 + y, x0 + x + w, y0 + y + h)))
    bodies.sort(key=lambda b: -b.area)
    return bodies, used


def body_of(mask: np.ndarray, box) -> Body:
    """The :class:`Body` of a bool ``mask`` whose top-left pixel is (box[0], box[1])."""
    ys, xs = np.nonzero(mask)
    centre = np.array([xs.mean() + box[0], ys.mean() + box[1]])
    if len(xs) > 1:
        cov = np.cov(np.vstack((xs, ys)).astype(float))
        _, vectors = np.linalg.eigh(cov)
        axis = vectors[:, -1]
    else:
        axis = np.array([1.0, 0.0])
    along = (xs - xs.mean()) * axis[0] + (ys - ys.mean()) * axis[1]
    return Body(mask, tuple(int(v) for v in box), int(len(xs)), centre, axis,
                float(along.max() - along.min() + 1) if len(xs) else 0.0)


def masks_touch(a_mask, a_box, b_mask, b_box) -> bool:
    """The two masks overlap or are 8-neighbours somewhere (one body to an 8-connected threshold)."""
    x0, y0 = max(a_box[0], b_box[0]) - 1, max(a_box[1], b_box[1]) - 1
    x1, y1 = min(a_box[2], b_box[2]) + 1, min(a_box[3], b_box[3]) + 1
    if x1 <= x0 or y1 <= y0:
        return False
    a, b = _paste(a_mask, a_box, (x0, y0, x1, y1)), _paste(b_mask, b_box, (x0, y0, x1, y1))
    if not (a.any() and b.any()):
        return False
    grown = cv2.dilate(a.view(np.uint8), np.ones((3, 3), np.uint8)).view(bool)
    return bool((grown & b).any())


def _paste(mask, box, window) -> np.ndarray:
    """The part of ``mask`` (bool, top-left at box[:2]) inside ``window``, as a bool array of it."""
    X0, Y0, X1, Y1 = window
    out = np.zeros((Y1 - Y0, X1 - X0), bool)
    x0, y0 = box[0], box[1]
    h, w = mask.shape
    sx0, sy0 = max(X0 - x0, 0), max(Y0 - y0, 0)
    sx1, sy1 = min(X1 - x0, w), min(Y1 - y0, h)
    if sx1 > sx0 and sy1 > sy0:
        out[y0 + sy0 - Y0:y0 + sy1 - Y0, x0 + sx0 - X0:x0 + sx1 - X0] = mask[sy0:sy1, sx0:sx1]
    return out
