"""``sss inspect``: a contact sheet of the segmentation methods, to look at before a long run.

About six frames spread over the video, one row per segmentation method (otsu, triangle, hysteresis,
adaptive, and a background row: ``median`` when the input has enough frames, or the ``--background``
given) or one row per threshold value. Each cell: one frame skeletonized by a fresh Tracker as the first
frame of a run (the automatic start unless start points are given), drawn like ``preview.png`` (mask,
ends, curve, method, flags); what ``sss skeletonize`` with the row's settings does there (``threshold:
auto``: the ``adaptive`` row traces the faint tail tip, as a run that chooses it does).

The recommendation (the sheet's top line). With the default ``threshold: auto``, the run's own row:
:func:`sss.run.choice.resolve_threshold` decides on frames with a body spread over the recording by the
rule of :mod:`sss.segment.choose` (the ``hysteresis`` and ``adaptive`` rows carry the two candidates'
exact settings), so sheet and run never disagree. With ``--thresholds`` or a threshold, over the cells:

1. the row with the most good cells: unflagged (every arm ok) and not ``short``, i.e. its curve is
   at least SHORT (75 %) of the median curve length of the rows on that frame (rows whose mask is
   low_contrast or touches the frame's border left out). No flag of a single frame can tell that a
   mask holds only part of the body, but the other rows can: a median background of a fish that
   hardly moves keeps the fish in the background and leaves only its moving tail. The median, not
   the longest, so that one row's overlong curve (one that runs round a coiled worm twice) does not
   make the right ones short;
2. ties: a row with a cell flagged ``faint_extension`` (its curve misses a faint part of the body)
   or ``low_contrast`` (it found noise, not a body) goes behind;
3. then the longer median curve length of the good cells, lengths within LENGTH_TIE (5 %) of
   the longest counting as equal;
4. then ``hysteresis`` (the automatic choice's strict candidate) first, then the order of the rows.

No row with a good cell: no recommendation, the flags say what to change.
"""
from __future__ import annotations

import csv
import textwrap
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import cv2
import numpy as np

from .errors import InputError
from .io.tracks import read_track
from .io.video import open_frames
from .params import SkeletonParams
from .plots.preview import draw_skeleton
from .run.arena import find_run_arena, within_arena
from .run.choice import resolve_channel, resolve_threshold
from .run.temporal import resolve_faint_ends
from .run.sequential import background_model, frame_channel
from .segment import METHODS
from .segment.arena import draw_arena
from .segment.choose import candidates, chooses
from .track import FrameResult, Tracker

#: frames spread over the video (columns of the sheet)
DEFAULT_COLUMNS = 6
#: fewest frames for a median background row (the median of fewer frames keeps a body that moved little)
MIN_MEDIAN_FRAMES = 10
#: long side of a cell's image, px
DEFAULT_CELL_SIZE = 320
#: median lengths within this fraction of the longest count as tied (rule 3)
LENGTH_TIE = 0.05
#: a row with any of these flags goes behind the rows tied with it (rule 2)
PARTIAL_BODY = ("faint_extension", "low_contrast")
#: a curve shorter than this fraction of the median of the frame's curves is ``short`` (rule 1)
SHORT = 0.75
#: cells with these flags do not count for the frame's median curve (their mask is not the body)
NOT_A_BODY = ("low_contrast", "touches_border")

FONT, FONT_SCALE, LINE_H = cv2.FONT_HERSHEY_SIMPLEX, 0.4, 14
LABEL_LINES = 3     # text lines under each cell: method, frame and length; flags (two lines)
GAP = 2             # px of dark border right of and below each cell
CHAR_W = 7          # px per character at FONT_SCALE (for wrapping)
OK_COLOUR, FLAG_COLOUR, TEXT_COLOUR = (80, 200, 80), (60, 60, 240), (235, 235, 235)


@dataclass
class Row:
    """One row of the sheet: a label and the parameters it overrides (SkeletonParams field: value)."""

    label: str
    overrides: dict

    def settings(self) -> str:
        """The row's settings as ``sss skeletonize`` options (no background model is the default, left out)."""
        return " ".join(f"--{name.replace('_', '-')} {_format(value)}" for name, value in self.overrides.items()
                        if (name, value) != ("background", "none"))


@dataclass
class Cell:
    """One frame skeletonized with one row's settings."""

    row: str
    frame: int
    result: FrameResult
    short: bool = False  # shorter than SHORT of the frame's median curve (see mark_short)

    @property
    def flags(self) -> list[str]:
        """The reasons of every arm, each once, in order."""
        return list(dict.fromkeys(r for arm in self.result.reasons for r in arm))

    @property
    def ok(self) -> bool:
        return not self.flags

    @property
    def good(self) -> bool:
        """Unflagged and not short: counts for the recommendation."""
        return self.ok and not self.short

    @property
    def length(self) -> float:
        """Total curve length of the arms, px."""
        return float(np.nansum(self.result.lengths))


def _format(value) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


# -- what to sample and which rows --------------------------------------------------------------

def pick_frames(start: int, count: int, columns: int = DEFAULT_COLUMNS) -> list[int]:
    """``columns`` frame indices spread evenly over frames [start, start + count), first and last
    included (fewer when the input has fewer frames)."""
    if count <= 0:
        return []
    return np.unique(np.linspace(start, start + count - 1, min(columns, count)).round().astype(int)).tolist()


def inspect_rows(params: SkeletonParams, n_frames: int, thresholds=None) -> list[Row]:
    """The rows: one per threshold of ``thresholds`` (grey levels or method names; every other option
    as in ``params``), else one per method of :data:`sss.segment.METHODS` with no background model
    plus a background row (``params.background`` when one is set, else ``median`` when the input has
    MIN_MEDIAN_FRAMES frames or more). With a colour range or external masks there is no threshold
    to vary: one row, ``params`` as given."""
    if params.colour_range is not None or params.masks is not None:
        return [Row("colour range" if params.colour_range is not None else "masks", {})]
    if thresholds:
        return [Row(f"threshold {_format(t)}", {"threshold": t}) for t in dict.fromkeys(thresholds)]
    rows = [Row(method, {"threshold": method, "background": "none"}) for method in METHODS]
    if params.threshold == "auto":  # the candidates of the automatic choice, as the run would use them
        for row in rows:
            if row.label in candidates(params):
                chosen = candidates(params)[row.label]
                row.overrides.update(threshold=chosen.threshold, presmooth=chosen.presmooth,
                                     noise_sigmas=chosen.noise_sigmas)
    background = params.background if params.background != "none" else \
        "median" if n_frames >= MIN_MEDIAN_FRAMES else None
    if background is not None:
        label = f"{Path(background).name} background" if background not in ("median", "mog2") else background
        rows.append(Row(label, {"background": background, "threshold": params.threshold}))
    return rows


def row_params(params: SkeletonParams, row: Row) -> SkeletonParams:
    """``params`` with the row's overrides."""
    return SkeletonParams.from_dict({**asdict(params), **row.overrides})


# -- one cell -----------------------------------------------------------------------------------

def run_cell(frame: np.ndarray, index: int, params: SkeletonParams, background=None, track=None,
             given: np.ndarray | None = None) -> FrameResult:
    """Skeletonize one frame (grey uint8 [H, W], or BGR [H, W, 3] for the colour options) with a fresh
    Tracker, as the first frame of a run (so the flags include what the start does on that frame).
    A start the tracker refuses (no body, points off the body) gives a flagged result with reason
    ``start_failed``."""
    tracker = Tracker(params, track, background)
    try:
        return tracker(frame, index, given)
    except InputError:
        return tracker.flagged(["start_failed"])


def cell_scale(frame_shape, cell_size: int = DEFAULT_CELL_SIZE) -> tuple[int, float]:
    """(integer upscale to draw at, then the resize factor) so a frame of ``frame_shape`` (H, W)
    gets ``cell_size`` px on its long side."""
    long_side = max(frame_shape[:2])
    up = max(1, int(np.ceil(cell_size / long_side)))
    return up, cell_size / (long_side * up)


def cell_shape(frame_shape, cell_size: int = DEFAULT_CELL_SIZE) -> tuple[int, int]:
    """(height, width) px of a cell of the sheet, its label and border included."""
    up, down = cell_scale(frame_shape, cell_size)
    h, w = (max(1, int(round(n * up * down))) for n in frame_shape[:2])
    return h + LABEL_LINES * LINE_H + 4 + GAP, w + GAP


def zoom_box(cells: list[Cell], frame_shape, margin: float = 0.25):
    """(x0, y0, x1, y1), px: the part of a frame of ``frame_shape`` (H, W) that holds the bodies the
    ``cells`` of that frame found (masks flagged NOT_A_BODY or over a quarter of the frame left out),
    grown by ``margin`` of its long side on each side and widened to the frame's aspect ratio; None
    (the whole frame) when no cell found a body or the box would not be smaller than the frame."""
    H, W = frame_shape[:2]
    boxes = np.array([c.result.box for c in cells if c.result.box is not None and c.result.mask_area < H * W / 4
                      and not set(NOT_A_BODY) & set(c.flags)]).reshape(-1, 4)
    if not len(boxes):
        return None
    x0, y0 = boxes[:, :2].min(axis=0)
    x1, y1 = boxes[:, 2:].max(axis=0)
    grow = margin * max(x1 - x0, y1 - y0)
    width = max(x1 - x0 + 2 * grow, (y1 - y0 + 2 * grow) * W / H)
    if width >= W:
        return None
    width, height = int(round(width)), int(round(width * H / W))
    left = int(np.clip(round((x0 + x1 - width) / 2), 0, W - width))
    top = int(np.clip(round((y0 + y1 - height) / 2), 0, H - height))
    return left, top, left + width, top + height


def crop_result(result: FrameResult, x0: int, y0: int) -> FrameResult:
    """``result`` in the coordinates of a crop whose top-left corner is (x0, y0) of the frame."""
    box = None if result.box is None else (result.box[0] - x0, result.box[1] - y0,
                                           result.box[2] - x0, result.box[3] - y0)
    return replace(result, points=result.points - (x0, y0), basal=result.basal - (x0, y0),
                   tips=result.tips - (x0, y0), box=box)


def draw_cell(frame: np.ndarray, cell: Cell, cell_size: int = DEFAULT_CELL_SIZE, crop=None) -> np.ndarray:
    """BGR uint8 [h, w, 3] (:func:`cell_shape`): the frame (its ``crop`` (x0, y0, x1, y1), of the
    frame's aspect ratio, when given) with the mask outline, the basal point, the ends and the curve
    (:func:`sss.plots.preview.draw_skeleton`), and below it the row's label, the frame index, the
    curve length and the flags (green ``ok``, else the reasons and ``short`` in red)."""
    result = cell.result
    h, w = cell_shape(frame.shape, cell_size)
    if crop is not None:
        x0, y0, x1, y1 = crop
        frame, result = frame[y0:y1, x0:x1], crop_result(result, x0, y0)
    up, _ = cell_scale(frame.shape, cell_size)
    picture = draw_skeleton(np.ascontiguousarray(frame), result, up)
    picture = cv2.resize(picture, (w - GAP, h - GAP - LABEL_LINES * LINE_H - 4), interpolation=cv2.INTER_NEAREST)
    image = np.full((h, w, 3), 30, np.uint8)
    image[:picture.shape[0], :picture.shape[1]] = picture
    y = picture.shape[0] + LINE_H
    length = f"  {cell.length:.0f} px" if cell.length > 0 else ""
    _text(image, f"{cell.row}  frame {cell.frame}{length}", y, TEXT_COLOUR, w - GAP)
    words = cell.flags + (["short"] if cell.short else [])
    flags = textwrap.wrap(", ".join(words), max(8, (w - GAP) // CHAR_W)) or ["ok"]
    for k, line in enumerate(flags[:LABEL_LINES - 1]):
        more = k == LABEL_LINES - 2 and len(flags) > LABEL_LINES - 1
        _text(image, line + (" ..." if more else ""), y + (k + 1) * LINE_H,
              OK_COLOUR if cell.good else FLAG_COLOUR, w - GAP)
    return image


def _text(image, text, y, colour, width) -> None:
    text = text if len(text) * CHAR_W <= width else text[:max(1, width // CHAR_W - 1)] + "~"
    cv2.putText(image, text, (3, y - 3), FONT, FONT_SCALE, colour, 1, cv2.LINE_AA)


# -- the sheet ----------------------------------------------------------------------------------

def title_lines(title: str, width: int) -> list[str]:
    """``title`` wrapped to a sheet ``width`` px wide."""
    return textwrap.wrap(title, max(8, (width - 6) // CHAR_W)) or [""]


def title_height(title: str, width: int) -> int:
    """Height, px, of the strip that holds ``title`` above a sheet ``width`` px wide."""
    return len(title_lines(title, width)) * LINE_H + 6


def assemble_sheet(tiles: list[list[np.ndarray]], title: str) -> np.ndarray:
    """BGR uint8 sheet: the ``title`` (wrapped, :func:`title_height` px) above a grid of ``tiles``
    [rows][columns], each BGR [h, w, 3] of one size."""
    grid = np.vstack([np.hstack(row) for row in tiles])
    head = np.zeros((title_height(title, grid.shape[1]), grid.shape[1], 3), np.uint8)
    for k, line in enumerate(title_lines(title, grid.shape[1])):
        cv2.putText(head, line, (3, (k + 1) * LINE_H), FONT, FONT_SCALE, TEXT_COLOUR, 1, cv2.LINE_AA)
    return np.vstack((head, grid))


def mark_short(cells: dict[str, list[Cell]]) -> dict[str, list[Cell]]:
    """``cells`` (row label -> the row's cells, one per sampled frame, in the same frame order) with
    ``short`` set on each cell whose curve is under SHORT of the median length of the curves found
    on its frame (cells flagged NOT_A_BODY, and cells with no curve, left out of the median; a frame
    with no such curve marks nothing)."""
    def typical(column):
        lengths = [c.length for c in column if c.length > 0 and not set(NOT_A_BODY) & set(c.flags)]
        return float(np.median(lengths)) if lengths else 0.0

    reference = [typical(column) for column in zip(*cells.values())]
    return {label: [replace(c, short=bool(c.length < SHORT * ref)) for c, ref in zip(row, reference)]
            for label, row in cells.items()}


def recommend(cells: dict[str, list[Cell]], rows: list[Row], default=None) -> tuple[Row | None, str]:
    """(the recommended row, one line naming its settings and why) by the rule of the module
    docstring; ``cells`` maps each row's label to its cells; ``default`` is the library's default
    threshold (rule 4; None: hysteresis, the strict candidate of the automatic choice)."""
    default = "hysteresis" if default is None else default

    def median_length(row):
        lengths = [c.length for c in cells[row.label] if c.good]
        return float(np.median(lengths)) if lengths else 0.0

    def good(row):
        return sum(c.good for c in cells[row.label])

    best_count = max((good(r) for r in rows), default=0)
    if best_count == 0:
        return None, ("no recommendation: every cell is flagged or short (see the flags; try --roi, --exclude, "
                      "--polarity, a grey-level --threshold or --masks)")
    tied = [r for r in rows if good(r) == best_count]
    whole = [r for r in tied if not any(set(PARTIAL_BODY) & set(c.flags) for c in cells[r.label])] or tied
    longest = max(median_length(r) for r in whole)
    long_enough = [r for r in whole if median_length(r) >= (1 - LENGTH_TIE) * longest]
    first = sorted(long_enough, key=lambda r: (r.overrides.get("threshold") != default
                                               or r.overrides.get("background", "none") != "none",
                                               rows.index(r)))[0]
    n = len(cells[first.label])
    return first, (f"recommended: {first.settings() or '(the options given)'}  ({best_count}/{n} frames ok, "
                   f"median curve {median_length(first):.0f} px; rule: most frames ok and not short, then no "
                   f"faint_extension/low_contrast, then the longer curve, then the default)")


def recommend_auto(source, params: SkeletonParams, rows: list[Row]) -> tuple[Row, str]:
    """(the row ``threshold: auto`` runs with, one line naming it and why): the run's own choice."""
    chosen, notes = resolve_threshold(source, params, background_model(params, source))
    record = notes["segmentation"]
    row = next(r for r in rows if r.label == record["chosen"])
    said = sum(e["misses_body"] for e in record["evidence"])
    return row, (f"recommended: the default (--threshold auto), which runs {row.settings()}  (the sensitive mask "
                 f"continues the body beyond the strict one on {said} of {len(record['evidence'])} frames "
                 "with a body spread over the recording)")


# -- the whole command --------------------------------------------------------------------------

def read_frame(source, index: int, params: SkeletonParams, channel: str | None = None) -> np.ndarray | None:
    """Frame ``index`` of ``source`` after the ROI, in ``channel`` (default: the one the tracker
    needs, :func:`sss.run.sequential.frame_channel`); None when it does not decode."""
    try:
        frames = open_frames(source, params.roi, (index, index + 1), channel or frame_channel(params))
    except InputError:
        return None
    return next((frame for _, frame in frames), None)


def inspect_video(source, outdir=".", params: SkeletonParams | None = None, thresholds=None,
                  columns: int = DEFAULT_COLUMNS, cell_size: int = DEFAULT_CELL_SIZE, zoom: bool = False):
    """Write ``outdir``/inspect.png (the contact sheet) and ``outdir``/inspect.csv (:func:`write_table`)
    for any input ``sss skeletonize`` reads, in the channel the run segments. ``zoom``: each column shows only the part of its frame that holds the bodies found
    (:func:`zoom_box`). Returns (png path, csv path, recommended Row or None, the recommendation line)."""
    params = params or SkeletonParams()
    if columns < 1 or cell_size < 32:
        raise InputError(f"inspect needs at least 1 column and cells of 32 px or more, got {columns} "
                         f"column(s) of {cell_size} px")
    params, _, _ = resolve_channel(source, params)  # the channel the run segments
    frames = open_frames(source, params.roi, params.frames, frame_channel(params))
    count = len(frames) if frames.count_known else columns
    sampled = [(i, f) for i in pick_frames(frames.start, count, columns)
               if (f := read_frame(source, i, params)) is not None]
    if not sampled:
        raise InputError(f"none of the frames sampled from {source} could be decoded")
    track = read_track(params.basal_track, params.track_point, params.track_min_confidence) \
        if params.resolved_mode() == "track" else None
    masks = {i: read_frame(params.masks, i, params, "gray") for i, _ in sampled} if params.masks else {}
    arena = find_run_arena(params, source, frames) if params.several_animals() else None
    params = params if arena is None else within_arena(params, arena)  # the bodies inside the arena
    rows = inspect_rows(params, count, thresholds)
    cells: dict[str, list[Cell]] = {}
    for row in rows:
        used = row_params(params, row)
        if chooses(params) and row.label in ("adaptive", "hysteresis"):  # as the run would: traced or checked
            used, _ = resolve_faint_ends(source, used, {"segmentation": {"chosen": row.label}}, outdir)
        background = background_model(used, source)
        cells[row.label] = [Cell(row.label, i, run_cell(frame, i, used, background, track, masks.get(i)))
                            for i, frame in sampled]
    cells = mark_short(cells)
    best, line = recommend_auto(source, params, rows) if chooses(params) and not thresholds else \
        recommend(cells, rows)
    crops = [zoom_box(column, frame.shape) if zoom else None
             for (_, frame), column in zip(sampled, zip(*cells.values()))]
    shown = [frame if arena is None else draw_arena(frame, arena) for _, frame in sampled]
    tiles = [[draw_cell(frame, cell, cell_size, crop) for frame, cell, crop in
              zip(shown, cells[row.label], crops)] for row in rows]
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    png, table = outdir / "inspect.png", outdir / "inspect.csv"
    if not cv2.imwrite(str(png), assemble_sheet(tiles, f"{Path(source).name}: {line}"),
                       [cv2.IMWRITE_PNG_COMPRESSION, 3]):
        raise InputError(f"could not write {png}")
    write_table(table, [c for row in rows for c in cells[row.label]])
    return png, table, best, line


def write_table(path, cells: list[Cell]) -> None:
    """inspect.csv: one row per cell and arm: method, frame, arm, flags (the tracker's reasons,
    ";"-joined, empty when ok), length_px, short (1: the cell's curve is under SHORT of the frame's
    median, see :func:`mark_short`)."""
    with open(path, "w", newline="") as f:
        out = csv.writer(f)
        out.writerow(["method", "frame", "arm", "flags", "length_px", "short"])
        for cell in cells:
            for arm, (why, length) in enumerate(zip(cell.result.reasons, cell.result.lengths)):
                out.writerow([cell.row, cell.frame, arm + 1, ";".join(why), f"{length:.2f}", int(cell.short)])
