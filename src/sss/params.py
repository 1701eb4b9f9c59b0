"""SkeletonParams: every parameter of the skeletonizer, its default, its bounds and its validation.

The paper's symbols are in brackets in the docstring of :class:`SkeletonParams`; ``config/schema.yaml``
holds the same keys for the workflow. Everything below the command line and the workflow takes its
settings from one of these.
"""
from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from .errors import InputError

#: suffixes of single images (a background image, the frames of an image folder)
IMAGE_SUFFIXES = {".png", ".tif", ".tiff", ".jpg", ".jpeg", ".bmp", ".pgm"}

#: grey-level methods of :func:`sss.segment.foreground` besides a fixed level
METHODS = ("otsu", "triangle", "hysteresis", "adaptive")
#: the values of ``threshold`` besides a grey level: a method, or "auto" (one chosen per video)
THRESHOLDS = ("auto",) + METHODS

#: where the animals may be: found when there are several ("auto"), always, or never
ARENAS = ("auto", "find", "none")

#: how the tip's faint end is traced besides against a floor image file (:mod:`sss.track.faint_end`)
FAINT_ENDS = ("auto", "floor", "off")
#: the background models by name (or the path of a background image)
BACKGROUNDS = ("none", "median", "mog2", "temporal", "light")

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
        SLEAP analysis HDF5 (see :func:`sss.io.tracks.read_track`).
    track_point : the keypoint of a DeepLabCut/SLEAP basal track (None: the file's only keypoint).
    track_min_confidence : track entries with a lower confidence count as missing.
    threshold : "auto" (hysteresis, or the adaptive threshold of a lightly blurred frame where the
        masks say hysteresis misses part of the body, chosen on frames with a body spread over the recording:
        :mod:`sss.segment.choose`), a grey level, "otsu", "triangle", "hysteresis" (a strict core plus
        every faint part connected to it that stands out from the background's noise) or "adaptive"
        (a local threshold for uneven light); see :func:`sss.segment.foreground`.
    noise_sigmas : hysteresis / adaptive: robust standard deviations of the background's noise a faint
        body pixel must stand out by (the core twice as many); also the contrast a body needs.
    adaptive_block : adaptive: side of the local window, px (odd); left at its default, ``threshold: auto``
        widens its sensitive candidate's to 7 of the body's greatest half-widths where 51 px splits the body.
    presmooth : standard deviation, px, of a Gaussian blur of the grey frame before segmentation (joins
        a dithered or grainy faint part, e.g. a GIF's thin tentacles); 0 = off.
    polarity : "auto", "dark" (body darker than background) or "bright".
    background : "none", "median" (median image of frames spread over the video), "mog2" (OpenCV's
        adaptive mixture model, primed on those frames), "temporal" (the floor seen through animals
        that rest: a percentile over time on the floor's side), "light" (the floor's uneven light alone:
        a wide spatial median of the median frame, :class:`sss.segment.background.LightBackground`;
        chosen by ``animals: auto`` where the count on the frames less their light finds a body that
        the frames show none of, or several animals that the frames' count misses:
        :func:`sss.run.driver.light_counts_more`) or the path of a background image file.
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
    epsilon : search radius for s(t) and d^n(t) around their previous positions, px: the least one;
        each end's disc grows with its own recent steps (:mod:`sss.track.motion`). Left at its default,
        at most half the body's length surveyed over the recording (:mod:`sss.run.survey`).
    frames : (start, stop) frame range, or None for all.
    roi : (x, y, w, h) region of interest, or None.
    channel : "auto" (the grey level, or the colour channel in which the body stands out twice as much:
        :mod:`sss.segment.channel`), "gray", "blue", "green" or "red".
    min_area : smallest body, px; smaller components are specks (and, once the body is known,
        components under a quarter of its recent area).
    max_length_change : flag a curve whose length differs from the median of the last 9 good frames by
        more than this fraction (a sudden change: an end lost or a coil; slow growth passes).
    max_tip_jump : flag a tip that moved more than this many px since the previous frame (None: half
        the body's recent length, at least epsilon; the whole length where the body's basal third held
        still, as a head-fixed larva's, whose tail tip may swing that far).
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
    animals : how many animals (bodies, each with ``arms`` curves) the frame holds, or "auto": counted
        on frames spread over the recording, several when the count is certain (the same on three
        quarters of the frames), else one (:func:`sss.track.count.count_animals`); one
        body when start points, a basal track or masks are given. 1 is the single body of the paper
        (see :mod:`sss.track.animals`).
    arena : "auto" (found in frames spread over the recording; for one body only a dish, a tank or
        wells with a dark outside limit where it may be), "find"
        (always found) or "none"; everything outside the arena is never body, and a plate's wells (or
        several ``include`` regions) hold one animal each (:mod:`sss.segment.arena`).
    faint_ends : the tip end (mode "end": a fish's tail) continued along its faint end, traced against
        the floor seen through the animals (:mod:`sss.track.faint_end`): "auto" (when ``threshold:
        auto`` finds faint body beyond the strict mask, in a video of 10 frames or more), "floor"
        (always: the video's temporal floor), "off", or the path of an image of the empty floor.
    faint_check : not a setting: the floor image an untraced mask's tip end is checked against
        (``faint_extension``), set by the run when ``faint_ends`` is "auto" and nothing is traced.
    second_look : not a setting: set by ``threshold: auto`` where it chose the strict mask; a frame
        whose mask misses a faint part of the body is tracked again on the sensitive candidate's mask
        (:mod:`sss.track.second_look`).
    body_area : not a setting: the area, px, of a body of this recording, surveyed by the run over
        the whole recording (:mod:`sss.run.survey`); the automatic start waits for a body between half
        and twice as large (``not_the_body``). None: the start takes the first body.
    """

    arms: int = 1
    basal: tuple[float, float] | None = None
    tips: list[tuple[float, float]] | None = None
    basal_mode: str = "auto"
    basal_track: str | None = None
    track_point: str | None = None
    track_min_confidence: float = 0.5
    threshold: float | str = "auto"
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
    channel: str = "auto"
    min_area: int = 50
    max_length_change: float = 0.25
    max_tip_jump: float | None = None
    max_area_change: float = 0.35
    max_extension: float = 0.1
    max_hole_fraction: float = 0.02
    stop_distance: float = 2.0
    fmm_order: int = 2
    refine_ends: bool = True
    animals: int | str = "auto"
    arena: str = "auto"
    faint_ends: str = "auto"
    faint_check: str | None = None
    second_look: bool = False
    body_area: float | None = None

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
        need(self.background in BACKGROUNDS or (isinstance(self.background, str) and
             Path(self.background).suffix.lower() in IMAGE_SUFFIXES), "background",
             "must be none, median, mog2, temporal, light or the path of a background image (png, tif, jpg, bmp)")
        need(self.faint_ends in FAINT_ENDS or (isinstance(self.faint_ends, str) and
             Path(self.faint_ends).suffix.lower() in IMAGE_SUFFIXES), "faint_ends",
             f"must be {', '.join(FAINT_ENDS)} or the path of an image of the empty floor (png, tif, jpg, bmp)")
        for name in ("refine_ends", "second_look"):
            need(isinstance(getattr(self, name), (bool, np.bool_)), name, "must be true or false")
        need(self.faint_check is None or (isinstance(self.faint_check, str) and
             Path(self.faint_check).suffix.lower() in IMAGE_SUFFIXES), "faint_check", "must be the path of an image")
        need(self.body_area is None or (_is_number(self.body_area) and self.body_area > 0), "body_area",
             "must be a positive number of px or null")
        need(self.threshold in THRESHOLDS or (_is_number(self.threshold) and 0 <= self.threshold <= 255),
             "threshold", f"must be {', '.join(repr(m) for m in THRESHOLDS)} or a grey level in [0, 255]")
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
        need(self.animals == "auto" or (_is_int(self.animals) and 1 <= self.animals <= 1000), "animals",
             "must be an integer in [1, 1000] or auto (counted over the recording)")
        need(self.arena in ARENAS, "arena", f"must be one of {', '.join(ARENAS)}")
        need(self.animals in (1, "auto") or not self.one_body_given(), "animals",
             "several animals start automatically: leave out basal, tips, basal_track and masks")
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

    def one_body_given(self) -> bool:
        """Start points, a basal track or masks are given: they are one body's."""
        return self.basal is not None or self.tips is not None or self.basal_mode == "track" or self.masks is not None

    def several_animals(self) -> bool:
        """The run tracks animals (an arena, identities, an animal axis in the files), not one body: a
        count of 2 or more, or ``arena: find`` (``animals: auto`` is counted first)."""
        return (self.animals != "auto" and self.animals > 1) or self.arena == "find"

    def resolved_mode(self) -> str:
        if self.basal_mode != "auto":
            return self.basal_mode
        return "end" if self.arms == 1 else "max-distance"

    @classmethod
    def from_dict(cls, values: dict) -> "SkeletonParams":
        """Build from a dict (a config entry, a JSON blob); unknown keys are an error. Lists of a
        YAML or JSON file become the tuples of basal, tips, frames and roi."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise InputError(f"unknown skeletonize parameter(s): {', '.join(unknown)}; known: {', '.join(sorted(known))}")
        values = dict(values)
        for key in ("basal", "frames", "roi"):
            if isinstance(values.get(key), list):
                values[key] = tuple(values[key])
        if isinstance(values.get("tips"), list):
            values["tips"] = [tuple(t) if isinstance(t, list) else t for t in values["tips"]]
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
