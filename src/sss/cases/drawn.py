"""The skeletons the paper's authors drew over their recordings, read back out of the pixels.

The authors published two of the paper's recordings with their extracted skeletons drawn in colour
(katsuma-inoue/soft_skeleton_solver, assets/): the dead trout with its centreline drawn over the
fish in green, and the hydra with one coloured curve per tentacle (plus one into the body column) on
a copy of the frame beside the original.

- :func:`drawn_masks`, :func:`mask_polyline`, :func:`drawn_curves`: the drawn curves of one frame
  as ordered polylines (x, y) px, by colour (an HSV range per curve on the de-dithered frame), with
  an optional clean copy of the picture (pixels unchanged from it are not drawing).
- :func:`drawn_video`: every frame's curves; :func:`save_drawn` / :func:`load_drawn` keep them.

Coordinates follow docs/formats.md: (x, y) px, x right, y down, pixel ``img[r, c]`` centred at
(c, r); drawn curves are given in the coordinates of the skeleton (its ROI), see :class:`DrawnSpec`.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from ..curve import arc_length
from ..errors import InputError
from .polyline import mask_polyline, nearest_distances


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
    from ..io.video import _raw_frames, open_frames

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
