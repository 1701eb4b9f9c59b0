"""The arena's regions and their geometry: a region's outline and mask, the bright floor's
components, the circle and rectangle they fit, the grid of a well plate (see :mod:`sss.segment.arena`)."""
from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from ..errors import InputError
from .wall_circle import WALL_SEEN, fit_circle, seen_share, without_bulges

# An animal lying against the rim cuts a notch in the bright floor as wide as the animal; larvae and
# worms are narrower than a tenth of their dish's (or well's) radius. A closing with a disc of this
# fraction of the region's equivalent radius fills notches up to twice as wide, yet rolls freely
# along the rim (whose curvature radius is the region's radius), so adds nothing there.
CLOSING_FRACTION = 0.1


@dataclass(frozen=True)
class Region:
    """One region of an arena, in the frame's pixel coordinates (x right, y down, pixel centres).

    ``outline``: float [n, 2] (x, y) polygon of the region (inside the wall, margin applied);
    ``mask(shape)`` fills it. ``shape`` says what it looks like: "disc", "rect", "polygon" (neither, or
    given by the user) or "frame". ``circle`` (cx, cy, r) is the circle fitted to the floor's edge
    (before the margin) and ``rect`` ((cx, cy), (w, h), angle) the floor's minimum-area rectangle
    (cv2.RotatedRect; w, h count pixels), when found automatically. ``bbox`` (x, y, w, h) bounds the
    region's pixels.
    """

    outline: np.ndarray
    shape: str = "polygon"
    circle: tuple | None = None
    rect: tuple | None = None
    bbox: tuple = field(default=(0, 0, 0, 0))

    def mask(self, shape) -> np.ndarray:
        """Bool [H, W] of the region's pixels in a frame of ``shape`` (H, W, ...)."""
        out = np.zeros(tuple(shape[:2]), np.uint8)
        cv2.fillPoly(out, [fixed_point(self.outline)], 1, cv2.LINE_8, SHIFT)
        return out.view(bool)

    @property
    def area(self) -> float:
        """Area of the outline, px^2."""
        return float(abs(cv2.contourArea(self.outline.astype(np.float32))))


@dataclass(frozen=True)
class Arena:
    """Where the animals live: ``kind`` ("dish", "wells", "tank", "frame", "include"), the frame
    ``shape`` (H, W) it was found in and its ``regions`` (one per dish, well, tank or user region).
    ``grid`` (rows, cols) of a plate's wells when they lie on a regular grid; ``bimodality`` the Otsu
    effectiveness of the frame's histogram (how clearly floor and outside differ; 0 if not found
    automatically); ``margin`` the px shrink inside the wall."""

    kind: str
    shape: tuple
    regions: tuple
    grid: tuple | None = None
    bimodality: float = 0.0
    margin: float = 0.0

    def region_masks(self, shape=None) -> list[np.ndarray]:
        """One bool [H, W] mask per region (``shape`` defaults to the arena's frame shape)."""
        shape = self.shape if shape is None else shape
        return [region.mask(shape) for region in self.regions]

    def mask(self, shape=None) -> np.ndarray:
        """Bool [H, W]: the pixels inside any region."""
        shape = self.shape if shape is None else shape
        out = np.zeros(tuple(shape[:2]), np.uint8)
        cv2.fillPoly(out, [fixed_point(r.outline) for r in self.regions], 1, cv2.LINE_8, SHIFT)
        return out.view(bool)

    def labels(self, shape=None) -> np.ndarray:
        """int32 [H, W]: 1 + the region index of each pixel, 0 outside every region."""
        shape = self.shape if shape is None else shape
        out = np.zeros(tuple(shape[:2]), np.int32)
        for i, region in enumerate(self.regions):
            cv2.fillPoly(out, [fixed_point(region.outline)], i + 1, cv2.LINE_8, SHIFT)
        return out

    @property
    def bboxes(self) -> list[tuple]:
        """(x, y, w, h) per region."""
        return [region.bbox for region in self.regions]

    def region_of(self, x: float, y: float) -> int:
        """Index of the region holding the point (x, y), or -1."""
        for i, region in enumerate(self.regions):
            if cv2.pointPolygonTest(region.outline.astype(np.float32), (float(x), float(y)), False) >= 0:
                return i
        return -1


SHIFT = 4  # fixed-point bits for cv2 drawing: outlines keep 1/16 px


def fixed_point(points: np.ndarray) -> np.ndarray:
    return np.round(np.asarray(points, float) * (1 << SHIFT)).astype(np.int32)


def as_gray(image) -> np.ndarray:
    """uint8 [H, W] from a grey or colour image of any numeric dtype (others scaled min..max)."""
    if not isinstance(image, np.ndarray):
        try:
            image = np.asarray(image)
        except (TypeError, ValueError):
            raise InputError(f"the arena needs an image array, not {type(image).__name__}") from None
    if image.ndim == 3 and image.shape[2] in (3, 4):
        if image.dtype != np.uint8:
            image = image[..., :3].mean(axis=2)
        else:
            image = cv2.cvtColor(image, cv2.COLOR_BGRA2GRAY if image.shape[2] == 4 else cv2.COLOR_BGR2GRAY)
    elif image.ndim == 3 and image.shape[2] == 1:
        image = image[..., 0]
    if image.ndim != 2 or image.size == 0:
        raise InputError(f"the arena needs a grey [H, W] or colour [H, W, 3] frame, got shape {image.shape}")
    if image.dtype == np.uint8:
        return np.ascontiguousarray(image)
    if image.dtype == bool or not np.issubdtype(image.dtype, np.number):
        raise InputError(f"the arena needs a grey-level frame, got dtype {image.dtype}")
    image = image.astype(np.float64)
    if not np.isfinite(image).all():
        raise InputError("the frame has pixels that are not numbers (NaN or infinite)")
    lo, hi = float(image.min()), float(image.max())
    if hi <= lo:
        return np.zeros(image.shape, np.uint8)
    return np.round((image - lo) * (255.0 / (hi - lo))).astype(np.uint8)


def otsu_split(small: np.ndarray) -> tuple[float, float]:
    """Otsu's threshold of a uint8 image and its effectiveness (between-class / total variance)."""
    hist = cv2.calcHist([small], [0], None, [256], [0, 256]).ravel().astype(float)
    p = hist / hist.sum()
    levels = np.arange(256, dtype=float)
    omega = np.cumsum(p)
    mu = np.cumsum(p * levels)
    mu_total = mu[-1]
    total_var = float(np.sum(p * (levels - mu_total) ** 2))
    if total_var <= 0:
        return 0.0, 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        between = (mu_total * omega - mu) ** 2 / (omega * (1.0 - omega))
    between[~np.isfinite(between)] = 0.0
    t = int(np.argmax(between))
    return float(t), float(between[t] / total_var)


def filled_component(labels, i, box, shape) -> dict | None:
    """Component ``i`` (in its box, padded) with its holes filled and notches up to the closing size
    closed: mask, box (x, y, w, h) in working px, area, centroid, equivalent diameter."""
    x, y, w, h = box
    comp = (labels[y:y + h, x:x + w] == i).astype(np.uint8)
    comp = _fill(comp)  # holes (the animals, dirt on the floor) out
    area = float(np.count_nonzero(comp))
    rho = CLOSING_FRACTION * np.sqrt(area / np.pi)
    closed, (cx, cy) = close_notches(comp, (x, y), rho, shape) if rho >= 1.0 else (comp, (x, y))
    return candidate(closed, (cx, cy), unclosed=(comp, (x, y)))


def candidate(comp, origin, unclosed=None) -> dict | None:
    """The candidate region of the 0/1 mask ``comp`` at ``origin`` (working px)."""
    x, y = origin
    area = float(np.count_nonzero(comp))
    if area == 0:
        return None
    mom = cv2.moments(comp, binaryImage=True)
    return {"mask": comp.astype(bool), "box": (x, y, comp.shape[1], comp.shape[0]), "area": area,
            "centroid": (x + mom["m10"] / mom["m00"], y + mom["m01"] / mom["m00"]),
            "diameter": 2 * np.sqrt(area / np.pi), "unclosed": unclosed}


def circle_beyond_frame(comp, origin, shape) -> bool:
    """True when the 0/1 ``comp`` (at ``origin`` in a working frame of ``shape``) is a disc larger
    than the frame: its edge off the image border is one circle (residuals within 2 % of its radius,
    where an animal's outline cut by the border is no circle that size) of radius at least 40 % of
    the frame's short side (a dish filling the view, leaving only dark corners or sides)."""
    x, y = origin
    Hs, Ws = shape
    contours, _ = cv2.findContours(comp.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        return False
    edge = max(contours, key=len).reshape(-1, 2) + [x, y]
    inner = (edge[:, 0] > 0) & (edge[:, 1] > 0) & (edge[:, 0] < Ws - 1) & (edge[:, 1] < Hs - 1)
    if inner.sum() < 16:
        return False
    p = edge[inner].astype(float)
    (cx, cy, r), _, _ = fit_circle(p)
    res = np.hypot(p[:, 0] - cx, p[:, 1] - cy) - r
    return bool(r >= 0.4 * min(Hs, Ws) and np.sqrt(np.mean(res ** 2)) <= 0.02 * r)


def _fill(comp: np.ndarray) -> np.ndarray:
    """0/1 ``comp`` with its holes filled: its outer contours, drawn filled."""
    contours, _ = cv2.findContours(comp, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    out = np.zeros_like(comp)
    cv2.drawContours(out, contours, -1, 1, cv2.FILLED)
    return out


def close_notches(comp, origin, rho, shape):
    """Morphological closing of the 0/1 ``comp`` (at ``origin`` in a frame of ``shape``) with a disc
    of radius ``rho`` px, by two Euclidean distance transforms (fast for large discs). Beyond the
    image border the mask is continued as it is at the border (a floor cut by the border goes on)."""
    x, y = origin
    Hs, Ws = shape
    pad = int(np.ceil(rho)) + 1
    # grow the box by the closing radius inside the frame (the closing can add pixels there)...
    X0, Y0 = max(x - pad, 0), max(y - pad, 0)
    X1, Y1 = min(x + comp.shape[1] + pad, Ws), min(y + comp.shape[0] + pad, Hs)
    grown = np.zeros((Y1 - Y0, X1 - X0), np.uint8)
    grown[y - Y0:y - Y0 + comp.shape[0], x - X0:x - X0 + comp.shape[1]] = comp
    # ... and continue it beyond the frame's border where the box touches it
    t, b = pad if Y0 == 0 else 0, pad if Y1 == Hs else 0
    l, r = pad if X0 == 0 else 0, pad if X1 == Ws else 0
    work = cv2.copyMakeBorder(grown, t, b, l, r, cv2.BORDER_REPLICATE)
    work = cv2.copyMakeBorder(work, pad, pad, pad, pad, cv2.BORDER_CONSTANT, value=0)
    dilated = cv2.distanceTransform(1 - work, cv2.DIST_L2, cv2.DIST_MASK_5) <= rho
    closed = cv2.distanceTransform(dilated.astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_5) > rho
    closed = closed[pad + t:closed.shape[0] - pad - b, pad + l:closed.shape[1] - pad - r]
    return _fill(closed.astype(np.uint8)), (X0, Y0)


def region_of_component(c, small_shape, scales, shape, margin) -> Region | None:
    """The full-resolution Region of a filled candidate: shape fits on its edge, then the outline of
    the candidate shrunk by ``margin``."""
    sx, sy = scales
    Hs, Ws = small_shape
    H, W = shape
    x, y, w, h = c["box"]
    comp = c["mask"].astype(np.uint8)

    def to_full(p):  # working-pixel centres -> full-resolution pixel centres
        p = np.asarray(p, float).reshape(-1, 2)
        return np.column_stack([(p[:, 0] + x + 0.5) / sx - 0.5, (p[:, 1] + y + 0.5) / sy - 0.5])

    contours, _ = cv2.findContours(comp, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    edge = max(contours, key=len).reshape(-1, 2)
    # edge points on the image border are where the frame cuts the floor, not the floor's edge
    gx, gy = edge[:, 0] + x, edge[:, 1] + y
    inner = (gx > 0) & (gy > 0) & (gx < Ws - 1) & (gy < Hs - 1)
    half = 0.5 / min(sx, sy)  # boundary pixel centres lie half a pixel inside the edge
    points = to_full(edge[inner])
    circle, on_wall, noise = fit_circle(points, rounds=50) if inner.sum() >= 8 else (None, None, 0.0)
    if circle is not None:
        circle = (circle[0], circle[1], circle[2] + half)
    full_edge = to_full(edge)
    (rcx, rcy), (rw, rh), angle = cv2.minAreaRect(full_edge.astype(np.float32))
    rect = ((float(rcx), float(rcy)), (float(rw + 1 / sx), float(rh + 1 / sy)), float(angle))

    # Which shape is it: intersection over union of the floor with the circle and with the rectangle
    # (both clipped to the frame), at working scale.
    def iou(drawn):
        inter = np.count_nonzero(drawn & comp)
        return inter / max(1, np.count_nonzero(drawn | comp))

    def disc(r):  # the circle's disc of radius r full-res px, 0/1 in the component's box
        drawn = np.zeros_like(comp)
        ccx, ccy = (circle[0] + 0.5) * sx - 0.5 - x, (circle[1] + 0.5) * sy - 0.5 - y
        cv2.circle(drawn, fixed_point(np.array([ccx, ccy])).tolist(), round(r * sx * 16), 1, cv2.FILLED,
                   cv2.LINE_8, SHIFT)
        return drawn
    rect_img = np.zeros_like(comp)
    box = cv2.boxPoints(cv2.minAreaRect(edge.astype(np.float32)))
    cv2.fillPoly(rect_img, [fixed_point(box)], 1, cv2.LINE_8, SHIFT)
    rect_iou = iou(rect_img)
    circle_img = None if circle is None else disc(circle[2])
    circle_iou = 0.0 if circle is None else iou(circle_img)
    kind = "disc" if circle_iou >= rect_iou else "rect"
    if max(circle_iou, rect_iou) < 0.8:  # neither shape describes it: say so
        kind = "polygon"
    if kind == "disc" and seen_share(points, on_wall, circle, shape) >= WALL_SEEN:
        comp = without_bulges(comp, circle_img, disc(circle[2] + noise))

    # The margin: shrink inside the edge (not from the image border: the floor goes on beyond it).
    m = margin * min(sx, sy)
    if m > 0:
        pad = int(np.ceil(m)) + 1
        t, b = (pad if y == 0 else 0), (pad if y + h == Hs else 0)
        l, r = (pad if x == 0 else 0), (pad if x + w == Ws else 0)
        work = cv2.copyMakeBorder(comp, t, b, l, r, cv2.BORDER_REPLICATE)
        work = cv2.copyMakeBorder(work, 1, 1, 1, 1, cv2.BORDER_CONSTANT, value=0)
        inside = cv2.distanceTransform(work, cv2.DIST_L2, cv2.DIST_MASK_5) > m
        inside = inside[1 + t:inside.shape[0] - 1 - b, 1 + l:inside.shape[1] - 1 - r].astype(np.uint8)
    else:
        inside = comp
    contours, _ = cv2.findContours(inside, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        return None
    outline = max(contours, key=cv2.contourArea)  # a thin neck may split it: keep the main part
    if cv2.contourArea(outline) <= 0:
        return None
    outline = cv2.approxPolyDP(outline, 0.5, True).reshape(-1, 2)  # within half a working pixel
    outline = to_full(outline)
    # Working pixels on the image border stand for the full frame's border pixels: put the outline
    # there (else a region cut by the border would miss its outermost full-resolution pixel).
    lo_x, lo_y = 0.5 / sx - 0.5, 0.5 / sy - 0.5
    hi_x, hi_y = (Ws - 0.5) / sx - 0.5, (Hs - 0.5) / sy - 0.5
    outline[outline[:, 0] <= lo_x + 1e-6, 0] = 0
    outline[outline[:, 1] <= lo_y + 1e-6, 1] = 0
    outline[outline[:, 0] >= hi_x - 1e-6, 0] = W - 1
    outline[outline[:, 1] >= hi_y - 1e-6, 1] = H - 1
    outline = np.clip(outline, [0, 0], [W - 1, H - 1])
    bbox = outline_bbox(outline, (H, W))
    if bbox is None:
        return None
    return Region(outline, kind, None if kind == "rect" else circle, rect, bbox)


def well_grid(centres, diameter) -> tuple | None:
    """((rows, cols), row index of each centre) when the centres lie on a regular grid (each row and column of centres within a
    quarter of a well's diameter, the pitch between neighbouring rows or columns uniform to 25 %,
    no two wells in one cell), else None."""
    c = np.asarray(centres, float)
    tol = diameter / 4  # wells of one row are aligned far better than a quarter of their size

    def groups(v):
        order = np.argsort(v)
        ids = np.zeros(len(v), int)
        gaps = np.diff(v[order]) > tol
        ids[order] = np.concatenate([[0], np.cumsum(gaps)])
        means = np.array([v[ids == k].mean() for k in range(ids.max() + 1)])
        spread = max(np.ptp(v[ids == k]) for k in range(ids.max() + 1))
        return ids, means, spread

    rows, row_pos, row_spread = groups(c[:, 1])
    cols, col_pos, col_spread = groups(c[:, 0])
    if max(row_spread, col_spread) > tol:
        return None
    if len(set(zip(rows, cols))) != len(c):  # two wells in one cell
        return None
    for pos in (row_pos, col_pos):
        if len(pos) >= 3:
            pitch = np.diff(pos)
            if pitch.max() > 1.25 * pitch.min():
                return None
    return (len(row_pos), len(col_pos)), rows


def frame_arena(shape, bimodality) -> Arena:
    H, W = shape
    outline = np.array([[0, 0], [W - 1, 0], [W - 1, H - 1], [0, H - 1]], float)
    return Arena("frame", (H, W), (Region(outline, "frame", bbox=(0, 0, W, H)),), None, float(bimodality), 0.0)


def outline_bbox(outline: np.ndarray, shape) -> tuple | None:
    """(x, y, w, h) of the pixels ``Region.mask`` fills for ``outline`` in a frame of ``shape``, or
    None when it fills none; drawn in a crop around the outline, not the whole frame."""
    H, W = shape
    x0 = int(np.clip(np.floor(outline[:, 0].min()) - 1, 0, W))
    y0 = int(np.clip(np.floor(outline[:, 1].min()) - 1, 0, H))
    x1 = int(np.clip(np.ceil(outline[:, 0].max()) + 2, 0, W))
    y1 = int(np.clip(np.ceil(outline[:, 1].max()) + 2, 0, H))
    if x1 <= x0 or y1 <= y0:
        return None
    crop = np.zeros((y1 - y0, x1 - x0), np.uint8)
    cv2.fillPoly(crop, [fixed_point(outline - [x0, y0])], 1, cv2.LINE_8, SHIFT)
    ys, xs = np.nonzero(crop)
    if len(xs) == 0:
        return None
    return (int(x0 + xs.min()), int(y0 + ys.min()), int(xs.max() - xs.min() + 1), int(ys.max() - ys.min() + 1))
