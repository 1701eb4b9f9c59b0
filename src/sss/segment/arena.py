"""The arena: the region(s) of the frame the animals live in (a dish, the wells of a plate, a tank).

Everything outside the arena is never body: the dark rim of a dish, the dark outside, the plastic
between the wells of a plate. ``find_arena`` finds it from one grey frame (``find_arena_in`` from a
median of a few, which also wipes out the moving animals); ``arena_from_include`` builds one from the
user's rectangles and polygons. ``draw_arena`` outlines it for previews.

The arena is a bright floor lit from below or above (bright-field, as in every recording this
project handles): the floor is the bright class of an Otsu threshold of a downsampled, blurred frame,
each part of it grown down to the wall's steep step where light falling off across the floor put its
dim side in the dark class (:func:`_floor`); each large bright connected component, its holes (the
animals) filled and notches closed, is a candidate region. One candidate is a ``dish`` (round) or a
``tank`` (rectangular); several of about the same size, laid out on a grid, are ``wells``; no bright
floor with a dark outside is ``frame`` (the whole frame is the arena); one bright part about a well's
size that is no well (a lit patch of the outside) is left out of a plate whose other wells lie on a
grid. Each region is shrunk ``margin`` px inside the floor's edge so that the dark wall is never
inside it.

It depends on numpy and OpenCV only; the regions and their geometry are :mod:`.arena_regions`.
"""

from __future__ import annotations

import cv2
import numpy as np

from ..errors import InputError
from .arena_regions import (
    SHIFT,
    Arena,
    Region,
    as_gray,
    candidate,
    circle_beyond_frame,
    filled_component,
    fixed_point,
    frame_arena,
    otsu_split,
    outline_bbox,
    region_of_component,
    well_grid,
)

KINDS = ("dish", "wells", "tank", "frame", "include")

# The frame is analysed with its long side at most this many px: enough to separate the wells of a
# 96-well plate filmed at 1024 px (walls ~10 px wide there, ~5 px here), small enough to take a few
# ms. The regions' outlines are mapped back to full resolution (about 1 full-resolution px of error).
WORK_SIZE = 512

# Otsu's effectiveness (between-class / total variance) of the grey-level histogram. A unimodal
# histogram cannot exceed 0.75 (a uniform one gives 0.75, a normal one 2/pi = 0.64), so a plain
# background (with a few dark animals on it) stays below (0.49-0.69 on the open floors of the animal
# grid, the shared recordings and a strongly vignetted floor); a bright floor against a dark outside is
# two well separated modes and scores close to 1 (0.90 on the real dish recording), less where light
# falls unevenly across the floor and spreads its mode (0.82 on the planarians' dish, 0.80 on a
# dish under a lamp whose light falls by 60 %). Just above the unimodal bound.
MIN_BIMODALITY = 0.77

# A region of the arena must be large enough to hold an animal: bright components under this
# fraction of the frame are dirt, reflections, highlights on a wall.
MIN_REGION_FRACTION = 0.002

# The wells of one plate have the same size: components smaller than this fraction of the largest
# are not wells of that plate (a highlight, a well cut by the image border to a sliver).
MIN_WELL_RATIO = 0.4

# The walls of one arena (one plate, one dish, one tank) are alike, and so is the sharpness of the
# floor's edge on them: a part of the bright class whose grown edge is more than this many times as
# wide as the sharpest part's is a lit patch of the outside that grew over its light's fade, not a
# floor up to a wall (lamp-lit plates: the wells' edges 3.6-4.4 working px wide, a lit patch between
# them 9.7-11.8; one arena's sharpest and softest wall differ by 1.2x).
WALL_ALIKE = 2.0

# When the regions (filled and closed) leave less than this fraction of the frame outside, there is
# no arena: a real one's outside is far larger (a dish inscribed in the frame leaves 21 %), and what
# remains is dark animals or dirt that touch the image border.
MAX_OUTSIDE_FOR_FRAME = 0.02

# Default shrink inside the floor's edge, full-resolution px: the dark wall's blurred edge on the real
# dish recording (1024 px) spans about 7 px from floor to wall; the threshold boundary lies near its
# middle, so 4 px inward clears the wall. Regions are also drawn from a working-scale outline, which
# moves their edge by up to half a working pixel more inward.
DEFAULT_MARGIN = 4.0


# -- finding the arena ------------------------------------------------------------------------------

def find_arena(gray: np.ndarray, margin: float = DEFAULT_MARGIN) -> Arena:
    """The arena in one grey frame (uint8 [H, W]; colour and other dtypes are converted).

    ``margin``: px by which every region is shrunk inside the floor's edge (the wall stays out).
    """
    gray = as_gray(gray)
    return _find(_downsample(gray), gray.shape, margin)


def _downsample(gray: np.ndarray) -> np.ndarray:
    """The frame at working scale (long side at most WORK_SIZE px), by area averaging."""
    H, W = gray.shape
    scale = min(1.0, WORK_SIZE / max(H, W))
    if scale == 1.0:
        return gray
    return cv2.resize(gray, (max(1, round(W * scale)), max(1, round(H * scale))), interpolation=cv2.INTER_AREA)


def _find(small: np.ndarray, shape, margin: float) -> Arena:
    """The arena of a frame of ``shape`` (H, W) from its working-scale version ``small``."""
    H, W = shape
    if min(H, W) < 16:  # too small to hold a dish and an animal: nothing to look for
        return frame_arena((H, W), 0.0)
    # Pixel noise (and the animals' fine detail) out: INTER_AREA has averaged 1/scale^2 pixels, a
    # Gaussian of one working pixel averages a few more. Walls and rims are much wider than that.
    small = cv2.GaussianBlur(small, (0, 0), 1.0)
    sy, sx = small.shape[0] / H, small.shape[1] / W  # exact per-axis scales after rounding

    threshold, bimodality = otsu_split(small)
    if bimodality < MIN_BIMODALITY:
        return frame_arena((H, W), bimodality)
    bright = _floor(small, threshold)

    _, labels, stats, _ = cv2.connectedComponentsWithStats(bright, connectivity=8)
    min_area = MIN_REGION_FRACTION * small.size
    order = [i for i in np.argsort(-stats[1:, cv2.CC_STAT_AREA]) + 1 if stats[i, cv2.CC_STAT_AREA] >= min_area]
    if not order:
        return frame_arena((H, W), bimodality)

    candidates = []
    for i in order:
        x, y, w, h = stats[i, :4]
        filled = filled_component(labels, i, (x, y, w, h), small.shape)
        if filled is None:
            continue
        candidates.append(filled)
    if not candidates:
        return frame_arena((H, W), bimodality)
    areas = np.array([c["area"] for c in candidates], float)
    largest = int(np.argmax(areas))
    covered = np.zeros(small.shape, bool)
    for c in candidates:
        x, y, w, h = c["box"]
        covered[y:y + h, x:x + w] |= c["mask"]
    if covered.mean() >= 1.0 - MAX_OUTSIDE_FOR_FRAME:
        big = candidates[largest]
        if big["unclosed"] is None or not circle_beyond_frame(*big["unclosed"], small.shape):
            return frame_arena((H, W), bimodality)
        # a dish larger than the view: its dark corners are the outside (not closed away)
        candidates = [candidate(*big["unclosed"])]
        areas = np.array([candidates[0]["area"]])
        largest = 0

    wells, grid = _plate([c for c in candidates if c["area"] >= MIN_WELL_RATIO * areas[largest]])
    if grid is None:
        wells = [candidates[largest]]

    regions = []
    for c in wells:
        region = region_of_component(c, small.shape, (sx, sy), (H, W), margin)
        if region is not None:
            regions.append(region)
    if not regions:
        return frame_arena((H, W), bimodality)
    if len(regions) >= 2:
        kind = "wells"
    else:
        kind = "dish" if regions[0].shape == "disc" else "tank"
        grid = None
    return Arena(kind, (H, W), tuple(regions), grid, float(bimodality), float(margin))


def _plate(wells: list) -> tuple[list, tuple | None]:
    """(the wells numbered row by row, left to right; the grid (rows, cols)) of the candidate regions
    ``wells`` that lie on a regular grid (:func:`well_grid`), or (``wells``, None) when they do not.
    One candidate that is no well of the plate (a lit patch of the outside, a reflection about a
    well's size) is left out when the others lie on a grid: those farthest from the wells' median area
    are tried first."""
    if len(wells) < 2:
        return wells, None
    tries = [wells]
    if len(wells) >= 4:  # (any two or three centres lie on some grid: leave one out of four or more)
        median_area = np.median([c["area"] for c in wells])
        odd_first = sorted(wells, key=lambda c: -abs(np.log(c["area"] / median_area)))
        tries += [[c for c in wells if c is not odd] for odd in odd_first]
    for kept in tries:
        found = well_grid([c["centroid"] for c in kept], np.median([c["diameter"] for c in kept]))
        if found is not None:
            rows = found[1]
            order = sorted(range(len(kept)), key=lambda k: (rows[k], kept[k]["centroid"][0]))
            return [kept[k] for k in order], found[0]
    return wells, None


def _floor(small: np.ndarray, threshold: float) -> np.ndarray:
    """uint8 0/1 [h, w]: the bright floor of the blurred working frame ``small``, whose Otsu split
    is at ``threshold``: each part of the bright class grown over the darker pixels it reaches before
    the outside does, up to the wall's steepest edge, never into another part.

    One grey level cannot bound a floor whose light falls off across it (a lamp to one side,
    vignetting): its dim side is then as dark as a lit part of the outside, and Otsu's split cuts it
    off. Pixels darker than the dark class's median are surely outside; the pixels between them and
    the bright class are flooded from both (OpenCV's watershed, in the order of the grey step to a
    flooded neighbour), so floor and outside meet on the wall's steepest edge whatever its grey
    level. A part keeps what it grew only in stretches deeper than its edge is wide (:func:`_deep`),
    and a lit part of the outside, which grows over its light's fade to an edge as soft as that fade,
    keeps nothing: the walls of one arena are alike, so a part whose grown edge is more than
    WALL_ALIKE times as wide as the sharpest one's (:func:`_edge_widths`) keeps its Otsu pixels only.
    The parts stay apart where they meet (a thin wall between two wells, which Otsu's split parts): a
    pixel beside another part's is left out."""
    _, parts = cv2.connectedComponents((small > threshold).astype(np.uint8), connectivity=8, ltype=cv2.CV_32S)
    parts[parts > 0] += 1
    outside = float(np.median(small[small <= threshold]))
    grown = parts.copy()
    grown[small <= outside] = 1
    # padded by a pixel: OpenCV's watershed marks the image's outermost pixels as boundaries (-1)
    grown = cv2.copyMakeBorder(grown, 1, 1, 1, 1, cv2.BORDER_REPLICATE)
    cv2.watershed(cv2.cvtColor(cv2.copyMakeBorder(small, 1, 1, 1, 1, cv2.BORDER_REPLICATE), cv2.COLOR_GRAY2BGR),
                  grown)  # -1 where regions meet
    grown = np.where(grown[1:-1, 1:-1] >= 2, grown[1:-1, 1:-1], 0)
    widths = _edge_widths(small, grown, outside)
    finite = widths[np.isfinite(widths)]
    soft = ~(widths <= WALL_ALIKE * finite.min()) if finite.size else np.ones(len(widths), bool)
    grown = np.where(_deep(grown, parts, np.where(soft, np.inf, widths)), grown, parts)
    return ((grown > 0) & _apart(grown, 3)).astype(np.uint8)


def _apart(grown, size: int) -> np.ndarray:
    """bool [h, w]: the pixels of the labels ``grown`` (0: none) with no other label (0 aside) in the
    ``size`` x ``size`` square around them."""
    labels = grown.astype(np.float32)  # exact in float32 (< 2^24 labels)
    square = np.ones((size, size), np.uint8)
    return (cv2.dilate(labels, square) == labels) & \
        (cv2.erode(np.where(grown > 0, labels, np.float32(2 ** 24)), square) == labels)


def _deep(grown, parts, widths) -> np.ndarray:
    """bool [h, w]: the pixels that each part grew over (``grown`` != ``parts``, both labels) in
    stretches thicker than the width of its edge (``widths``, per label; inf: none kept).

    Where Otsu's level lies on a wall, the flooding only moves the edge by a pixel or two, from
    that level to the same wall's steepest step; a floor cut off by Otsu's level (its dim side) is a
    stretch many px deep. Only the latter is taken, so that a well-lit arena is what Otsu's split
    gives."""
    new = ((grown != parts) & (grown > 0)).astype(np.uint8)
    count, stretch = cv2.connectedComponents(new, connectivity=8, ltype=cv2.CV_32S)
    inside = new > 0
    depth, owner = np.zeros(count), np.zeros(count, np.int64)
    np.maximum.at(depth, stretch[inside], cv2.distanceTransform(new, cv2.DIST_L2, 5)[inside])
    owner[stretch[inside]] = grown[inside]
    keep = 2 * depth > widths[owner]
    keep[0] = False
    return keep[stretch]


def _edge_widths(small, grown, outside) -> np.ndarray:
    """float [labels]: the width, working px, over which each large part of ``grown`` (labels >= 2,
    0 elsewhere) rises from the ``outside`` grey level to its own mean level, on its edge with the
    outside (not beside another part, nor on the image border): 8 x the rise over the mean Sobel
    slope there (a linear ramp of width w has a Sobel slope of 8 x rise / w). inf for small parts
    (under MIN_REGION_FRACTION of the frame) and parts with no such edge."""
    n = int(grown.max()) + 1
    by_outside = cv2.dilate((grown == 0).astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    edge = (grown > 0) & _apart(grown, 5) & by_outside
    edge[0, :] = edge[-1, :] = edge[:, 0] = edge[:, -1] = False
    level = small.astype(np.float32)
    slope = np.hypot(cv2.Sobel(level, cv2.CV_32F, 1, 0), cv2.Sobel(level, cv2.CV_32F, 0, 1))
    area = np.bincount(grown.ravel(), minlength=n)
    mean = np.bincount(grown.ravel(), weights=level.ravel(), minlength=n) / np.maximum(area, 1)
    on_edge = np.bincount(grown[edge], minlength=n)
    steep = np.bincount(grown[edge], weights=slope[edge], minlength=n) / np.maximum(on_edge, 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        widths = 8.0 * (mean - outside) / steep
    widths[(area < MIN_REGION_FRACTION * small.size) | (on_edge == 0) | ~(widths > 0)] = np.inf
    return widths


def find_arena_in(frames, margin: float = DEFAULT_MARGIN, max_frames: int = 9) -> Arena:
    """The arena in the pixelwise median of ``frames`` (a list of grey or colour frames; at most
    ``max_frames`` of them, spread evenly, are used). The median keeps the still floor and walls and
    drops animals that move, so they neither cut the floor nor count as outside."""
    frames = list(frames)
    if not frames:
        raise InputError("find_arena_in needs at least one frame")
    if len(frames) > max_frames:
        frames = [frames[i] for i in np.linspace(0, len(frames) - 1, max_frames).round().astype(int)]
    grays = [as_gray(f) for f in frames]
    if any(g.shape != grays[0].shape for g in grays):
        raise InputError("find_arena_in: the frames differ in size: "
                         + ", ".join(sorted({f"{g.shape[1]}x{g.shape[0]}" for g in grays})))
    # the median at working scale: the same arena as at full scale (area averaging commutes with the
    # still floor and walls), at a fraction of the cost
    smalls = [_downsample(g) for g in grays]
    median = smalls[0] if len(smalls) == 1 else np.median(np.stack(smalls), axis=0).round().astype(np.uint8)
    return _find(median, grays[0].shape, margin)


def arena_from_include(shape, include) -> Arena:
    """An arena of the user's regions, each one region: ``include`` is a list of rectangles
    [x, y, w, h] (pixel centres x .. x + w - 1, as ``include`` elsewhere in SSS) and polygons
    [[x, y], [x, y], [x, y], ...] (a single rectangle [x, y, w, h] is accepted too). Regions are
    clipped to the frame of ``shape`` (H, W, ...)."""
    H, W = int(shape[0]), int(shape[1])
    if include is None or (hasattr(include, "__len__") and len(include) == 0):
        raise InputError("include is empty: give rectangles [x, y, w, h] or polygons [[x, y], ...]")
    items = list(include)
    if len(items) == 4 and all(np.isscalar(v) for v in items):
        items = [items]  # one rectangle
    regions = []
    for k, item in enumerate(items):
        try:
            points = np.asarray(item, float)
        except (TypeError, ValueError):
            raise InputError(f"include[{k}] = {item!r} is neither a rectangle [x, y, w, h] "
                             "nor a polygon [[x, y], ...]") from None
        if points.ndim == 1 and points.size == 4:
            x, y, w, h = points
            if w <= 0 or h <= 0:
                raise InputError(f"include[{k}] = {item!r}: a rectangle needs positive width and height")
            points = np.array([[x, y], [x + w - 1, y], [x + w - 1, y + h - 1], [x, y + h - 1]])
            kind = "rect"
        elif points.ndim == 2 and points.shape[1] == 2 and len(points) >= 3:
            kind = "polygon"
        else:
            raise InputError(f"include[{k}] = {item!r} is neither a rectangle [x, y, w, h] "
                             "nor a polygon of at least 3 points [[x, y], ...]")
        if not np.isfinite(points).all():
            raise InputError(f"include[{k}] = {item!r} has a coordinate that is not a number")
        if np.abs(points).max() > 1e6:
            raise InputError(f"include[{k}] = {item!r} lies far outside the {W}x{H} frame")
        bbox = outline_bbox(points, (H, W))  # the part inside the frame
        if bbox is None:
            raise InputError(f"include[{k}] = {item!r} lies outside the {W}x{H} frame")
        regions.append(Region(points, kind, bbox=bbox))
    return Arena("include", (H, W), tuple(regions))


# -- drawing ----------------------------------------------------------------------------------------

_COLOURS = [(0, 200, 255), (255, 160, 0), (80, 220, 80), (255, 80, 200), (80, 80, 255), (200, 200, 0)]


def draw_arena(image: np.ndarray, arena: Arena, dim: float = 0.5) -> np.ndarray:
    """A BGR copy of ``image`` (grey or BGR) with the arena outlined: each region's outline in its
    own colour and numbered, the fitted circle of a dish or well thin, and the outside darkened to
    ``dim`` of its brightness (what the arena excludes)."""
    out = image.copy() if image.ndim == 3 else cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
    if out.dtype != np.uint8:
        out = as_gray(out[..., 0] if out.ndim == 3 else out)
        out = cv2.cvtColor(out, cv2.COLOR_GRAY2BGR)
    H, W = out.shape[:2]
    if arena.kind != "frame" and dim < 1.0:
        outside = ~arena.mask((H, W))
        out[outside] = (out[outside] * dim).astype(np.uint8)
    thick = max(1, round(max(H, W) / 400))  # visible on a 1024 px preview, not crude on a 200 px one
    for i, region in enumerate(arena.regions):
        colour = _COLOURS[i % len(_COLOURS)]
        cv2.polylines(out, [fixed_point(region.outline)], True, colour, thick, cv2.LINE_AA, SHIFT)
        if region.circle is not None:
            cx, cy, r = region.circle
            cv2.circle(out, fixed_point(np.array([cx, cy])).tolist(), round(r * 2 ** SHIFT), colour,
                       max(1, thick // 2), cv2.LINE_AA, SHIFT)
        x, y, w, h = region.bbox
        label = f"{arena.kind} {i}" if len(arena.regions) > 1 else arena.kind
        size = 0.4 * thick
        (tw, th), _ = cv2.getTextSize(label, cv2.FONT_HERSHEY_SIMPLEX, size, thick)
        cx, cy = x + w / 2, y + h / 2
        org = (int(np.clip(cx - tw / 2, 0, W - tw)), int(np.clip(cy + th / 2, th, H - 1)))
        cv2.putText(out, label, org, cv2.FONT_HERSHEY_SIMPLEX, size, colour, thick, cv2.LINE_AA)
    return out


# -- helpers ----------------------------------------------------------------------------------------


