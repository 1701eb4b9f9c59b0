"""The Segmenter: what segmentation carries from frame to frame, so the tracker asks for a mask and
gets one.

It owns the body's polarity (decided on the first frame with a body), the search window around the
last body (a frame is segmented there first, fast, and everywhere only when the body left it), the
background model, the include / exclude regions and the contrast check of a found body.
"""
from __future__ import annotations

import cv2
import numpy as np

from ..errors import InputError
from .background import MedianBackground
from .body import body_mask
from .hysteresis import part_of_a_larger_body
from .levels import robust_stats
from .regions import hsv_mask, morphology, region_mask, remove_colour
from .threshold import auto_polarity, foreground


#: the largest components of a frame's foreground that the search everywhere judges for the body
CANDIDATES = 4
#: ... and the least share of the largest that stands out that a body wholly in the frame must have to
#: be taken instead: an arm that enters from the frame's edge stays the body beside a speck of dirt
#: (the automatic start's area gate, START_RATIO in sss.track.start, allows a body half the recording's)
WHOLE_SHARE = 0.5


class Segmenter:
    """Body masks of consecutive frames for the parameters ``params`` (a :class:`sss.params.SkeletonParams`).

    ``background``: a background model (:mod:`sss.segment.background`) or None.
    """

    def __init__(self, params, background=None):
        self.p = params
        self.background = background
        self._allowed = {}  # frame shape -> bool mask of the include / exclude regions
        self.forget()

    def forget(self) -> None:
        """Drop what was learned from earlier frames (the polarity decided, the search window): the
        tracker calls it after every frame it could not start on, so frames without the body (an
        empty or blurred opening) leave nothing behind."""
        self.polarity = self.p.polarity
        self.raw_polarity = None if self.uses_image_threshold() else self.p.polarity
        self.last_box = None

    def uses_image_threshold(self) -> bool:
        """The mask comes from a grey threshold of the frame itself (not a colour range, a background
        model or an external mask), so the frame's polarity is the one the threshold used."""
        p = self.p
        return p.colour_range is None and p.masks is None and p.background == "none"

    def grey(self, frame: np.ndarray):
        """(grey uint8 [H, W], the BGR frame or None): overlay colours removed, the channel picked,
        smoothed by ``presmooth``."""
        p = self.p
        gray, bgr = frame, None
        if frame.ndim == 3:
            bgr = frame if not p.remove_colour else remove_colour(frame, p.remove_colour["lower"],
                                                                  p.remove_colour["upper"])
            index = {"blue": 0, "green": 1, "red": 2}.get(p.channel)
            gray = cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY) if index is None else np.ascontiguousarray(bgr[:, :, index])
        if p.presmooth:
            gray = cv2.GaussianBlur(gray, (0, 0), p.presmooth)
        return gray, bgr

    def segment(self, gray, bgr=None, given=None, seed=None, min_area=None):
        """The body mask (a :class:`sss.segment.body.Segmentation`, or None when there is no body).

        ``bgr`` is the colour frame (for a colour range), ``given`` an external mask [H, W] (any
        non-zero pixel is body) that replaces the segmentation, ``seed`` a point (x, y) on the body
        (the previous frame's), ``min_area`` the smallest body (default ``params.min_area``). With a
        background model, ``partial`` is set when the frame itself shows a much larger body around
        the mask.
        """
        seg = self._segment(gray, bgr, given, seed, min_area or self.p.min_area)
        if seg is not None and self.background is not None and given is None:
            seg.partial = part_of_a_larger_body(gray, seg, self.frame_polarity(gray, seed), self.p.noise_sigmas)
        return seg

    def frame_polarity(self, gray, seed=None) -> str:
        """The body's polarity in the grey frame itself (what a hysteresis of the raw frame uses)."""
        if self.raw_polarity in (None, "auto"):
            self.raw_polarity = auto_polarity(gray, seed, "hysteresis")
        return self.raw_polarity

    def everywhere(self, gray, bgr=None) -> tuple[np.ndarray, tuple]:
        """(uint8 0/255 foreground, its corner (x, y)) of everywhere a body may be (the box of the
        include regions, else the frame), thresholded as the first frame's search is: the levels set
        by those pixels only, after the background model where there is one."""
        image, polarity = self._thresholded(gray)
        window = self._allowed_box(gray.shape)
        return self._foreground(image, bgr, None, polarity, None, window)[0], window[:2]

    def _thresholded(self, gray):
        """(the image the threshold sees, the body's polarity in it): the frame, or the frame less the
        background model, the body made bright (its polarity decided on the first frame)."""
        if self.background is None:
            return gray, self.polarity
        if self.polarity == "auto":
            self.polarity = self.background.polarity(gray)
        return self.background(gray, self.polarity), "bright"

    def _segment(self, gray, bgr, given, seed, min_area):
        """Searched first in a window around the previous body (fast), else everywhere."""
        p = self.p
        image, polarity = self._thresholded(gray)
        window = self._search_window(gray.shape)
        if window is not None:
            fg, _ = self._foreground(image, bgr, given, polarity, None, window)
            seg = body_mask(fg, seed, min_area=min_area, origin=window[:2], frame_shape=gray.shape,
                            hole_fraction=p.max_hole_fraction)
            if seg is not None and _inside(seg.box, window, gray.shape):
                self.last_box = seg.box
                return self._with_contrast(seg, image, polarity, given)
        # everywhere the body may be: the frame, or the box of the include regions (whose grey levels,
        # not those of the rest of the frame, then set the thresholds)
        allowed = self._allowed_box(gray.shape)
        fg, used = self._foreground(image, bgr, given, polarity, seed, allowed)
        seg = self._standing_out(fg, seed, min_area, allowed[:2], gray.shape, image, used, given)
        self.last_box = None if seg is None else seg.box
        deciding = self.polarity == "auto" and self.uses_image_threshold()
        if deciding and seg is not None:
            self.polarity = self.raw_polarity = used  # decided once, on the first frame with a body
        if seg is not None and window is None and p.threshold in ("hysteresis", "adaptive") and given is None:
            # their levels come from the noise around the body: measure it in the window that the
            # next frames will use, so that the same frame always gives the same mask
            window = self._search_window(gray.shape)
            if window is not None:
                fg, _ = self._foreground(image, bgr, given, self.polarity, None, window)
                again = body_mask(fg, seed, min_area=min_area, origin=window[:2], frame_shape=gray.shape,
                                  hole_fraction=p.max_hole_fraction)
                if again is not None and _inside(again.box, window, gray.shape):
                    seg = again
                    self.last_box = seg.box
        seg = None if seg is None else self._with_contrast(seg, image, used, given)
        if deciding and seg is not None and seg.low_contrast:
            self.polarity = self.raw_polarity = "auto"  # a blank or noise frame decides nothing
        return seg

    def _standing_out(self, fg, seed, min_area, origin, shape, image, polarity, given):
        """The body in the foreground ``fg`` of everywhere it may be (its corner at ``origin``): the
        component under the ``seed``; else, of the CANDIDATES largest, those that stand out from the
        background around them (:meth:`_with_contrast`): the largest of them that lies wholly in the
        frame and is at least WHOLE_SHARE of the largest, else the largest; the largest of all (flagged
        ``low_contrast``) when none stands out; None when there is none. The largest part of a frame's
        foreground may be the edge of a band of light, or a line of the scene that runs off the frame,
        beside a smaller animal that stands out whole (the automatic start needs both of the body's
        ends, and a body cut by the frame's edge has lost one)."""
        def component(fg, seed=None):
            return body_mask(fg, seed, min_area=min_area, origin=origin, frame_shape=shape,
                             hole_fraction=self.p.max_hole_fraction)
        if seed is not None:
            return component(fg, seed)
        found = []
        for k in range(CANDIDATES):
            seg = component(fg)
            if seg is None:
                break
            found.append(self._with_contrast(seg, image, polarity, given))
            if not (seg.low_contrast or seg.touches_border):
                break  # the largest that stands out whole: no smaller one can be chosen
            if k == 0:
                fg = fg.copy()  # (the caller's foreground is left as it is)
            erase(fg, origin, seg)
        standing = [seg for seg in found if not seg.low_contrast]
        whole = [seg for seg in standing if not seg.touches_border and seg.area >= WHOLE_SHARE * standing[0].area]
        return (whole or standing or found or [None])[0]

    def _foreground(self, image, bgr, given, polarity, seed, window):
        """(uint8 0/255 foreground of ``window`` (x0, y0, x1, y1; None: the frame), polarity used)."""
        p = self.p
        x0, y0, x1, y1 = window or (0, 0, image.shape[1], image.shape[0])
        allowed = self._regions(image.shape)  # the include / exclude regions, None without any
        if given is not None:
            fg, used = (given[y0:y1, x0:x1] > 0).astype(np.uint8) * 255, polarity
        elif p.colour_range is not None:
            if bgr is None:
                raise InputError("colour_range needs colour frames; the input is greyscale (use a threshold)")
            fg, used = hsv_mask(bgr[y0:y1, x0:x1], p.colour_range["lower"], p.colour_range["upper"]), polarity
        else:
            local_seed = None if seed is None else (seed[0] - x0, seed[1] - y0)
            fg, used = foreground(self._outside_neutral(image, window), p.threshold, polarity, local_seed,
                                  p.noise_sigmas, p.adaptive_block, None if allowed is None else allowed[y0:y1, x0:x1] > 0)
        if allowed is not None:
            fg = np.where(allowed[y0:y1, x0:x1], fg, 0).astype(np.uint8)
        return morphology(fg, p.opening, p.closing), used

    def _outside_neutral(self, image, window):
        """``image`` cut to ``window``, with the pixels outside the include regions set to the median
        grey level of those inside: they are never body, and must not set the thresholds either (a
        dish's dark rim and the dark outside would be the largest dark region)."""
        x0, y0, x1, y1 = window or (0, 0, image.shape[1], image.shape[0])
        cut = image[y0:y1, x0:x1]
        if not self._inside_sets_levels(image.shape):
            return cut
        return outside_neutral(cut, self._regions(image.shape)[y0:y1, x0:x1])

    def _inside_sets_levels(self, shape) -> bool:
        """Only the pixels of the regions set the levels: include regions (exclude regions alone leave
        the levels to the whole frame)."""
        return bool(self.p.include)

    def _allowed_box(self, shape):
        """(x0, y0, x1, y1): the bounding box of the include regions, else the whole frame."""
        H, W = shape
        allowed = self._regions(shape) if self.p.include else None
        if allowed is None or not allowed.any():
            return 0, 0, W, H
        ys, xs = np.nonzero(allowed.any(axis=1))[0], np.nonzero(allowed.any(axis=0))[0]
        return int(xs[0]), int(ys[0]), int(xs[-1]) + 1, int(ys[-1]) + 1

    def _regions(self, shape):
        if shape not in self._allowed:
            self._allowed[shape] = region_mask(shape, self.p.include, self.p.exclude)
        return self._allowed[shape]

    def _with_contrast(self, seg, image, polarity, given):
        """``seg`` with ``low_contrast`` set when the body's grey level does not stand out from the
        background around it by ``noise_sigmas`` robust standard deviations (a noise blob, a
        blank frame). Not judged for external masks and background models (their image is not grey)."""
        if given is not None or self.p.colour_range is not None or \
                (self.background is not None and not isinstance(self.background, MedianBackground)):
            return seg
        x0, y0, x1, y1 = seg.box
        grow = 8
        H, W = image.shape
        X0, Y0, X1, Y1 = max(x0 - grow, 0), max(y0 - grow, 0), min(x1 + grow, W), min(y1 + grow, H)
        body = np.zeros((Y1 - Y0, X1 - X0), np.uint8)
        body[y0 - Y0:y1 - Y0, x0 - X0:x1 - X0] = seg.mask
        around = ~cv2.dilate(body, np.ones((5, 5), np.uint8)).view(bool)
        if around.sum() < 16:
            return seg
        region = image[Y0:Y1, X0:X1]
        level, spread = robust_stats(region, around)
        # the strongest fifth of the mask: hole filling may have added background (a coiled body)
        counts = np.cumsum(cv2.calcHist([region], [0], body, [256], [0, 256]).ravel())
        quantile = lambda q: float(np.searchsorted(counts, q * counts[-1]))  # noqa: E731
        contrast = level - quantile(0.2) if polarity == "dark" else quantile(0.8) - level
        seg.contrast = float(contrast / spread)
        seg.low_contrast = bool(seg.contrast < self.p.noise_sigmas)
        return seg

    def _search_window(self, shape):
        if self.last_box is None or self.polarity == "auto":
            return None
        grow = int(self.p.epsilon) + 10
        x0, y0, x1, y1 = self.last_box
        H, W = shape
        return max(x0 - grow, 0), max(y0 - grow, 0), min(x1 + grow, W), min(y1 + grow, H)


def _inside(box, window, shape) -> bool:
    """The body's box lies inside the search window (or the window reaches the frame edge there)."""
    H, W = shape
    return all((b > w or w == 0) for b, w in ((box[0], window[0]), (box[1], window[1]))) and \
        all((b < w or w == e) for b, w, e in ((box[2], window[2], W), (box[3], window[3], H)))


def outside_neutral(cut: np.ndarray, inside: np.ndarray) -> np.ndarray:
    """``cut`` with its pixels outside ``inside`` (bool, its shape) set to the median grey level of
    those inside: what is never body must not set a threshold's levels."""
    if inside.all() or not inside.any():
        return cut
    return np.where(inside, cut, np.uint8(np.median(cut[inside]))).astype(cut.dtype)


def erase(fg: np.ndarray, origin, seg) -> None:
    """Take the body ``seg`` out of the foreground ``fg`` (its corner at frame pixel ``origin``), in
    place (the body's box, grown by a margin, may reach beyond ``fg``)."""
    x0, y0, x1, y1 = seg.box
    ox, oy = origin
    X0, Y0 = max(x0, ox), max(y0, oy)
    X1, Y1 = min(x1, ox + fg.shape[1]), min(y1, oy + fg.shape[0])
    fg[Y0 - oy:Y1 - oy, X0 - ox:X1 - ox][seg.mask[Y0 - y0:Y1 - y0, X0 - x0:X1 - x0]] = 0
