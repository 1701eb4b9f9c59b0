"""What the review page (:mod:`sss.review_page`) reads, as compact arrays: a status code per frame and
arm, the reasons as a table of distinct strings and an index per frame and arm, the curves in chunks of
frames (int16 quarter pixels, loaded by the page when shown), and which frames get an image.

Every array goes to the page as little-endian bytes in base64 (the page decodes them with ``atob``
into typed arrays), so a 100,000-frame run's page holds a few hundred kB of index and the curves wait
in ``curves/cNNNNN.js`` files until a frame of theirs is shown.
"""
from __future__ import annotations

import base64

import numpy as np

from ..track.corrections import DROPPED

#: the page's status codes per frame and arm
OK, FLAGGED, DROPPED_CODE = 0, 1, 2
#: curve coordinates are stored in 1/QUARTER px as int16 (|x| < 8192 px); MISSING marks NaN
QUARTER = 4
MISSING = -32768
#: frames per curve chunk, and points kept per curve (evenly spaced along it, both ends kept)
CHUNK = 1000
CURVE_POINTS = 48


def b64(array: np.ndarray, dtype) -> str:
    """``array`` as little-endian ``dtype`` bytes in base64."""
    return base64.b64encode(np.ascontiguousarray(array, np.dtype(dtype).newbyteorder("<")).tobytes()).decode()


def status_codes(ok: np.ndarray, reasons: list) -> np.ndarray:
    """uint8 [frames, arms]: OK, FLAGGED, or DROPPED_CODE where the user dropped the frame."""
    codes = np.where(ok, OK, FLAGGED).astype(np.uint8)
    for row, why in enumerate(reasons):
        for arm, r in enumerate(why):
            if DROPPED in r:
                codes[row, arm] = DROPPED_CODE
    return codes


def reason_table(reasons: list, arms: int) -> tuple[list[str], np.ndarray]:
    """(the distinct reason lines, "" first; uint16 [frames, arms] index into them); a line is the
    arm's reasons sorted and joined with ", "."""
    table, index = {"": 0}, np.zeros((len(reasons), arms), np.uint16)
    for row, why in enumerate(reasons):
        for arm, r in enumerate(why[:arms]):
            line = ", ".join(sorted(r))
            index[row, arm] = table.setdefault(line, len(table))
    return list(table), index


def frame_numbers(frame: np.ndarray) -> dict:
    """The run's frame numbers: ``{"start": a}`` when they are a, a+1, ..., else ``{"list": base64 int32}``."""
    frame = np.asarray(frame, np.int64)
    if len(frame) == 0 or np.array_equal(frame, frame[0] + np.arange(len(frame))):
        return {"start": int(frame[0]) if len(frame) else 0}
    return {"list": b64(frame, np.int32)}


def curve_indices(n_points: int, keep: int = CURVE_POINTS) -> np.ndarray:
    """Indices of ``keep`` points evenly spread along a curve of ``n_points`` (both ends kept)."""
    return np.unique(np.round(np.linspace(0, n_points - 1, min(keep, n_points))).astype(int))


def quarter_pixels(xy: np.ndarray) -> np.ndarray:
    """int16 of ``xy`` in 1/QUARTER px, MISSING where not finite (or out of the int16 range)."""
    q = np.asarray(xy, np.float64) * QUARTER
    bad = ~np.isfinite(q) | (np.abs(q) > 32767)
    return np.where(bad, MISSING, np.round(np.where(bad, 0, q))).astype(np.int16)


def chunk_rows(points, basal: np.ndarray, tips: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """int16 [rows, 2 + 2 arms + 2 arms K] of one chunk: per frame its basal point, its tips, then
    each arm's K curve points (x, y interleaved); ``points`` [rows, arms, N, 2] of those frames."""
    rows = len(basal)
    curves = np.asarray(points)[:, :, idx].reshape(rows, -1) if len(idx) else np.zeros((rows, 0))
    return quarter_pixels(np.concatenate([np.asarray(basal).reshape(rows, -1),
                                          np.asarray(tips).reshape(rows, -1), curves], axis=1))


def chunk_script(number: int, data: np.ndarray) -> str:
    """The curves/cNNNNN.js file of chunk ``number``: one call the page defines."""
    return f'SSS.chunk({number}, "{b64(data, np.int16)}");\n'


def image_rows(n: int, stretches, budget: int = 1500, context: int = 5, per_stretch: int = 40) -> np.ndarray:
    """Rows of a run of ``n`` frames that get a JPEG: every row when ``n <= budget``; else each
    stretch's rows with ``context`` before and after (at most ``per_stretch`` of them, evenly spread;
    stretches in order while they fill half the budget), and one row in every few so that the total
    stays within ``budget``."""
    if n <= budget:
        return np.arange(n)
    chosen: set[int] = set()
    for s in stretches:
        a, b = max(0, s.first - context), min(n - 1, s.last + context)
        rows = np.unique(np.round(np.linspace(a, b, min(per_stretch, b - a + 1))).astype(int))
        if len(chosen) + len(rows) > budget // 2:
            break
        chosen.update(rows.tolist())
    step = int(np.ceil(n / max(1, budget - len(chosen))))
    chosen.update(range(0, n, step))
    return np.array(sorted(chosen), np.int64)


def frame_size(basal: np.ndarray, tips: np.ndarray, image_shape=None) -> tuple[int, int]:
    """(width, height) of the frame: the image's, or (no video) the reach of the points with a margin."""
    if image_shape is not None:
        return int(image_shape[1]), int(image_shape[0])
    xy = np.concatenate([np.asarray(basal).reshape(-1, 2), np.asarray(tips).reshape(-1, 2)])
    xy = xy[np.isfinite(xy).all(axis=1)]
    if not len(xy):
        return 640, 480
    hi = xy.max(axis=0)
    return int(np.ceil(hi[0] * 1.1 + 20)), int(np.ceil(hi[1] * 1.1 + 20))
