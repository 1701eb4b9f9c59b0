"""One review image (``sss review``, :mod:`sss.review`): the frames before, in and after a stretch
with the curves drawn (:func:`sss.plots.preview.draw_skeleton`), zoomed on the body, a title with the
frame range and reasons, and the corrections line that would fix it."""
from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from ..errors import InputError
from ..io.skeleton_file import open_points
from ..io.video import open_frames
from ..track import FrameResult
from .preview import ARM_COLOURS, draw_skeleton

CELL = 300          # cell side, px
COLUMNS = 4
FONT = cv2.FONT_HERSHEY_SIMPLEX
OK, BAD, INK = (60, 160, 60), (40, 40, 210), (20, 20, 20)


class open_source:
    """The run's frames, read one at a time (``frame(k)``: grey [H, W], or None when the video
    cannot be found or read: the curves are then drawn on grey)."""

    def __init__(self, video, params: dict, outdir: Path):
        self.path, self.roi, self.channel = None, params.get("roi"), params.get("channel") or "gray"
        if video:
            for candidate in (Path(video), Path(outdir) / video):
                if candidate.exists():
                    self.path = candidate
                    break

    def frames(self, indices, span: int = 200) -> list:
        """The frames ``indices`` (sorted), None for those that cannot be read (see :meth:`stream`)."""
        got = dict(self.stream(indices, span))
        return [got.get(k) for k in indices]

    def stream(self, indices, span: int = 200):
        """(k, grey frame) of the frames ``indices`` (sorted) that can be read, one at a time: each
        group of them lying within ``span`` frames of the one before is read in one pass (a GIF or a
        stream seeks slowly), so few or many frames spread over a long video cost no more memory
        than one."""
        if self.path is None or not len(indices):
            return
        wanted = set(int(k) for k in indices)
        for a, b in _groups([int(k) for k in indices], span):
            try:
                for k, gray in open_frames(self.path, self.roi, (a, b + 1), self.channel):
                    if k in wanted:
                        yield k, gray
            except (InputError, OSError, ValueError):
                continue


def _groups(indices: list[int], span: int) -> list[tuple[int, int]]:
    """(first, last) of the runs of sorted ``indices`` whose neighbours lie under ``span`` apart."""
    out = []
    for k in indices:
        if out and k - out[-1][1] < span:
            out[-1][1] = k
        else:
            out.append([k, k])
    return [(a, b) for a, b in out]


def shown_rows(first: int, last: int, n: int, around: int = 2, inside: int = 4) -> list[int]:
    """Rows drawn for rows first..last of a run of ``n``: ``around`` before and after, ``inside``
    spread over the stretch (its ends included)."""
    within = np.unique(np.linspace(first, last, min(inside, last - first + 1)).round().astype(int))
    return [r for r in range(first - around, first) if r >= 0] + within.tolist() + \
        [r for r in range(last + 1, last + 1 + around) if r < n]


def draw_stretch(path, run, stretch, number: int, source, outdir) -> None:
    """Write the review image of ``stretch`` (a :class:`sss.review.Stretch` of ``run``) to ``path``."""
    rows = shown_rows(stretch.first, stretch.last, len(run.frame))
    points = open_points(Path(outdir) / "skeleton.npz")
    curves = np.asarray(points[rows]) if len(points) else np.zeros((0,) + tuple(points.shape[1:]), np.float32)
    frames = source.frames([int(run.frame[r]) for r in rows])
    box = _box(curves, run.basal[rows], run.tips[rows], frames)
    cells = [_cell(frames[i], run, r, curves[i], box, stretch) for i, r in enumerate(rows)]
    while len(cells) % COLUMNS:
        cells.append(np.full_like(cells[0], 255))
    grid = np.vstack([np.hstack(cells[k:k + COLUMNS]) for k in range(0, len(cells), COLUMNS)])
    title = f"#{number} {stretch.kind}: frames {stretch.start}-{stretch.stop} ({stretch.frames}): " \
            f"{', '.join(stretch.reasons)}"
    fixes = [("fix: " if k == 0 else "or:  ") + line for k, line in enumerate(stretch.lines())]
    fixes.append("red dot: basal end; coloured dots: tips; * frames of the stretch")
    image = np.vstack([_text([title], grid.shape[1], 0.6), grid, _text(fixes, grid.shape[1], 0.5)])
    cv2.imwrite(str(path), image)


def _box(curves, basal, tips, frames):
    """(x0, y0, x1, y1) holding every drawn point with a margin, inside the frame."""
    xy = np.concatenate([curves.reshape(-1, 2), basal.reshape(-1, 2), tips.reshape(-1, 2)])
    xy = xy[np.isfinite(xy).all(axis=1)]
    shape = next((f.shape[:2] for f in frames if f is not None), None)
    if not len(xy):
        return (0, 0, shape[1], shape[0]) if shape else (0, 0, CELL, CELL)
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    margin = 0.15 * float((hi - lo).max()) + 10
    x0, y0 = np.floor(lo - margin).astype(int)
    x1, y1 = np.ceil(hi + margin).astype(int)
    if shape is not None:
        x0, y0, x1, y1 = max(0, x0), max(0, y0), min(shape[1], x1), min(shape[0], y1)
    return int(x0), int(y0), int(max(x1, x0 + 2)), int(max(y1, y0 + 2))


def _cell(gray, run, row, curve, box, stretch):
    """One frame: the crop ``box`` with its curves, scaled into a CELL x CELL square, and its label."""
    x0, y0, x1, y1 = box
    if gray is None:
        crop = np.full((y1 - y0, x1 - x0), 128, np.uint8)
    else:
        crop = np.ascontiguousarray(gray[y0:y1, x0:x1])
        if crop.shape[:2] != (y1 - y0, x1 - x0):  # the box reaches past a grey canvas's frame
            crop = np.pad(crop, ((0, y1 - y0 - crop.shape[0]), (0, x1 - x0 - crop.shape[1]))
                          + ((0, 0),) * (crop.ndim - 2), constant_values=128)
    shift = np.array([x0, y0], np.float32)
    why = sorted(set().union(*run.reasons[row]))
    result = FrameResult(curve - shift, run.basal[row] - shift, run.tips[row] - shift,
                         [list(r) for r in run.reasons[row]], np.zeros(len(curve)), 0)
    scale = max(1, int(np.ceil(2 * CELL / max(crop.shape[:2]))))  # drawn large, then reduced
    image = draw_skeleton(crop, result, scale)
    f = CELL / max(image.shape[:2])
    image = cv2.resize(image, (max(1, round(image.shape[1] * f)), max(1, round(image.shape[0] * f))),
                       interpolation=cv2.INTER_AREA)
    for xy, colour in [(result.basal, (0, 0, 255))] + [(t, ARM_COLOURS[a % len(ARM_COLOURS)])
                                                      for a, t in enumerate(result.tips)]:
        if np.isfinite(xy).all():  # the ends large enough to tell head from tail
            centre = tuple(int(v) for v in np.round((np.asarray(xy) + 0.5) * scale * f))
            cv2.circle(image, centre, 5, colour, -1, cv2.LINE_AA)
            cv2.circle(image, centre, 6, (255, 255, 255), 1, cv2.LINE_AA)
    cell = np.full((image.shape[0] + 22, CELL, 3), 255, np.uint8)
    cell[22:, :image.shape[1]] = image
    inside = stretch.first <= row <= stretch.last
    label = f"{int(run.frame[row])}{' *' if inside else ''} " + (", ".join(why) if why else "ok")
    cv2.putText(cell, label[:44], (4, 16), FONT, 0.45, BAD if why else OK, 1, cv2.LINE_AA)
    cv2.rectangle(cell, (0, 0), (CELL - 1, cell.shape[0] - 1), (0, 0, 0) if inside else (200, 200, 200), 1)
    return cell


def _text(lines, width: int, size: float):
    """A white strip with ``lines`` of text, each wrapped at ``, `` to fit ``width``."""
    wrapped = []
    for line in lines:
        while cv2.getTextSize(line, FONT, size, 1)[0][0] > width - 16 and ", " in line:
            cut = max((k for k in range(len(line)) if line.startswith(", ", k)
                       and cv2.getTextSize(line[:k + 1], FONT, size, 1)[0][0] <= width - 16), default=None)
            if cut is None:
                break
            wrapped.append(line[:cut + 1])
            line = "      " + line[cut + 2:]
        wrapped.append(line)
    step = int(30 * size) + 8
    strip = np.full((step * len(wrapped) + 10, width, 3), 255, np.uint8)
    for k, line in enumerate(wrapped):
        cv2.putText(strip, line, (8, step * (k + 1)), FONT, size, INK, 1, cv2.LINE_AA)
    return strip
