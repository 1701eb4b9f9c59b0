"""The per-frame loop: segment, fields, basal point, travel time, tips, backtrack, curve.

``skeletonize_video`` streams a video through :class:`Tracker` (the only place that carries state
from frame to frame) and writes ``skeleton.npz``, ``frames.csv`` and ``preview.png``
(see docs/formats.md).
"""
from __future__ import annotations

import statistics
import time
from collections import deque
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import cv2
import numpy as np

from . import backtrack as bt
from .curve import curve_length, moving_average, resample
from .errors import InputError
from .fields import distance_field, extend_outside, travel_time
from .segment import (METHODS, MedianBackground, Mog2Background, auto_polarity, body_mask, faint_extension,
                      foreground, hsv_mask, morphology, part_of_a_larger_body, region_mask, remove_colour,
                      robust_stats)
from .tracks import read_track
from .tracking import (argmax_in, basal_max_distance, basal_on_line, farthest_tips, snap_inside,
                       track_tips)
from .video import IMAGE_SUFFIXES, open_frames

#: reasons that mean an end was lost, not just that the frame looks unusual
LOST = {"tip_lost", "tip_jump", "basal_jump", "tip_at_search_edge", "backtrack_stalled", "backtrack_step_cap",
        "folded", "end_unrefined"}

BASAL_MODES = ("auto", "end", "max-distance", "fixed-row", "fixed-column", "track")


@dataclass
class SkeletonParams:
    """Every parameter of the skeletonizer (the paper's symbols in brackets).

    arms : number of skeletal curves (arms) to extract, N.
    basal : first-frame basal point s(0) as (x, y) px; None for the automatic start.
    tips : first-frame tip points d^n(0), one (x, y) per arm; None for the automatic start.
    basal_mode : how s(t) follows the body: "max-distance" (eq. A1-A2), "fixed-row" / "fixed-column"
        (eq. A3-A4, e.g. an arm hanging from a motor), "track" (read from ``basal_track``), "end"
        (the basal point is an end of the body, for worms and fish with no annotated head), or
        "auto" ("end" for one arm, "max-distance" for several).
    basal_track : the annotated basal point (mode "track"): a CSV frame, x, y, a DeepLabCut CSV/H5 or a
        SLEAP analysis HDF5 (see :func:`sss.tracks.read_track`).
    track_point : the keypoint of a DeepLabCut/SLEAP basal track (None: the file's only keypoint).
    track_min_confidence : track entries with a lower confidence count as missing.
    threshold : grey level, "otsu", "triangle", "hysteresis" (a strict core plus every faint part
        connected to it that stands out from the background's noise) or "adaptive" (a local threshold
        for uneven light); see :func:`sss.segment.foreground`.
    noise_sigmas : hysteresis / adaptive: robust standard deviations of the background's noise a faint
        body pixel must stand out by (the core twice as many); also the contrast a body needs.
    adaptive_block : adaptive: side of the local window, px (odd).
    presmooth : standard deviation, px, of a Gaussian blur of the grey frame before segmentation (joins
        a dithered or grainy faint part, e.g. a GIF's thin tentacles); 0 = off.
    polarity : "auto", "dark" (body darker than background) or "bright".
    background : "none", "median" (median image of frames spread over the video), "mog2" (OpenCV's
        adaptive mixture model, primed on those frames) or the path of a background image file.
    colour_range : {"lower": [h, s, v], "upper": [h, s, v]}: the body is the pixels in this OpenCV HSV
        range (H 0-179) instead of a grey threshold; lower H > upper H wraps round red.
    remove_colour : {"lower": [h, s, v], "upper": [h, s, v]}: pixels in this HSV range (e.g. an overlay
        drawn on the video) are inpainted from their surroundings before segmentation.
    include, exclude : lists of regions, each a rectangle [x, y, w, h] or a polygon [[x, y], ...] in
        pixels (of the ROI when one is set): only pixels inside an include region may be body;
        pixels inside an exclude region never are.
    opening, closing : sizes in px of a morphological opening (removes parts thinner than that, e.g.
        fins) and closing (bridges narrower gaps) of the foreground; 0 = off.
    masks : a video, image folder or TIFF of binary masks (any tool's, e.g. a deep segmenter), one per
        frame, used instead of the segmentation; the curves still refer to the original frames.
    alpha : convexity of the speed F = exp(alpha D) (eq. 1).
    delta : backtracking step, px (Algorithm 1).
    smooth : half-width K of the moving average (eq. 5).
    smooth_ends : "reflect" (the curve keeps its end points exactly) or "clamp" (eq. 5 as printed,
        which pulls both ends of the curve inwards by about a pixel; see :func:`sss.curve.moving_average`).
    n_points : points per curve, N_dim.
    epsilon : search radius for s(t) and d^n(t) around their previous positions, px.
    frames : (start, stop) frame range, or None for all.
    roi : (x, y, w, h) region of interest, or None.
    channel : "gray", "blue", "green" or "red".
    min_area : smallest body, px; smaller components are specks (and, once the body is known,
        components under a quarter of its recent area).
    max_length_change : flag a curve whose length differs from the median of the last 9 good frames by
        more than this fraction (a sudden change: an end lost or a coil; slow growth passes).
    max_tip_jump : flag a tip that moved more than this many px since the previous frame (None: epsilon).
    max_area_change : flag the frame ("area_change") when the mask's area differs from the median of
        the last 9 good frames by more than this fraction (bodies merging, a body half lost).
    max_extension : flag the frame ("faint_extension") when the body's faint continuation beyond an end
        (a lenient hysteresis mask of the raw frame) is longer than this fraction of the curve.
    max_hole_fraction : flag the frame ("self_contact") when hole filling closed a hole larger than
        this fraction of the area and than four times the body's squared half-width (the body
        touches itself, e.g. a coiled worm).
    stop_distance : backtracking stops this close to s(t), px.
    fmm_order : 1 or 2, order of scikit-fmm's travel-time solver.
    refine_ends : move each tip from the raw maximum of T to where the ridge of D leaves the body.
    """

    arms: int = 1
    basal: tuple[float, float] | None = None
    tips: list[tuple[float, float]] | None = None
    basal_mode: str = "auto"
    basal_track: str | None = None
    track_point: str | None = None
    track_min_confidence: float = 0.5
    threshold: float | str = "hysteresis"
    noise_sigmas: float = 3.0
    adaptive_block: int = 51
    presmooth: float = 0.0
    polarity: str = "auto"
    background: str = "none"
    colour_range: dict | None = None
    remove_colour: dict | None = None
    include: list | None = None
    exclude: list | None = None
    opening: int = 0
    closing: int = 0
    masks: str | None = None
    alpha: float = 0.5
    delta: float = 0.5
    smooth: int = 4
    smooth_ends: str = "reflect"
    n_points: int = 1000
    epsilon: float = 20.0
    frames: tuple[int | None, int | None] | None = None
    roi: tuple[int, int, int, int] | None = None
    channel: str = "gray"
    min_area: int = 50
    max_length_change: float = 0.25
    max_tip_jump: float | None = None
    max_area_change: float = 0.35
    max_extension: float = 0.1
    max_hole_fraction: float = 0.02
    stop_distance: float = 2.0
    fmm_order: int = 2
    refine_ends: bool = True

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        """Raise InputError naming the parameter when a value has the wrong type or range."""
        def need(ok, name, what):
            if not ok:
                raise InputError(f"parameter {name}={getattr(self, name)!r}: {what}")

        need(_is_int(self.arms) and 1 <= self.arms <= 64, "arms", "must be an integer in [1, 64]")
        need(self.basal_mode in BASAL_MODES, "basal_mode", f"must be one of {', '.join(BASAL_MODES)}")
        need(self.polarity in ("auto", "dark", "bright"), "polarity", "must be auto, dark or bright")
        need(self.background in ("none", "median", "mog2") or (isinstance(self.background, str) and
             Path(self.background).suffix.lower() in IMAGE_SUFFIXES), "background",
             "must be none, median, mog2 or the path of a background image (png, tif, jpg, bmp)")
        need(self.threshold in METHODS or (_is_number(self.threshold) and 0 <= self.threshold <= 255),
             "threshold", f"must be {', '.join(repr(m) for m in METHODS)} or a grey level in [0, 255]")
        # bounds: beyond them the method is meaningless or the numbers overflow (exp(alpha D))
        for name, low, high, what in BOUNDS:
            value = getattr(self, name)
            need(_is_number(value) and low < value <= high, name, f"must be a number in ({low:g}, {high:g}]: {what}")
        need(_is_int(self.smooth) and 0 <= self.smooth <= 1000, "smooth", "must be an integer in [0, 1000]")
        need(self.smooth_ends in ("reflect", "clamp"), "smooth_ends", "must be reflect or clamp")
        need(_is_int(self.n_points) and 2 <= self.n_points <= 100_000, "n_points", "must be an integer in [2, 100000]")
        need(_is_int(self.min_area) and 1 <= self.min_area <= 10**8, "min_area", "must be an integer in [1, 1e8]")
        need(_is_int(self.adaptive_block) and 3 <= self.adaptive_block <= 1001 and self.adaptive_block % 2,
             "adaptive_block", "must be an odd integer in [3, 1001]")
        need(_is_number(self.presmooth) and 0 <= self.presmooth <= 20, "presmooth",
             "must be a blur width in px in [0, 20] (0 = off)")
        for name in ("opening", "closing"):
            need(_is_int(getattr(self, name)) and 0 <= getattr(self, name) <= 201, name,
                 "must be an integer size in px in [0, 201] (0 = off)")
        need(self.fmm_order in (1, 2), "fmm_order", "must be 1 or 2")
        need(self.max_tip_jump is None or (_is_number(self.max_tip_jump) and 0 < self.max_tip_jump <= 1e4),
             "max_tip_jump", "must be a number in (0, 10000] px or null")
        for name in ("colour_range", "remove_colour"):
            need(getattr(self, name) is None or _is_hsv_range(getattr(self, name)), name,
                 "must be {lower: [h, s, v], upper: [h, s, v]} with h in [0, 179], s and v in [0, 255]")
        for name in ("include", "exclude"):
            need(getattr(self, name) is None or (isinstance(getattr(self, name), (list, tuple)) and
                 all(_is_region(r) for r in getattr(self, name))), name,
                 "must be a list of regions: [x, y, w, h] rectangles or [[x, y], [x, y], [x, y], ...] polygons")
        need(self.masks is None or isinstance(self.masks, str), "masks",
             "must be the path of a video, image folder or TIFF of binary masks")
        need(self.basal is None or _is_point(self.basal), "basal", "must be [x, y] in pixels")
        if self.tips is not None:
            need(isinstance(self.tips, (list, tuple)) and all(_is_point(t) for t in self.tips),
                 "tips", "must be a list of [x, y] points")
            need(len(self.tips) == self.arms, "tips", f"must hold one point per arm ({self.arms})")
        need(self.basal_mode != "track" or self.basal_track, "basal_track",
             "basal_mode 'track' needs a track file (CSV frame,x,y, DeepLabCut or SLEAP)")
        need(self.track_point is None or (isinstance(self.track_point, str) and self.track_point.strip()),
             "track_point", "must be a keypoint name of the basal track file, or null")
        need(_is_number(self.track_min_confidence) and 0 <= self.track_min_confidence <= 1,
             "track_min_confidence", "must be a number in [0, 1]")
        need(self.roi is None or (len(self.roi) == 4 and all(_is_int(v) for v in self.roi)), "roi",
             "must be [x, y, w, h] integers")

    def resolved_mode(self) -> str:
        if self.basal_mode != "auto":
            return self.basal_mode
        return "end" if self.arms == 1 else "max-distance"

    @classmethod
    def from_dict(cls, values: dict) -> "SkeletonParams":
        """Build from a dict (a config entry, a JSON blob); unknown keys are an error."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise InputError(f"unknown skeletonize parameter(s): {', '.join(unknown)}; known: {', '.join(sorted(known))}")
        return cls(**values)


#: (name, exclusive low, high, what the bound is for) of the real-valued parameters
BOUNDS = [
    ("alpha", 0, 10, "F = exp(alpha D) spans more than float64 beyond that on thick bodies"),
    ("delta", 0, 10, "a backtracking step, px"),
    ("epsilon", 0, 1e4, "a search radius, px"),
    ("stop_distance", 0, 100, "px"),
    ("noise_sigmas", 0, 50, "standard deviations of the background noise"),
    ("max_length_change", 0, 10, "a fraction of the recent length"),
    ("max_area_change", 0, 100, "a fraction of the recent area"),
    ("max_extension", 0, 10, "a fraction of the curve's length"),
    ("max_hole_fraction", 0, 1, "a fraction of the body's area"),
]


def _is_hsv_range(v) -> bool:
    if not isinstance(v, dict) or set(v) != {"lower", "upper"}:
        return False
    limits = (179, 255, 255)
    return all(isinstance(v[k], (list, tuple)) and len(v[k]) == 3 and
               all(_is_number(c) and 0 <= c <= m for c, m in zip(v[k], limits)) for k in ("lower", "upper"))


def _is_region(v) -> bool:
    """[x, y, w, h] with w, h > 0, or a polygon of 3 or more [x, y] points."""
    if isinstance(v, (list, tuple)) and len(v) == 4 and all(_is_number(c) for c in v):
        return v[2] > 0 and v[3] > 0
    return isinstance(v, (list, tuple)) and len(v) >= 3 and all(_is_point(p) for p in v)


def _is_number(v) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool) and np.isfinite(v)


def _is_int(v) -> bool:
    return isinstance(v, (int, np.integer)) and not isinstance(v, bool)


def _is_point(v) -> bool:
    return isinstance(v, (list, tuple, np.ndarray)) and len(v) == 2 and all(_is_number(c) for c in v)


@dataclass
class FrameResult:
    """The skeleton of one frame: curves [arms, N, 2], basal [2], tips [arms, 2] in frame pixels (x, y)."""

    points: np.ndarray
    basal: np.ndarray
    tips: np.ndarray
    reasons: list[list[str]]
    lengths: np.ndarray
    mask_area: int
    ms: float = 0.0
    mask: np.ndarray | None = None
    box: tuple[int, int, int, int] | None = None

    @property
    def ok(self) -> np.ndarray:
        return np.array([not r for r in self.reasons])


class Tracker:
    """Skeletonizes frames one after another, carrying s(t-1) and d^n(t-1) between them."""

    def __init__(self, params: SkeletonParams, track: dict | None = None):
        self.p = params
        self.mode = params.resolved_mode()
        self.track = track
        self.basal = None if params.basal is None else np.asarray(params.basal, float)
        self.tips = None if params.tips is None else np.asarray(params.tips, float)
        self.anchor = self.basal  # mode "end": the source of T, the middle of the last good curve
        self.polarity = params.polarity
        self.raw_polarity = None if self.uses_image_threshold() else params.polarity
        self.background = None
        self.recent_lengths = [deque(maxlen=9) for _ in range(params.arms)]
        self.recent_areas = deque(maxlen=9)
        self.start_points = None
        self.last_box = None
        self.last_curve = None  # mode "end": the previous frame's curve, when it was good
        self._allowed = {}      # frame shape -> bool mask of the include / exclude regions
        self.pending = {}       # end -> where it jumped to on the last frame (see _update)

    def uses_image_threshold(self) -> bool:
        """The mask comes from a grey threshold of the frame itself (not a colour range, a background
        model or an external mask), so the frame's polarity is the one the threshold used."""
        p = self.p
        return p.colour_range is None and p.masks is None and p.background == "none"

    # -- segmentation ------------------------------------------------------------------------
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

    def segment(self, gray, bgr=None, given=None):
        """The body mask (see :meth:`_segment`); with a background model, ``partial`` is set when the
        frame itself shows a much larger body around the mask."""
        seg = self._segment(gray, bgr, given)
        if seg is not None and self.background is not None and given is None:
            seg.partial = part_of_a_larger_body(gray, seg, self._raw_polarity(gray), self.p.noise_sigmas)
        return seg

    def _segment(self, gray, bgr=None, given=None):
        """The body mask, searched first in a window around the previous body (fast), else everywhere.

        ``bgr`` is the colour frame (for a colour range), ``given`` an external mask [H, W] (any
        non-zero pixel is body) that replaces the segmentation.
        """
        p = self.p
        image, polarity = gray, self.polarity
        if self.background is not None:
            if self.polarity == "auto":
                self.polarity = self.background.polarity(gray)
            image, polarity = self.background(gray, self.polarity), "bright"
        seed = self._seed_point()
        window = self._search_window(gray.shape)
        min_area = max(p.min_area, int(0.25 * statistics.median(self.recent_areas))) if self.recent_areas else p.min_area
        if window is not None:
            fg, _ = self._foreground(image, bgr, given, polarity, None, window)
            seg = body_mask(fg, seed, min_area=min_area, origin=window[:2], frame_shape=gray.shape,
                            hole_fraction=p.max_hole_fraction)
            if seg is not None and _inside(seg.box, window, gray.shape):
                self.last_box = seg.box
                return self._with_contrast(seg, image, polarity, given)
        fg, used = self._foreground(image, bgr, given, polarity, seed, None)
        seg = body_mask(fg, seed, min_area=min_area, hole_fraction=p.max_hole_fraction)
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

    def _foreground(self, image, bgr, given, polarity, seed, window):
        """(uint8 0/255 foreground of ``window`` (x0, y0, x1, y1; None: the frame), polarity used)."""
        p = self.p
        x0, y0, x1, y1 = window or (0, 0, image.shape[1], image.shape[0])
        if given is not None:
            fg, used = (given[y0:y1, x0:x1] > 0).astype(np.uint8) * 255, polarity
        elif p.colour_range is not None:
            if bgr is None:
                raise InputError("colour_range needs colour frames; the input is greyscale (use a threshold)")
            fg, used = hsv_mask(bgr[y0:y1, x0:x1], p.colour_range["lower"], p.colour_range["upper"]), polarity
        else:
            fg, used = foreground(image[y0:y1, x0:x1], p.threshold, polarity, seed, p.noise_sigmas,
                                  p.adaptive_block)
        allowed = self._regions(image.shape)
        if allowed is not None:
            fg = np.where(allowed[y0:y1, x0:x1], fg, 0).astype(np.uint8)
        return morphology(fg, p.opening, p.closing), used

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
        seg.low_contrast = bool(contrast < self.p.noise_sigmas * spread)
        return seg

    def _search_window(self, shape):
        if self.last_box is None or self.polarity == "auto":
            return None
        grow = int(self.p.epsilon) + 10
        x0, y0, x1, y1 = self.last_box
        H, W = shape
        return max(x0 - grow, 0), max(y0 - grow, 0), min(x1 + grow, W), min(y1 + grow, H)

    def _seed_point(self):
        for point in (self.anchor, self.basal):
            if point is not None:
                return point
        return None

    # -- one frame ----------------------------------------------------------------------------
    def __call__(self, frame: np.ndarray, index: int, given: np.ndarray | None = None) -> FrameResult:
        """Skeletonize one frame (grey uint8 [H, W], or BGR [H, W, 3] for the colour options);
        ``given``: an external mask of the frame that replaces the segmentation."""
        p = self.p
        gray, bgr = self.grey(frame)
        seg = self.segment(gray, bgr, given)
        if seg is None:
            return self._flagged(["empty_mask"])
        if seg.low_contrast and self.start_points is None:
            return self._flagged(["low_contrast"], seg)  # no automatic start on a blank or noise frame
        x0, y0 = seg.box[:2]
        offset = np.array([x0, y0], float)
        mask, D = seg.mask, distance_field(seg.mask)
        if self.start_points is None:
            if self.mode == "track" and self.basal is None:
                if index not in self.track:
                    raise InputError(f"the basal track has no entry for the first frame ({index})")
                self.basal = np.asarray(self.track[index], float)
            self._start(mask, D, offset, gray.shape)
        before = self.basal.copy(), self.tips.copy()
        source = self._basal_source(mask, D, offset, index)
        restarted = source is None and self.mode == "end"
        if restarted:
            source = self._restart(mask, D, offset)
        if source is None:
            return self._flagged(["basal_lost"], seg)
        T_raw = self._travel_time(mask, D, source)
        if T_raw is None:
            return self._flagged(["travel_time_failed"], seg)
        if self.mode == "end":
            result = self._end_to_end(D, T_raw, mask, source, seg, offset)
            if not restarted and LOST & set(result.reasons[0]):
                # tracking slipped (after a coil, a fast turn): find both ends afresh, once
                source = self._restart(mask, D, offset)
                T_raw = None if source is None else self._travel_time(mask, D, source)
                if T_raw is not None:
                    result, restarted = self._end_to_end(D, T_raw, mask, source, seg, offset), True
            if restarted:  # judge the jump against the last good ends, not the restarted ones
                result.reasons[0] += [r for r in self._jumps(result.basal, result.tips[0], *before)
                                      if r not in result.reasons[0]]
            ends = [(0, -1)]  # both ends of the one curve
        else:
            tips = track_tips(T_raw, mask, self.tips - offset, p.epsilon)
            result = self._arm_curves(D, extend_outside(T_raw, mask), source, tips, seg, offset)
            ends = [(-1,)] * p.arms
        self._flag_faint_extension(result, gray, seg, ends)
        self._update(result)
        return result

    def _travel_time(self, mask, D, source):
        """T from ``source`` (box coordinates), or None when no front can start there."""
        try:
            T = travel_time(mask, D, source, self.p.alpha, self.p.fmm_order)
        except ValueError:  # the source is not on the body, or scikit-fmm found no front inside it
            return None
        return T if np.isfinite(T).any() else None

    def _jumps(self, basal, tip, last_basal, last_tip) -> list[str]:
        """basal_jump / tip_jump when an end moved farther than max_tip_jump (or epsilon) from the last good one."""
        jump = self.p.max_tip_jump or self.p.epsilon
        return [name for name, now, last in (("basal_jump", basal, last_basal), ("tip_jump", tip, last_tip[0]))
                if np.hypot(*(now - last)) > jump]

    def _flag_faint_extension(self, result, gray, seg, ends) -> None:
        """Add ``faint_extension`` to each arm whose curve a faint part of the body continues beyond:
        the region a lenient, smoother hysteresis of the frame connects to the mask reaches farther than
        max_extension of the curve's length ahead of an end (``ends``: per arm, the indices of the
        curve's points that are body ends). Skipped when the mask is a hysteresis of the frame
        itself, which already holds what that lenient level connects."""
        p = self.p
        if p.threshold == "hysteresis" and self.uses_image_threshold():
            return
        for arm, why in enumerate(result.reasons):
            if why or result.lengths[arm] <= 0:
                continue
            curve = result.points[arm]
            k = max(1, len(curve) // 20)
            for i in ends[arm]:
                outward = curve[i] - curve[k if i == 0 else -1 - k]
                outward = outward / max(float(np.hypot(*outward)), 1e-9)
                if faint_extension(gray, seg, curve[i], outward, result.lengths[arm] * p.max_extension,
                                   self._raw_polarity(gray), p.noise_sigmas):
                    why.append("faint_extension")
                    break

    def _raw_polarity(self, gray) -> str:
        if self.raw_polarity in (None, "auto"):
            self.raw_polarity = auto_polarity(gray, self._seed_point(), "hysteresis")
        return self.raw_polarity

    def _flagged(self, reasons: list[str], seg=None):
        """A frame with no curves: every arm flagged with ``reasons``."""
        arms, n = self.p.arms, self.p.n_points
        return FrameResult(np.full((arms, n, 2), np.nan), np.full(2, np.nan), np.full((arms, 2), np.nan),
                           [list(reasons) for _ in range(arms)], np.zeros(arms), 0 if seg is None else seg.area,
                           mask=None if seg is None else seg.mask, box=None if seg is None else seg.box)

    def _basal_source(self, mask, D, offset, index):
        """s(t) in box coordinates, from the mode's rule (mode "end": the body's middle); None when lost."""
        p, mode = self.p, self.mode
        if mode == "track":
            if index not in self.track:
                return None
            point = snap_inside(D, np.asarray(self.track[index]) - offset, radius=3.0)
        elif mode == "end":
            point = snap_inside(D, self.anchor - offset, radius=max(3.0, p.epsilon / 4))
        elif mode == "max-distance":
            point = basal_max_distance(D, mask, self.basal - offset, p.epsilon)
        else:
            point = basal_on_line(D, mask, self.basal - offset, p.epsilon,
                                  "row" if mode == "fixed-row" else "column")
        return point

    def _frame_flags(self, seg, D):
        why = [name for name, bad in (("touches_border", seg.touches_border), ("self_contact", seg.self_contact),
                                      ("low_contrast", seg.low_contrast), ("partial_body", seg.partial)) if bad]
        if self.recent_areas:
            reference = float(statistics.median(self.recent_areas))
            if abs(seg.area - reference) > self.p.max_area_change * reference:
                why.append("area_change")
        return why

    def _path(self, D, T, start, source):
        """(path [n, 2] from ``start`` (a tip) to ``source``, backtracked and end-refined, None),
        or (None, reason) when the descent failed."""
        p = self.p
        h, w = D.shape
        path, status = bt.descend(T, start[0], start[1], source[0], source[1], p.delta, p.stop_distance,
                                  int(4 * (h + w) / p.delta), int(np.ceil(10.0 / p.delta)))
        if status != bt.REACHED and np.hypot(*(path[-1] - source)) > 3 * p.stop_distance:
            return None, "backtrack_stalled" if status == bt.STALLED else "backtrack_step_cap"
        path = np.vstack((path, source))
        if not p.refine_ends:
            return path, None
        refined = bt.refine_end(path, D, p.delta)
        if refined is path and len(path) > 2 * bt._bilinear(D, path[0, 0], path[0, 1]) / p.delta + 4:
            # a long path whose end cap could not be walked: the end is the raw maximum of T, which
            # can sit anywhere on a round cap's rim
            return None, "end_unrefined"
        return refined, None

    def _curve(self, path_from_basal, offset):
        """Eq. 5 smoothing, then the cubic curve through about one smoothed point per pixel."""
        smoothed = moving_average(path_from_basal, self.p.smooth, self.p.smooth_ends)
        step = max(1, int(round(1.0 / self.p.delta)))
        if step > 1 and len(smoothed) > 2 * step:
            smoothed = np.vstack((smoothed[:-1:step], smoothed[-1:]))
        curve = resample(smoothed, self.p.n_points) + offset
        return curve, curve_length(curve)

    def _arm_curves(self, D, T, source, tips, seg, offset):
        """One curve per arm, from the basal point s(t) to each tip (the paper's scheme)."""
        p = self.p
        points = np.full((p.arms, p.n_points, 2), np.nan)
        out_tips = np.full((p.arms, 2), np.nan)
        lengths = np.zeros(p.arms)
        reasons = []
        for arm in range(p.arms):
            why = self._frame_flags(seg, D)
            if np.isnan(tips[arm, 0]):
                reasons.append(why + ["tip_lost"])
                continue
            path, failure = self._path(D, T, tips[arm], source)
            if failure:
                reasons.append(why + [failure])
                continue
            points[arm], lengths[arm] = self._curve(path[::-1], offset)
            out_tips[arm] = path[0] + offset
            if self._at_search_edge(out_tips[arm], self.tips[arm]):
                why.append("tip_at_search_edge")
            reasons.append(why + self._length_and_jump_flags(arm, lengths[arm], out_tips[arm]))
        for a, b in zip(*np.triu_indices(p.arms, 1)):  # two arms refined onto one tip: contact
            if np.hypot(*(out_tips[a] - out_tips[b])) < max(2.0, p.stop_distance):
                for arm in (a, b):
                    if "arms_share_tip" not in reasons[arm]:
                        reasons[arm].append("arms_share_tip")
        return FrameResult(points, source + offset, out_tips, reasons, lengths, seg.area,
                           mask=seg.mask, box=seg.box)

    def _end_to_end(self, D, T_raw, mask, source, seg, offset):
        """Mode "end": the travel time starts in the body's middle, both ends are found like tips
        (identity kept by assignment) and the two backtracked halves are joined through the middle.

        Near the source the two halves converge onto one point that may sit off the ridge, so the
        stretch within the source's depth plus the stop distance is left to the cubic curve.
        """
        p = self.p
        T = extend_outside(T_raw, mask)
        previous = np.vstack((self.basal, self.tips[0])) - offset
        ends = track_tips(T_raw, mask, previous, p.epsilon)
        why = self._frame_flags(seg, D)
        if np.isnan(ends).any():
            return self._flagged(why + ["tip_lost"], seg)
        halves = []
        for end in ends:
            path, failure = self._path(D, T, end, source)
            if failure:
                return self._flagged(why + [failure], seg)
            gap = np.hypot(*(path - source).T) > bt._bilinear(D, source[0], source[1]) + p.stop_distance
            halves.append(path[gap] if gap.sum() >= 2 else path)
        curve, length = self._curve(np.vstack((halves[0], halves[1][::-1])), offset)
        basal, tip = halves[0][0] + offset, halves[1][0] + offset
        if self._at_search_edge(basal, self.basal) or self._at_search_edge(tip, self.tips[0]):
            why.append("tip_at_search_edge")
        why += self._length_and_jump_flags(0, length, tip)
        if np.hypot(*(basal - self.basal)) > (p.max_tip_jump or p.epsilon) or self._basal_hops(curve):
            why.append("basal_jump")
        if self._folded(basal, tip, length, seg, D):
            why.append("folded")
        if not ({"tip_jump", "basal_jump", "folded"} & set(why)):
            self.anchor = _midpoint(curve)
        return FrameResult(curve[None], basal, tip[None], [why], np.array([length]), seg.area,
                           mask=seg.mask, box=seg.box)

    def _basal_hops(self, curve) -> bool:
        """The basal end hops sideways between candidate ends (e.g. between a larva's two eyes)
        while the body stays put: since the last good frame, relative to the body next to it (the
        point a tenth of the way along), it moved across the body's axis by more than 6 % of the
        body's length (and 3 px), while the curve as a whole moved less than 1.5 px (median). Where
        the body itself moves between frames, a head swinging sideways is ordinary motion and only
        the epsilon jump test applies."""
        last = self.last_curve
        if last is None or np.median(np.hypot(*(curve - last).T)) >= 1.5:
            return False
        k = len(curve) // 10
        axis = curve[k] - curve[0]
        axis = axis / max(float(np.hypot(*axis)), 1e-9)
        relative = (curve[0] - last[0]) - (curve[k] - last[k])
        sideways = abs(relative[0] * axis[1] - relative[1] * axis[0])
        return bool(sideways > max(3.0, 0.06 * curve_length(curve)))

    def _folded(self, basal, tip, length, seg, D) -> bool:
        """Both ends found on the same end of the body: they lie within a few px (a tenth of the
        recent length), or the curve is under half the recent length or half the body's length
        estimated from its mask (area over its greatest width: a lower bound for a tapered body)."""
        recent = self.recent_lengths[0]
        reference = float(statistics.median(recent)) if recent else length
        return bool(np.hypot(*(basal - tip)) < max(3.0, 0.1 * reference) or length < 0.5 * reference
                    or length < 0.5 * body_length(seg.area, D))

    def _at_search_edge(self, end, previous) -> bool:
        """The refined end lies on the rim of the search disc: the body's end may lie beyond it.

        Tested on the refined end, not on the raw maximum of T, which on a thick round end slides
        along the cap's rim to the disc's edge even when the end has hardly moved.
        """
        return bool(np.hypot(*(end - previous)) > self.p.epsilon - 1.5)

    def _length_and_jump_flags(self, arm, length, tip):
        why = []
        recent = self.recent_lengths[arm]
        if len(recent) >= 3:
            reference = float(statistics.median(recent))
            if abs(length - reference) > self.p.max_length_change * reference:
                why.append("length_change")
        jump = self.p.max_tip_jump or self.p.epsilon
        if np.hypot(*(tip - self.tips[arm])) > jump:
            why.append("tip_jump")
        return why

    def _update(self, result: FrameResult):
        """Carry the state to the next frame; flagged arms keep tracking unless their tip is suspect.

        An end flagged only for a jump is adopted once it is found again at the same place on the
        next frame (the body did move there, e.g. the automatic start's end was a fork of a fin):
        else a real move would stay flagged for ever."""
        why = set(result.reasons[0])
        # mode "end": the basal point is an end like the tip, held on the same failures (a fold)
        lost = self.mode == "end" and bool((LOST - {"tip_at_search_edge", "basal_jump", "tip_jump"}) & why)
        # an end that jumped onto where the other end was is a swap, never adopted
        swapped = self.mode == "end" and "basal_jump" in why and \
            np.hypot(*(result.basal - self.tips[0])) < np.hypot(*(result.basal - self.basal))
        if np.isfinite(result.basal).all() and not lost and not swapped and \
                ("basal_jump" not in why or self._confirmed("basal", result.basal)):
            self.basal = result.basal.copy()
        for arm, why in enumerate(result.reasons):
            suspect = (LOST - {"tip_at_search_edge"}) & set(why)
            jumped_only = suspect and suspect <= {"tip_jump", "basal_jump"} and np.isfinite(result.tips[arm]).all()
            if not suspect or (jumped_only and self._confirmed(("tip", arm), result.tips[arm])):
                self.tips[arm] = result.tips[arm]
            if not suspect:
                self.pending.pop(("tip", arm), None)
            if not why:
                self.recent_lengths[arm].append(result.lengths[arm])
        good = not any(result.reasons)
        if good:
            self.recent_areas.append(result.mask_area)
        if self.mode == "end":
            self.last_curve = result.points[0].copy() if good else None

    def _confirmed(self, key, point) -> bool:
        """``point`` lies within epsilon / 2 of where the same end jumped to on the frame before."""
        previous = self.pending.get(key)
        self.pending[key] = np.array(point, float)
        return previous is not None and bool(np.hypot(*(point - previous)) < self.p.epsilon / 2)

    def _restart(self, mask, D, offset):
        """Mode "end", middle lost: find both ends afresh, keeping the last frame's orientation where
        it tells (one assignment of the new ends to the last ones nearer by 10 %), else the
        automatic start's own (the thicker end basal, as on the first frame)."""
        try:
            basal, anchor, tips = automatic_start(mask, D, 1, self.p.alpha, "end")
        except (InputError, ValueError):
            return None
        basal, tip = basal + offset, tips[0] + offset
        straight = np.hypot(*(basal - self.basal)) + np.hypot(*(tip - self.tips[0]))
        swapped = np.hypot(*(tip - self.basal)) + np.hypot(*(basal - self.tips[0]))
        if abs(swapped - straight) < 0.1 * max(straight, swapped, 1.0):
            pass  # no telling by position: the thicker end is basal, as on the first frame
        elif swapped < straight:
            basal, tip = tip, basal
        self.basal, self.tips, self.anchor = basal, tip[None], anchor + offset
        return anchor

    # -- first frame ----------------------------------------------------------------------------
    def _start(self, mask, D, offset, frame_shape):
        """Check the user's first-frame points, or choose them (see :func:`automatic_start`)."""
        x0, y0 = offset.astype(int)
        guessed = self.p.polarity == "auto" and self.uses_image_threshold()
        if guessed and x0 == 0 and y0 == 0 and mask.shape == tuple(frame_shape):
            raise InputError("the body fills the first frame from edge to edge: the automatic polarity may have "
                             "taken the background for the body (is the basal point on the body?); set --polarity "
                             "dark or bright if the body really fills the frame, else a --threshold")
        length = body_length(mask.sum(), D)
        if self.mode == "end" and self.p.epsilon >= length:
            raise InputError(f"epsilon = {self.p.epsilon:g} px is longer than the body (about {length:.0f} px in "
                             "the first frame): both ends would fall in one search disc; give a smaller --epsilon")
        for name, point in [("basal", self.basal)] + [(f"tip {i + 1}", t) for i, t in enumerate(
                [] if self.tips is None else self.tips)]:
            if point is not None and self.mode != "track" and snap_inside(D, point - offset, 3.0) is None:
                raise InputError(f"the {name} point ({point[0]:.1f}, {point[1]:.1f}) is outside the body in the "
                                 f"first frame; pick a point on the body or leave it out for the automatic start")
        if self.tips is None or self.basal is None:
            given = None if self.basal is None else self.basal - offset
            try:
                basal, anchor, tips = automatic_start(mask, D, self.p.arms, self.p.alpha, self.mode, given)
            except ValueError:  # the fast-marching front found no body at the given basal point
                raise InputError(f"the basal point ({self.basal[0]:.1f}, {self.basal[1]:.1f}) is not on the body "
                                 "in the first frame; pick a point on the body or leave it out") from None
            if self.tips is not None:  # tips given, basal chosen: keep the user's tips
                tips = self.tips - offset
            self.basal, self.anchor, self.tips = basal + offset, anchor + offset, tips + offset
        elif self.mode == "end":
            path = geodesic(mask, D, snap_inside(D, self.basal - offset, 3.0),
                            snap_inside(D, self.tips[0] - offset, 3.0), self.p.alpha)
            self.anchor = path[len(path) // 2] + offset
        self.start_points = {"basal": np.round(self.basal, 2).tolist(), "tips": np.round(self.tips, 2).tolist()}


def body_length(area: float, D: np.ndarray) -> float:
    """A lower bound of a long body's length, px: its area over its greatest width (2 max D)."""
    return float(area) / max(2.0 * float(D.max()), 1.0)


def _midpoint(curve):
    """The point halfway along a curve [n, 2] by arc length (curves are equally spaced)."""
    return curve[len(curve) // 2].copy()


def _inside(box, window, shape) -> bool:
    """The body's box lies inside the search window (or the window reaches the frame edge there)."""
    H, W = shape
    return all((b > w or w == 0) for b, w in ((box[0], window[0]), (box[1], window[1]))) and \
        all((b < w or w == e) for b, w, e in ((box[2], window[2], W), (box[3], window[3], H)))


def automatic_start(mask, D, arms, alpha, mode, given_basal=None):
    """First-frame basal point, basal anchor and tips with no clicks.

    One arm: the two ends of the longest geodesic path through the body (the farthest point, in
    travel time, from the farthest point from the deepest point); the thicker end is the basal
    end (a fish's head). Several arms: the basal point at the maximum of D, the tips at the ``arms``
    highest well-separated maxima of the travel time from it, numbered clockwise from the top.

    Returns (basal [2], anchor [2], tips [arms, 2]) in the coordinates of ``mask``.
    """
    deepest = argmax_in(D, mask)
    if arms > 1 or given_basal is not None:
        basal = deepest if given_basal is None else given_basal
        T = travel_time(mask, D, basal, alpha)
        tips = farthest_tips(T, mask, arms, min_separation=max(2.0 * float(D.max()), 5.0), source_xy=basal)
        if tips is None:
            raise InputError(f"automatic start found fewer than {arms} separate arm ends in the first frame; "
                             "give --basal and --tip points, or fewer --arms")
        return basal, basal, tips
    # the ends by unit speed (alpha 0: geodesic length inside the body), so that a thin side branch
    # such as a fin, slow at speed exp(alpha D), is not taken for an end of the body
    end_a = argmax_in(travel_time(mask, D, deepest, 0.0), mask)
    end_b = argmax_in(travel_time(mask, D, end_a, 0.0), mask)
    path = geodesic(mask, D, end_a, end_b, alpha)  # from end_b to end_a
    # the raw maxima of T can sit anywhere on a round end's rim: move both to the extreme points
    path = bt.refine_end(bt.refine_end(path, D, 0.5)[::-1], D, 0.5)[::-1]
    end_a, end_b = path[-1], path[0]
    depth = D[np.clip(path[:, 1].round().astype(int), 0, D.shape[0] - 1),
              np.clip(path[:, 0].round().astype(int), 0, D.shape[1] - 1)]
    fifth = max(1, len(path) // 5)
    b_is_thicker = depth[:fifth].mean() > depth[-fifth:].mean()
    basal_end, tip_end = (end_b, end_a) if b_is_thicker else (end_a, end_b)
    if mode == "end":
        return basal_end, path[len(path) // 2], tip_end[None]
    anchor = anchor_point(D, np.ascontiguousarray(path if b_is_thicker else path[::-1]))
    return anchor, anchor, tip_end[None]


def geodesic(mask, D, source, start, alpha):
    """The minimal path [n, 2] (x, y) from ``start`` to ``source`` through the body (eq. 3)."""
    T = extend_outside(travel_time(mask, D, source, alpha), mask)
    path, _ = bt.descend(T, start[0], start[1], source[0], source[1], 0.5, 1.0, int(8 * sum(mask.shape)), 40)
    return np.vstack((path, source))


def anchor_point(D, curve):
    """A point on ``curve`` [n, 2] a little way in from its first end, where the ridge is well defined."""
    j, _ = bt._ridge_join(D, np.ascontiguousarray(curve))
    return curve[max(j, 1)] if j >= 0 else curve[len(curve) // 10]


# -- the video loop ------------------------------------------------------------------------------

def skeletonize_video(source, outdir, params: SkeletonParams | None = None, progress: bool = True,
                      preview: bool = True, workers: int = 1) -> Path:
    """Skeletonize every frame of ``source`` (video, image folder, TIFF, image) into ``outdir``.

    Writes skeleton.npz, frames.csv and preview.png (docs/formats.md) and returns the npz path.
    If a frame raises an unexpected error, what was computed so far is still written.

    A KeyboardInterrupt (Ctrl-C; ``sss`` turns SIGTERM into one) also ends with skeleton.npz holding
    every frame computed, marked ``complete: false``, and is then raised again.

    With ``workers`` > 1 a long video is cut into that many consecutive chunks tracked in parallel
    processes (the fast-marching solver holds the GIL) and stitched with arm identity and
    orientation kept across every seam (see :mod:`sss.parallel`).
    """
    params = params or SkeletonParams()
    frames = open_frames(source, params.roi, params.frames, params.channel)
    if params.resolved_mode() == "track":
        read_track(params.basal_track, params.track_point, params.track_min_confidence)  # fail early
    background = _background_model(params, source)
    from .parallel import chunk_ranges, remove_stale_chunks, track_parallel  # it imports this module

    remove_stale_chunks(outdir)
    ranges = chunk_ranges(frames, workers)
    if len(ranges) == 1:
        return _track_range(source, params, frames.start, frames.stop, outdir, background,
                            progress=progress, preview=preview, final=True)["path"]
    return track_parallel(source, params, ranges, outdir, background, progress, preview, frames.fps)


def _track_range(source, params, start, stop, outdir, background, progress=True, preview=True,
                 final=False, counter=None, should_stop=None):
    """Track frames [start, stop) into ``outdir``; returns a summary dict (params, records, raw, dir,
    complete, error).

    ``final``: write skeleton.npz, also when an error or a KeyboardInterrupt stops the run (raised
    after writing). Otherwise (a chunk of a parallel run) keep the raw curves and the records, and
    return what was computed with the exception that stopped it in ``error``. ``should_stop()`` is
    asked before every frame: True ends the range early (``complete`` false).
    """
    from tqdm import tqdm

    from .output import SkeletonWriter

    params = SkeletonParams.from_dict({**asdict(params), "frames": (start, stop)})
    frames = open_frames(source, params.roi, params.frames, frame_channel(params))
    masks = MaskReader(params.masks, frames, params) if params.masks else None
    track = read_track(params.basal_track, params.track_point, params.track_min_confidence) \
        if params.resolved_mode() == "track" else None
    tracker = Tracker(params, track)
    tracker.background = background
    writer = SkeletonWriter(outdir, params.arms, params.n_points)
    first, complete, error = None, False, None
    try:
        bar = tqdm(frames.with_damaged(), total=len(frames), unit="frame", mininterval=1.0, desc="skeletonize",
                   disable=not progress or len(frames) < 200)
        for index, gray in _prefetch(bar):
            if should_stop is not None and should_stop():
                break
            tick = time.perf_counter()
            # a frame in the source that does not decode keeps its row (and the numbering)
            given = None if masks is None or gray is None else masks.get(index)
            if gray is None:
                result = tracker._flagged(["decode_failed"])
            elif masks is not None and given is None:
                result = tracker._flagged(["mask_missing"])
            else:
                result = tracker(gray, index, given)
            result.ms = 1e3 * (time.perf_counter() - tick)
            writer.add(index, result)
            if first is None and gray is not None:
                first = (gray, result)
                if preview:
                    from .plots.preview import save_preview
                    save_preview(Path(outdir) / "preview.png", *first)
            if counter is not None and len(writer.records) % 25 == 0:
                with counter.get_lock():
                    counter.value += 25
        else:
            complete = True
    except BaseException as exc:
        if final:
            raise
        error = exc
    finally:
        used = asdict(params)
        used.update(tracker.start_points or {}, basal_mode=tracker.mode, polarity=tracker.polarity,
                    source=str(source), complete=complete and not frames.cut_short(), **frames.report())
        summary = {"params": used, "records": writer.records, "raw": writer.raw_path, "dir": Path(outdir),
                   "complete": complete, "error": error}
        if final:
            summary["path"] = writer.close(frames.fps, used)
        else:
            writer.close_files()
    if first is None and complete:
        summary.update(complete=False, error=InputError(f"no frame of {source} could be read in the "
                                                        f"range {start}:{stop}"))
        if final:
            raise summary["error"]
    return summary


def frame_channel(params: SkeletonParams) -> str:
    """The channel to read frames in: colour ("bgr") when a colour option needs it."""
    return "bgr" if params.colour_range or params.remove_colour else params.channel


class MaskReader:
    """External masks (a video, image folder or TIFF of binary masks, one per frame) read in step
    with the frames: ``get(index)`` is the mask of frame ``index`` (None when the masks end first)."""

    def __init__(self, path, frames, params: SkeletonParams):
        self.source = open_frames(path, params.roi, (frames.start, frames.stop))
        if self.source.shape != tuple(frames.shape[:2]):
            raise InputError(f"the masks in {path} are {self.source.shape[1]}x{self.source.shape[0]} px but the "
                             f"frames are {frames.shape[1]}x{frames.shape[0]}; give one mask per frame, same size")
        self.stream = iter(self.source)
        self.current = (-1, None)

    def get(self, index: int):
        while self.current[0] < index:
            self.current = next(self.stream, (np.inf, None))
        return self.current[1] if self.current[0] == index else None


def _background_model(params: SkeletonParams, source):
    """The background model of ``params.background`` (None for "none"): a median image or MOG2 primed
    on 50 frames spread over the video, or the user's background image."""
    if params.background == "none":
        return None
    frames = open_frames(source, params.roi, params.frames, params.channel)
    if params.background not in ("median", "mog2"):
        return MedianBackground.from_file(params.background, frames.shape)
    count = min(len(frames), 10**6)
    picks = np.unique(np.linspace(frames.start, frames.start + count - 1, 50).astype(int))
    sample = [gray for pick in picks
              for _, gray in open_frames(source, params.roi, (pick, pick + 1), params.channel)]
    return MedianBackground(sample) if params.background == "median" else Mog2Background(sample)


def _prefetch(iterable, depth: int = 8):
    """Iterate in a background thread, so decoding (OpenCV releases the GIL) overlaps the solve."""
    import queue
    import threading

    q: queue.Queue = queue.Queue(maxsize=depth)
    done, stop = object(), threading.Event()

    def worker():
        try:
            for item in iterable:
                if stop.is_set():
                    return
                q.put(item)
        except BaseException as exc:  # handed to the consumer
            q.put(exc)
        q.put(done)

    thread = threading.Thread(target=worker, daemon=True)
    thread.start()
    try:
        while (item := q.get()) is not done:
            if isinstance(item, BaseException):
                raise item
            yield item
    finally:
        stop.set()
        while thread.is_alive():  # let the reader see the stop and release the video
            try:
                q.get(timeout=0.1)
            except queue.Empty:
                pass
