"""Agreement with skeletons drawn over the frames: the paper's authors' own curves in their GIFs.

The authors published two of the paper's recordings with their extracted skeletons drawn in colour
(katsuma-inoue/soft_skeleton_solver, assets/): the dead trout with its centreline drawn over the
fish in green, and the hydra with one coloured curve per tentacle (plus one into the body column) on
a copy of the frame beside the original. This module takes such curves back out of the pixels and
sets our skeleton against them, frame by frame and arm by arm.

- :func:`drawn_masks`, :func:`mask_polyline`, :func:`drawn_curves`: the drawn curves of one frame
  as ordered polylines (x, y) px, by colour (an HSV range per curve on the de-dithered frame), with
  an optional clean copy of the picture (pixels unchanged from it are not drawing).
- :func:`curve_agreement`: mean distance ours -> theirs and theirs -> ours, length ratio, basal and
  tip end distances of one curve pair.
- :func:`match_arms`: one assignment of our arms to their curves for the whole video (identity
  kept over the frames), and :func:`agreement_table` for every frame and arm.
- :func:`agreement_claims`: the rows of results/claims.md for the agreement.

Coordinates follow docs/formats.md: (x, y) px, x right, y down, pixel ``img[r, c]`` centred at
(c, r); drawn curves are given in the coordinates of the skeleton (its ROI), see :class:`DrawnSpec`.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np
import pandas as pd

from .curve import arc_length, moving_average
from .errors import InputError

#: a curve whose two directed mean distances are both at most this (px) agrees with the drawn one
AGREE_PX = 2.0


# -- the drawing's description -------------------------------------------------------------------

@dataclass
class DrawnColour:
    """One drawn colour: pixels whose de-dithered HSV lies in [lower, upper] (OpenCV HSV, H 0-179;
    a hue range with lower H > upper H wraps through 0, for red). ``split`` names two curves when one
    drawn line of this colour runs through the hub (the authors' hydra draws its last tentacle and the
    body-column curve in the same colour): the line is cut at the hub into ``split[0]`` (the longer
    part) and ``split[1]``."""

    name: str
    lower: tuple[int, int, int]
    upper: tuple[int, int, int]
    split: tuple[str, str] | None = None

    def curve_names(self) -> list[str]:
        return list(self.split) if self.split else [self.name]


@dataclass
class DrawnSpec:
    """Where the drawing is and how to read it.

    colours : the drawn colours, in the order their curves are reported.
    drawn_roi : (x, y, w, h) frame region holding the drawing, the size of the skeleton's frame
        (its ROI): drawn coordinates are taken relative to this region's corner, so they compare
        directly with the skeleton's. None: the skeleton's ROI (a drawing over the frame itself).
    reference_roi : optional (x, y, w, h) region showing the same picture without the drawing (the
        hydra GIF's left half); a pixel whose de-dithered colour differs from it by less than
        ``min_change`` (sum over B, G, R) is not drawing.
    start : how each curve is ordered: "hub" (from the end nearest the point where the curves
        meet, for curves from one basal point) or a first-frame point [x, y] (from the end nearest it,
        then in every frame from the end nearest the previous frame's start).
    blur : box-filter size that undoes the GIF palette's dithering before the colour test, px.
    bridge : gaps in a drawn line up to about 2 * bridge px (where another curve crosses over it) are
        closed before thinning.
    min_pixels : a colour with fewer pixels than this is "not drawn in this frame".
    stem : with start "hub", the name of a drawn curve that is the stretch every curve shares from
        the basal point to the hub, visible only in the colour drawn last (the authors' hydra: all
        curves start at the body column's deepest point, eq. A1, and run up through the hypostome;
        their brown line shows the shared stretch). It is put, reversed, in front of every other
        curve, so each runs from the basal point like ours; the stem stays a curve of its own too.
    """

    colours: list[DrawnColour]
    drawn_roi: tuple[int, int, int, int] | None = None
    reference_roi: tuple[int, int, int, int] | None = None
    start: str | tuple[float, float] = "hub"
    blur: int = 3
    bridge: int = 3
    min_change: float = 40.0
    min_pixels: int = 15
    stem: str | None = None
    names: list[str] = field(init=False)

    def __post_init__(self):
        self.names = [n for c in self.colours for n in c.curve_names()]
        if len(set(self.names)) != len(self.names):
            raise InputError(f"agreement.colours: curve names must be unique, got {self.names}")
        if not (self.start == "hub" or _is_xy(self.start)):
            raise InputError(f"agreement.start = {self.start!r}: give 'hub' or a first-frame point [x, y]")
        if self.stem is not None and (self.stem not in self.names or self.start != "hub"):
            raise InputError(f"agreement.stem = {self.stem!r}: name one of the curves {self.names} "
                             "(and keep start: hub)")

    @classmethod
    def from_config(cls, block: dict, skeleton_roi=None) -> "DrawnSpec":
        """From the case's ``agreement:`` config block (config/schema.yaml)."""
        colours = [DrawnColour(name, tuple(c["lower"]), tuple(c["upper"]),
                               tuple(c["split"]) if c.get("split") else None)
                   for name, c in block["colours"].items()]
        roi = block.get("drawn_roi") or skeleton_roi
        start = block.get("start", "hub")
        return cls(colours, None if roi is None else tuple(roi),
                   None if block.get("reference_roi") is None else tuple(block["reference_roi"]),
                   start if start == "hub" else tuple(start),
                   **{k: block[k] for k in ("blur", "bridge", "min_change", "min_pixels", "stem") if k in block})


def _is_xy(v) -> bool:
    return isinstance(v, (list, tuple)) and len(v) == 2 and all(isinstance(c, (int, float)) for c in v)


# -- drawn curves out of the pixels --------------------------------------------------------------

def _crop(image, roi):
    if roi is None:
        return image
    x, y, w, h = roi
    if x < 0 or y < 0 or x + w > image.shape[1] or y + h > image.shape[0]:
        raise InputError(f"region {list(roi)} (x, y, w, h) does not fit in the {image.shape[1]}x"
                         f"{image.shape[0]} frame")
    return image[y:y + h, x:x + w]


def in_hsv_range(hsv: np.ndarray, lower, upper) -> np.ndarray:
    """bool [H, W]: pixels of ``hsv`` (uint8 [H, W, 3], OpenCV HSV) inside [lower, upper]; a hue
    range with lower[0] > upper[0] wraps through 0."""
    lo, hi = [int(v) for v in lower], [int(v) for v in upper]
    if lo[0] <= hi[0]:
        return cv2.inRange(hsv, tuple(lo), tuple(hi)) > 0
    return (cv2.inRange(hsv, (lo[0], lo[1], lo[2]), (179, hi[1], hi[2])) |
            cv2.inRange(hsv, (0, lo[1], lo[2]), (hi[0], hi[1], hi[2]))) > 0


def drawn_masks(bgr: np.ndarray, colours: list[DrawnColour], reference: np.ndarray | None = None,
                blur: int = 3, min_change: float = 40.0) -> dict[str, np.ndarray]:
    """{colour name: bool [H, W]}: the pixels of ``bgr`` (uint8 [H, W, 3]) drawn in each colour.

    The frame is box-filtered first (a GIF's palette dithers every colour into a pattern of a few
    palette entries); with ``reference`` (the same picture without the drawing) only pixels that
    changed by at least ``min_change`` count, which keeps a body's own tint out.
    """
    smooth = cv2.blur(bgr, (blur, blur)) if blur > 1 else bgr
    hsv = cv2.cvtColor(smooth, cv2.COLOR_BGR2HSV)
    changed = None
    if reference is not None:
        ref = cv2.blur(reference, (blur, blur)) if blur > 1 else reference
        changed = cv2.transform(cv2.absdiff(smooth, ref), np.ones((1, 3), np.float32)) >= min_change
    out = {}
    for c in colours:
        mask = in_hsv_range(hsv, c.lower, c.upper)
        out[c.name] = mask if changed is None else mask & changed
    return out


def mask_polyline(mask: np.ndarray, bridge: int = 3, min_pixels: int = 15) -> np.ndarray | None:
    """The drawn line in a bool mask as a polyline float [n, 2] (x, y) px, about 1 px apart, or None.

    Gaps up to about 2 * ``bridge`` px are closed, the mask is thinned (scikit-image) and the longest
    path through the thinned pixels (:func:`longest_pixel_path`) is lightly smoothed (eq. 5, K = 2).
    The order is arbitrary (one end to the other); see :func:`orient`.
    """
    from skimage.morphology import skeletonize

    if np.count_nonzero(mask) < min_pixels:
        return None
    m = mask.astype(np.uint8)
    if bridge > 0:
        kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * bridge + 1, 2 * bridge + 1))
        m = cv2.morphologyEx(m, cv2.MORPH_CLOSE, kernel)
    x, y, w, h = cv2.boundingRect(m)   # thin only the drawing's box
    pad = 2
    x0, y0 = max(x - pad, 0), max(y - pad, 0)
    box = m[y0:y + h + pad, x0:x + w + pad] > 0
    xy = longest_pixel_path(skeletonize(box))
    if xy is not None:
        xy += (x0, y0)
    if xy is None or len(xy) < 3:
        return None
    return densify(moving_average(xy, 2), 1.0)


def longest_pixel_path(skeleton: np.ndarray) -> np.ndarray | None:
    """The longest shortest path through the 8-connected pixels of a thinned bool image, as pixel
    centres float [n, 2] (x, y); None when it has fewer than two pixels.

    Two Dijkstra passes in the component with the most pixels (the farthest pixel from one of its
    pixels, then the farthest from that one): exact for a tree, which a thinned line is.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components, dijkstra

    rr, cc = np.nonzero(skeleton)
    n = len(rr)
    if n < 2:
        return None
    index = np.full(skeleton.shape, -1, np.int64)
    index[rr, cc] = np.arange(n)
    H, W = skeleton.shape
    rows, cols, weights = [], [], []
    for dr, dc in ((0, 1), (1, -1), (1, 0), (1, 1)):   # each neighbour pair once
        r2, c2 = rr + dr, cc + dc
        inside = (r2 >= 0) & (r2 < H) & (c2 >= 0) & (c2 < W)
        j = np.full(n, -1)
        j[inside] = index[r2[inside], c2[inside]]
        hit = j >= 0
        rows.append(np.flatnonzero(hit))
        cols.append(j[hit])
        weights.append(np.full(hit.sum(), np.hypot(dr, dc)))
    graph = coo_matrix((np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))),
                       shape=(n, n)).tocsr()
    _, labels = connected_components(graph, directed=False)
    first = int(np.flatnonzero(labels == np.bincount(labels).argmax())[0])
    dist = dijkstra(graph, directed=False, indices=first)
    a = int(np.nanargmax(np.where(np.isfinite(dist), dist, -1)))
    dist, pred = dijkstra(graph, directed=False, indices=a, return_predecessors=True)
    b = int(np.nanargmax(np.where(np.isfinite(dist), dist, -1)))
    path = [b]
    while path[-1] != a:
        path.append(int(pred[path[-1]]))
    path = np.array(path)
    return np.column_stack((cc[path], rr[path])).astype(float)


def nearest_distances(points: np.ndarray, polyline: np.ndarray, spacing: float = 0.25) -> np.ndarray:
    """Distance [n] from each point [n, 2] to the polyline [m, 2] (densified to ``spacing`` px, so
    the error is below spacing / 2)."""
    from scipy.spatial import cKDTree

    return cKDTree(densify(polyline, spacing)).query(np.asarray(points, float))[0]


def densify(polyline: np.ndarray, spacing: float) -> np.ndarray:
    """The polyline [m, 2] resampled linearly at about ``spacing`` px along its arc length."""
    polyline = np.asarray(polyline, float)
    s = arc_length(polyline)
    if s[-1] <= 0:
        return polyline
    t = np.linspace(0, s[-1], max(2, int(np.ceil(s[-1] / spacing)) + 1))
    return np.column_stack((np.interp(t, s, polyline[:, 0]), np.interp(t, s, polyline[:, 1])))


def hub_point(curves: dict, lines: dict | None = None) -> np.ndarray | None:
    """The point where several curves meet: the median over ``curves`` of each curve's end nearest
    the other lines (``lines``: every drawn line, by default ``curves``; a line that runs through the
    hub belongs there). None when fewer than two lines are found."""
    lines = {k: c for k, c in (curves if lines is None else lines).items() if c is not None}
    found = {k: c for k, c in curves.items() if c is not None}
    if len(lines) < 2 or not found:
        return None
    ends = []
    for name, c in found.items():
        others = np.vstack([o for k, o in lines.items() if k != name])
        d = nearest_distances(c[[0, -1]], others)
        ends.append(c[int(np.argmin(d)) * -1])
    return np.median(np.array(ends), axis=0)


def orient(curve: np.ndarray, start: np.ndarray) -> np.ndarray:
    """``curve`` [n, 2] ordered from the end nearest ``start`` [2]."""
    return curve if np.hypot(*(curve[0] - start)) <= np.hypot(*(curve[-1] - start)) else curve[::-1].copy()


def is_rim(curve: np.ndarray, others, distance: float) -> bool:
    """The curve [n, 2] runs along another drawn line (polylines ``others``) for most of its length:
    its median distance to the nearest of them is at most ``distance`` px. It is then that line's
    anti-aliased rim, which falls in a wide colour range (the hydra's brown takes in the red line's
    rim beside the hub), not a curve of its own."""
    if not others:
        return False
    nearest = np.min([nearest_distances(curve, o) for o in others], axis=0)
    return bool(np.median(nearest) <= distance)


def without_lines(mask: np.ndarray, lines, thickness: int) -> np.ndarray:
    """bool mask [H, W] with the polylines ``lines`` (each [n, 2], x, y) erased, ``thickness`` px wide."""
    out = mask.astype(np.uint8)
    if lines:
        cv2.polylines(out, [np.round(o).astype(np.int32) for o in lines], False, 0, thickness=thickness)
    return out > 0


def split_line(mask: np.ndarray, line: np.ndarray, hub: np.ndarray, bridge: int = 3,
               min_pixels: int = 15, others=()) -> tuple[np.ndarray | None, np.ndarray | None]:
    """Two curves from the hub drawn in one colour: (longer, shorter), each ordered from the hub.

    ``line`` is the longest path of ``mask``: cut where it passes the hub, or, when it ends there
    (the other curve is cut off from it by curves drawn over the hub), the other curve is the longest
    path of the rest of the mask, kept when it starts within 4 * bridge + 3 px of the hub. The rest
    leaves out the rims of the ``others`` (polylines of the other colours): a line of another colour
    drawn faintly over a bright body can fall into this colour's range along its edge.
    """
    k = int(np.argmin(np.hypot(*(line - hub).T)))
    s = arc_length(line)
    if s[k] >= 3 and s[-1] - s[k] >= 3:
        a, b = line[k::-1].copy(), line[k:].copy()
        return (a, b) if s[k] >= s[-1] - s[k] else (b, a)
    first = orient(line, hub)
    rest = without_lines(mask, [line, *others], 2 * bridge + 3)
    second = mask_polyline(rest, bridge, min_pixels)
    if second is None:
        return first, None
    second = orient(second, hub)
    if np.hypot(*(second[0] - hub)) > 4 * bridge + 3:
        return first, None
    return (first, second) if s[-1] >= arc_length(second)[-1] else (second, first)


def drawn_curves(bgr: np.ndarray, spec: DrawnSpec, previous_start: dict | None = None) -> dict:
    """{curve name: polyline float [n, 2] (x, y) px in skeleton coordinates, or None} for one frame.

    Each curve is ordered from its start (``spec.start``; with a point, ``previous_start`` holds the
    last frame's start of each curve, {name: [2]}, and is updated).
    """
    drawn = _crop(bgr, spec.drawn_roi)
    reference = None if spec.reference_roi is None else _crop(bgr, spec.reference_roi)
    if reference is not None and reference.shape != drawn.shape:
        raise InputError(f"agreement.reference_roi {list(spec.reference_roi)} must be the size of "
                         f"drawn_roi {list(spec.drawn_roi)}")
    masks = drawn_masks(drawn, spec.colours, reference, spec.blur, spec.min_change)
    lines = {name: mask_polyline(m, spec.bridge, spec.min_pixels) for name, m in masks.items()}
    out = {}
    if spec.start == "hub":
        hub = hub_point({c.name: lines[c.name] for c in spec.colours if not c.split}, lines)
        for c in spec.colours:
            line = lines[c.name]
            if line is None or hub is None:
                out.update({n: None for n in c.curve_names()})
            elif c.split:
                others = [v for k, v in lines.items() if k != c.name and v is not None]
                parts = split_line(masks[c.name], line, hub, spec.bridge, spec.min_pixels, others)
                out.update({n: None if p is None or is_rim(p, others, 2 * spec.bridge + 1) else p
                            for n, p in zip(c.split, parts)})
            else:
                out[c.name] = orient(line, hub)
        out = join_hidden_starts(out, hub, spec.bridge)
        return out if spec.stem is None else prefix_stem(out, spec.stem)

    previous_start = {} if previous_start is None else previous_start
    for c in spec.colours:
        line = lines[c.name]
        if line is not None:
            line = orient(line, np.asarray(previous_start.get(c.name, spec.start), float))
            previous_start[c.name] = line[0]
        out[c.name] = line
    return out


def join_hidden_starts(curves: dict, hub: np.ndarray, bridge: int = 3) -> dict:
    """Curves from a hub whose first stretch is hidden under another drawn curve (two tentacles
    whose curves share their way out of the hypostome; the one drawn later covers the other): such
    a curve, starting farther than 2 * bridge + 3 px from the hub but within 2 * bridge + 1 px of a
    curve that starts at the hub, gets that curve's stretch from the hub to there put in front of it
    (repeated, so a curve hidden under a curve that is itself hidden is joined too)."""
    out = dict(curves)
    near = 2 * bridge + 3

    def at_hub(c):
        return c is not None and np.hypot(*(c[0] - hub)) <= near

    for _ in range(len(out)):
        changed = False
        for name, c in out.items():
            if c is None or at_hub(c):
                continue
            best = None
            for other, o in out.items():
                if other == name or not at_hub(o):
                    continue
                d = np.hypot(*(o - c[0]).T)
                k = int(np.argmin(d))
                if d[k] <= 2 * bridge + 1 and k > 0 and (best is None or d[k] < best[0]):
                    best = (d[k], o[:k])
            if best is not None:
                out[name], changed = np.vstack((best[1], c)), True
        if not changed:
            break
    return out


def prefix_stem(curves: dict, stem: str) -> dict:
    """Every curve but ``stem`` (all ordered from the hub) with the stem, reversed, in front: the
    curves then run from the stem's far end (the basal point) through the hub. Without the stem no
    curve can be started at the basal point: all are None then."""
    s = curves.get(stem)
    if s is None:
        return {name: None for name in curves}
    return {name: c if name == stem or c is None else np.vstack((s[::-1], c)) for name, c in curves.items()}


def colour_frames(video, frames=None):
    """Yield (index, BGR uint8 [H, W, 3]) of a video, image folder or image (``frames``: (start, stop))."""
    from .video import _raw_frames, open_frames

    source = open_frames(video, None, frames)
    for index, frame in _raw_frames(source.path, source.start, source.stop):
        yield index, cv2.cvtColor(frame, cv2.COLOR_GRAY2BGR) if frame.ndim == 2 else frame[..., :3]


def drawn_video(video, spec: DrawnSpec, frames=None) -> tuple[np.ndarray, list[dict]]:
    """(frame indices [F], [{name: polyline or None}] per frame) of every frame of ``video``.

    A frame identical to the one before it (a GIF that shows each picture several times, as the
    authors' hydra) gets that frame's curves without reading them again."""
    indices, curves, starts, last = [], [], {}, None
    for index, bgr in colour_frames(video, frames):
        indices.append(index)
        if last is not None and np.array_equal(bgr, last):
            curves.append(curves[-1])
        else:
            curves.append(drawn_curves(bgr, spec, starts))
        last = bgr
    return np.asarray(indices, int), curves


def shared_stretch(curves: list[np.ndarray], tol: float = 2.0) -> float:
    """Arc length, px, from the basal point along which the curves of one frame (each [n, 2], basal
    -> tip) run together: the body column up to where the arms part (the hydra's hypostome).

    Per curve, the length along it to its first point farther than ``tol`` px from every other
    curve; the smallest over the curves (where the first arm leaves: two arms that share their way
    out further do not lengthen the column). NaN with fewer than two curves.
    """
    curves = [np.asarray(c, float) for c in curves if c is not None and np.isfinite(c).all()]
    if len(curves) < 2:
        return np.nan
    parts = []
    for k, c in enumerate(curves):
        gap = np.min([nearest_distances(c, o) for j, o in enumerate(curves) if j != k], axis=0)
        away = np.flatnonzero(gap > tol)
        parts.append(arc_length(c)[away[0]] if len(away) else arc_length(c)[-1])
    return float(np.min(parts))


# -- agreement -----------------------------------------------------------------------------------

METRICS = ["mean_ours_to_theirs_px", "mean_theirs_to_ours_px", "max_ours_to_theirs_px",
           "max_theirs_to_ours_px", "length_ours_px", "length_theirs_px", "length_ratio",
           "basal_distance_px", "tip_distance_px", "ends_swapped"]


def curve_agreement(ours: np.ndarray, theirs: np.ndarray) -> dict:
    """Agreement of our curve [n, 2] (basal -> tip) with theirs [m, 2] (ordered the same way).

    Mean / max distance from each of our points to their polyline and back, our length over theirs,
    and the distances between the two basal ends and the two tips (px). ``ends_swapped``: our basal
    end lies at their tip and ours tip at their basal end (pairing them crosswise is closer).
    """
    a, b = nearest_distances(ours, theirs), nearest_distances(theirs, ours)
    lo, lt = arc_length(ours)[-1], arc_length(theirs)[-1]
    return dict(mean_ours_to_theirs_px=float(a.mean()), mean_theirs_to_ours_px=float(b.mean()),
                max_ours_to_theirs_px=float(a.max()), max_theirs_to_ours_px=float(b.max()),
                length_ours_px=float(lo), length_theirs_px=float(lt),
                length_ratio=float(lo / lt) if lt > 0 else np.nan,
                basal_distance_px=float(np.hypot(*(ours[0] - theirs[0]))),
                tip_distance_px=float(np.hypot(*(ours[-1] - theirs[-1]))),
                ends_swapped=bool(np.hypot(*(ours[0] - theirs[-1])) + np.hypot(*(ours[-1] - theirs[0])) <
                                  np.hypot(*(ours[0] - theirs[0])) + np.hypot(*(ours[-1] - theirs[-1]))))


def _symmetric(ours, theirs) -> float:
    """Mean of the two directed mean distances (the matching cost of one pair)."""
    return 0.5 * (nearest_distances(ours, theirs).mean() + nearest_distances(theirs, ours).mean())


def match_arms(points: np.ndarray, ok: np.ndarray, curves: list[dict], names: list[str],
               every: int = 1) -> dict[int, str]:
    """{our arm: their curve name}: one assignment for the whole video (arm identity is kept over
    the frames, so a swap shows up as disagreement instead of being matched away).

    The cost of a pair is the median over frames (every ``every``-th) of the symmetric mean distance;
    solved as a linear assignment (more of their curves than our arms: some stay unmatched).
    """
    from scipy.optimize import linear_sum_assignment

    arms = points.shape[1]
    cost = np.full((arms, len(names)), np.nan)
    for a in range(arms):
        for j, name in enumerate(names):
            d = [_symmetric(points[k, a], curves[k][name]) for k in range(0, len(curves), every)
                 if ok[k, a] and curves[k].get(name) is not None]
            cost[a, j] = np.median(d) if d else np.nan
    filled = np.where(np.isfinite(cost), cost, 1e9)
    rows, cols = linear_sum_assignment(filled)
    return {int(a): names[j] for a, j in zip(rows, cols) if np.isfinite(cost[a, j])}


#: two of our arms whose tips lie closer than this (px) end on one tentacle (arms_share_tip)
SHARED_TIP_PX = 5.0


def shared_tips(tips: np.ndarray, distance: float = SHARED_TIP_PX) -> np.ndarray:
    """bool [frames, arms]: the arm's tip lies within ``distance`` px of another arm's tip (two arms
    on one tentacle: the tentacles touch there, or one arm lost its own). tips [frames, arms, 2]."""
    tips = np.asarray(tips, float)
    gaps = np.linalg.norm(tips[:, :, None] - tips[:, None], axis=-1)
    gaps[:, np.arange(tips.shape[1]), np.arange(tips.shape[1])] = np.inf
    return np.nan_to_num(gaps, nan=np.inf).min(axis=-1) < distance


def shared_paths(points: np.ndarray, tol: float = 2.0, fraction: float = 0.6, stride: int = 10) -> np.ndarray:
    """bool [frames, arms]: the arm's curve lies within ``tol`` px of one other arm's curve along
    more than ``fraction`` of its points (it runs along another tentacle where two touch, not only
    up the body column that all arms share: about 0.4 of a hydra tentacle's curve). points
    [frames, arms, N, 2]; every ``stride``-th point is tested."""
    pts = np.asarray(points, float)[:, :, ::stride]
    out = np.zeros(pts.shape[:2], bool)
    for k, frame in enumerate(pts):
        good = [a for a in range(len(frame)) if np.isfinite(frame[a]).all()]
        for a in good:
            out[k, a] = any((nearest_distances(frame[a], frame[b], 0.5) < tol).mean() > fraction
                            for b in good if b != a)
    return out


def arm_contacts(tips: np.ndarray, points: np.ndarray) -> np.ndarray:
    """str [frames, arms]: "arms_share_tip" (:func:`shared_tips`), else "arms_share_path"
    (:func:`shared_paths`), else "" (one arm: all "")."""
    tip, path = shared_tips(tips), shared_paths(points) if np.shape(points)[1] > 1 else None
    out = np.full(tip.shape, "", dtype=object)
    if path is not None:
        out[path] = "arms_share_path"
    out[tip] = "arms_share_tip"
    return out


def agreement_table(points: np.ndarray, ok: np.ndarray, frame: np.ndarray, curves: list[dict],
                    matching: dict[int, str], contact: np.ndarray | None = None) -> pd.DataFrame:
    """One row per frame and matched arm: frame, arm (1-based), curve, ours_ok, reason,
    theirs_found, and :data:`METRICS` (NaN where either curve is missing; ours is compared also on
    flagged frames when it has points, ``ours_ok`` says which). ``contact`` [frames, arms]
    (:func:`arm_contacts`): an arm on another arm's tip or path is not ok here even where the
    tracker passed it, with that reason."""
    rows = []
    for k, f in enumerate(frame):
        for arm, name in matching.items():
            theirs = curves[k].get(name)
            ours = points[k, arm]
            why = "" if contact is None else contact[k, arm]
            row = dict(frame=int(f), arm=arm + 1, curve=name, ours_ok=bool(ok[k, arm]) and not why,
                       reason=why, theirs_found=theirs is not None)
            have = theirs is not None and np.isfinite(ours).all()
            row.update(curve_agreement(ours, theirs) if have else {**{m: np.nan for m in METRICS},
                                                                    "ends_swapped": False})
            rows.append(row)
    return pd.DataFrame(rows, columns=["frame", "arm", "curve", "ours_ok", "reason", "theirs_found"] + METRICS)


def summary(table: pd.DataFrame) -> pd.DataFrame:
    """Per curve: frames compared, median and 95th percentile of both directed mean distances, median
    length ratio and end distances, the fraction of our frames flagged and of frames agreeing
    (both directed means <= :data:`AGREE_PX`)."""
    out = []
    for (arm, name), g in table.groupby(["arm", "curve"], sort=True):
        both = g.dropna(subset=["mean_ours_to_theirs_px"])
        good = both[both["ours_ok"]]
        out.append(dict(
            arm=arm, curve=name, frames=len(g), compared=len(good),
            flagged_fraction=float(1 - g["ours_ok"].mean()), theirs_missing=int((~g["theirs_found"]).sum()),
            **{f"{m}_{q}": float(np.percentile(good[m], p)) if len(good) else np.nan
               for m in ("mean_ours_to_theirs_px", "mean_theirs_to_ours_px") for q, p in (("median", 50), ("p95", 95))},
            length_ratio_median=float(good["length_ratio"].median()),
            basal_distance_median=float(good["basal_distance_px"].median()),
            tip_distance_median=float(good["tip_distance_px"].median()),
            ok_ends_swapped=int(good["ends_swapped"].astype(bool).sum()),
            agree_fraction=float(((good["mean_ours_to_theirs_px"] <= AGREE_PX) &
                                  (good["mean_theirs_to_ours_px"] <= AGREE_PX)).mean()) if len(good) else np.nan))
    return pd.DataFrame(out)


def worst_frames(table: pd.DataFrame, count: int = 3, apart: int = 4) -> pd.DataFrame:
    """The ``count`` rows (compared, ours ok) with the largest symmetric mean distance, in frames at
    least ``apart`` frames from each other (a GIF may show one picture several frames running: the
    authors' hydra shows each one 4 times)."""
    good = table[table["ours_ok"]].dropna(subset=["mean_ours_to_theirs_px"]).copy()
    good["symmetric_px"] = 0.5 * (good["mean_ours_to_theirs_px"] + good["mean_theirs_to_ours_px"])
    picked, frames = [], []
    for i, f in good.sort_values("symmetric_px", ascending=False)["frame"].items():
        if all(abs(f - g) >= apart for g in frames):
            picked.append(i)
            frames.append(f)
            if len(picked) == count:
                break
    return good.loc[picked]


def agreement_claims(case: str, table_csv) -> list[dict]:
    """Rows for results/claims.md: our curves against the authors' drawn skeletons of ``case``.

    The claim holds when the median of both directed mean distances is at most :data:`AGREE_PX`
    for every curve (the paper's own output is the reference; a 3 px drawn line is its precision).
    """
    table = pd.read_csv(table_csv)
    s = summary(table)
    if s.empty:
        return [dict(claim=f"{case}: agrees with the authors' drawn skeletons", paper="authors' curves",
                     run="no curve compared", holds=None)]
    worst = s[["mean_ours_to_theirs_px_median", "mean_theirs_to_ours_px_median"]].max(axis=1)
    per = "; ".join(f"{r.curve} {r.mean_ours_to_theirs_px_median:.2f}/{r.mean_theirs_to_ours_px_median:.2f}"
                    for r in s.itertuples())
    flagged = 1 - table.groupby("frame")["ours_ok"].all().mean()
    swapped = int(s["ok_ends_swapped"].sum())
    return [dict(claim=f"{case}: our curves follow the authors' drawn skeletons (median distance <= "
                       f"{AGREE_PX:g} px both ways)",
                 paper="the published skeletons (GIF overlay)",
                 run=f"median ours->theirs / theirs->ours px per curve: {per}; {flagged:.1%} of frames "
                     f"flagged; {s['agree_fraction'].mean():.1%} of compared curves within {AGREE_PX:g} px; "
                     f"{swapped} ok frame(s) with basal end and tip swapped",
                 holds=bool((worst <= AGREE_PX).all() and swapped == 0))]


# -- files ---------------------------------------------------------------------------------------

def save_drawn(path, frames: np.ndarray, curves: list[dict], names: list[str]) -> None:
    """drawn.npz: ``frame`` [F], ``names``, and per curve ``points_<name>`` float32 [total, 2] (every
    frame's polyline one after another) with ``offsets_<name>`` int64 [F + 1] (frame k's polyline is
    rows offsets[k]:offsets[k + 1]; empty where the curve was not found)."""
    arrays = {"frame": np.asarray(frames, np.int64), "names": np.array(names)}
    for name in names:
        parts = [np.zeros((0, 2)) if c.get(name) is None else c[name] for c in curves]
        arrays[f"offsets_{name}"] = np.concatenate(([0], np.cumsum([len(p) for p in parts]))).astype(np.int64)
        arrays[f"points_{name}"] = np.concatenate(parts).astype(np.float32) if parts else np.zeros((0, 2), np.float32)
    np.savez_compressed(path, **arrays)


def load_drawn(path) -> tuple[np.ndarray, list[dict], list[str]]:
    """(frame [F], [{name: polyline [n, 2] or None}] per frame, names) from :func:`save_drawn`'s file."""
    with np.load(path) as d:
        frames, names = d["frame"], [str(n) for n in d["names"]]
        curves = [{} for _ in frames]
        for name in names:
            pts, off = d[f"points_{name}"].astype(float), d[f"offsets_{name}"]
            for k in range(len(frames)):
                curves[k][name] = pts[off[k]:off[k + 1]] if off[k + 1] - off[k] >= 2 else None
    return frames, curves, names


def compare(skeleton: dict, frames: np.ndarray, curves: list[dict], names: list[str]) -> pd.DataFrame:
    """The agreement table (:func:`agreement_table`) of a skeleton.npz dict against drawn curves,
    on the frames both have, with arms matched once (:func:`match_arms`, on about 60 frames).
    Arms on one tip or one path (:func:`arm_contacts`) count as flagged, with that reason."""
    rows = {int(f): k for k, f in enumerate(skeleton["frame"])}
    common = [k for k, f in enumerate(frames) if int(f) in rows]
    if not common:
        raise InputError("the skeleton and the drawn curves share no frame")
    take = np.array([rows[int(frames[k])] for k in common])
    points, ok = np.asarray(skeleton["points"], float)[take], np.asarray(skeleton["ok"])[take]
    contact = arm_contacts(np.asarray(skeleton["tips"], float)[take], points)
    drawn = [curves[k] for k in common]
    matching = match_arms(points, ok & (contact == ""), drawn, names, every=max(1, len(drawn) // 60))
    return agreement_table(points, ok, frames[common], drawn, matching, contact)


def _reading(r) -> str:
    """One sentence on where the two curves of a summary row differ, from its numbers."""
    gap = r.mean_theirs_to_ours_px_median - r.mean_ours_to_theirs_px_median
    if max(r.mean_ours_to_theirs_px_median, r.mean_theirs_to_ours_px_median) <= AGREE_PX and \
            0.9 <= r.length_ratio_median <= 1.1:
        return "the two curves agree within the drawn line's width."
    parts = []
    if r.length_ratio_median < 0.9:
        end = "tip" if r.tip_distance_median > r.basal_distance_median else "basal end"
        parts.append(f"ours is shorter (length ratio {r.length_ratio_median:.2f}); the ends differ most at the "
                     f"{end} ({max(r.tip_distance_median, r.basal_distance_median):.1f} px median)")
    elif r.length_ratio_median > 1.1:
        end = "tip" if r.tip_distance_median > r.basal_distance_median else "basal end"
        parts.append(f"ours is longer (length ratio {r.length_ratio_median:.2f}), most at the {end} "
                     f"({max(r.tip_distance_median, r.basal_distance_median):.1f} px median)")
    if gap > 1.0:
        parts.append("theirs runs where ours does not (theirs -> ours exceeds ours -> theirs by "
                     f"{gap:.1f} px)")
    elif gap < -1.0:
        parts.append(f"ours runs where theirs does not (ours -> theirs exceeds theirs -> ours by {-gap:.1f} px)")
    return "; ".join(parts) + "." if parts else "the curves follow each other, with an offset along their length."


def _ranges(table: pd.DataFrame, curve: str) -> str:
    """The ok frames of ``curve`` with swapped ends, as runs 'a-b, c'."""
    return _runs(table[(table["curve"] == curve) & table["ours_ok"] &
                       table["ends_swapped"].astype(bool)]["frame"].to_numpy())


def _runs(f: np.ndarray) -> str:
    """Sorted frame numbers as runs 'a-b, c'."""
    runs = np.split(f, np.flatnonzero(np.diff(f) != 1) + 1) if len(f) else []
    return ", ".join(f"{r[0]}-{r[-1]}" if len(r) > 1 else f"{r[0]}" for r in runs)


def diagnose(row, ours: np.ndarray, theirs: dict) -> str:
    """What one compared row (a frame and arm of the agreement table) shows, from the two curves:
    ``ours`` [N, 2] basal -> tip, ``theirs`` {name: polyline or None} of that frame (``row.curve``
    is the matched one). One sentence; where the cause is plain from the geometry it says which
    curve is right."""
    if row.ends_swapped:
        return (f"our basal end and tip are swapped (our basal end {row.basal_distance_px:.0f} px from theirs): "
                "theirs is right.")
    tip = ours[-1:]
    on_other = {name: float(nearest_distances(tip, c)[0]) for name, c in theirs.items()
                if c is not None and name != row.curve}
    own = theirs.get(row.curve)
    if on_other and own is not None:
        name, d = min(on_other.items(), key=lambda kv: kv[1])
        if d <= 3 * AGREE_PX and nearest_distances(tip, own)[0] > 5 * AGREE_PX:
            return (f"our arm ends on their {name} curve ({d:.1f} px), not on {row.curve}: it follows another "
                    "tentacle (identity lost, two arms on one, or arms swapped); theirs is right.")
    if row.basal_distance_px > max(5 * AGREE_PX, row.tip_distance_px):
        return (f"the curves start {row.basal_distance_px:.0f} px apart and end {row.tip_distance_px:.0f} px "
                f"apart (length x{row.length_ratio:.2f}).")
    if row.length_ratio < 0.9:
        return f"ours stops {row.tip_distance_px:.0f} px before their tip (length x{row.length_ratio:.2f})."
    if row.length_ratio > 1.1:
        return f"ours runs on {row.tip_distance_px:.0f} px beyond their tip (length x{row.length_ratio:.2f})."
    return f"the curves run side by side, {row.symmetric_px:.1f} px apart on average."


def agreement_markdown(table: pd.DataFrame, case: str, worst: int = 5, shows: list[str] | None = None,
                       notes: list[str] | None = None) -> str:
    """results/<case>/agreement.md: the summary per curve, the worst frames and a reading of each
    difference, all from ``table``'s numbers; ``shows``: one sentence per worst frame
    (:func:`diagnose`), ``notes``: the case's reading of the frames (config ``agreement.notes``)."""
    from .claims import markdown_table

    s = summary(table)
    flagged = 1 - table.groupby("frame")["ours_ok"].all().mean()
    lines = [f"# {case}: our skeleton against the authors' drawn skeletons", "",
             "Written by the workflow (rule `agreement`, `sss.agreement`) from agreement.csv. Distances in "
             "px: the mean distance from each of our points to their curve (ours -> theirs) and back "
             "(theirs -> ours), per frame; medians and 95th percentiles over the frames where our curve is "
             f"ok. {flagged:.1%} of the frames have at least one flagged arm. docs/paper_cases.md says "
             "which curve is right where they differ.", "",
             markdown_table(s, 2), "", "## Where they differ", ""]
    lines += [f"- arm {r.arm} / {r.curve}: {_reading(r)}" + (
        f" In {r.ok_ends_swapped} frames reported ok our basal end and tip are swapped (frames "
        f"{_ranges(table, r.curve)})." if r.ok_ends_swapped else "") for r in s.itertuples()]
    cols = ["frame", "arm", "curve", "symmetric_px", "mean_ours_to_theirs_px", "mean_theirs_to_ours_px",
            "length_ratio", "basal_distance_px", "tip_distance_px"]
    reasons = table["reason"].fillna("") if "reason" in table else pd.Series("", index=table.index)
    for why, what in (("arms_share_tip", "two of our arms end on one tip"),
                      ("arms_share_path", "one of our arms runs along another's tentacle")):
        touch = table[reasons == why]
        if len(touch):
            lines += [f"- {what} (tentacles touching or crossing, or an arm took another's), flagged `{why}` "
                      "here: " + "; ".join(f"arm {a} in frames {_runs(g['frame'].to_numpy())}"
                                          for a, g in touch.groupby("arm")) + "."]
    bad = worst_frames(table, worst)
    lines += ["", f"## The {worst} worst frames (ok frames, symmetric mean distance, at least 4 frames apart)", "",
              markdown_table(bad[cols], 2), ""]
    if shows:
        lines += [f"- frame {r.frame}, arm {r.arm} / {r.curve}: {text}" for r, text in zip(bad.itertuples(), shows)]
        lines.append("")
    if notes:
        lines += ["## Which curve is right (from the frames; docs/paper_cases.md)", ""]
        lines += [f"- {n}" for n in notes] + [""]
    return "\n".join(lines)


def write_agreement(skeleton_npz, drawn_npz, csv_path, md_path, case: str, notes: list[str] | None = None,
                    worst: int = 5) -> str:
    """agreement.csv and agreement.md of a case; returns the markdown."""
    from .workflow_config import load_skeleton

    frames, curves, names = load_drawn(drawn_npz)
    skeleton = load_skeleton(skeleton_npz)
    table = compare(skeleton, frames, curves, names)
    table.to_csv(csv_path, index=False, float_format="%.4g")
    ours_row = {int(f): k for k, f in enumerate(skeleton["frame"])}
    drawn_row = {int(f): k for k, f in enumerate(frames)}
    shows = [diagnose(r, np.asarray(skeleton["points"], float)[ours_row[r.frame], r.arm - 1],
                      curves[drawn_row[r.frame]]) for r in worst_frames(table, worst).itertuples()]
    text = agreement_markdown(table, case, worst, shows, notes)
    with open(md_path, "w") as f:
        f.write(text)
    return text
