"""Pictures of several animals: the arena outlined, each animal's curve in its colour with its number
(the preview of a multi-animal run, and sheets of frames spread over a video to check by eye)."""
from __future__ import annotations

import cv2
import numpy as np

from ..segment.arena import draw_arena
from .preview import ARM_COLOURS


def draw_animals(gray: np.ndarray, arena, curves, ok=None, scale: float = 1.0, label: str = "") -> np.ndarray:
    """BGR image of ``gray`` with the ``arena`` (None: not drawn) and, per animal, its curves
    (``curves`` [animals, arms, N, 2]) in the animal's colour, numbered at the head end (the first
    point); a flagged animal (``ok`` [animals] False) is drawn thin and its number in brackets."""
    image = draw_arena(gray, arena, dim=0.7) if arena is not None else \
        (cv2.cvtColor(gray, cv2.COLOR_GRAY2BGR) if gray.ndim == 2 else gray.copy())
    if scale != 1.0:
        image = cv2.resize(image, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
    thick = max(1, round(max(image.shape[:2]) / 500))
    for animal, arms in enumerate(np.asarray(curves)):
        colour = ARM_COLOURS[animal % len(ARM_COLOURS)]
        good = True if ok is None else bool(np.all(ok[animal]))
        for curve in arms:
            finite = np.isfinite(curve[:, 0])
            if finite.sum() < 2:
                continue
            pts = np.round((curve[finite] + 0.5) * scale * 16 - 8).astype(np.int32)
            cv2.polylines(image, [pts], False, colour, thick + (1 if good else 0), cv2.LINE_AA, 4)
            head = tuple(int(v) for v in np.round(curve[finite][0] * scale))
            cv2.circle(image, head, 2 * thick + 1, colour, -1, cv2.LINE_AA)
            text = str(animal + 1) if good else f"({animal + 1})"
            cv2.putText(image, text, (head[0] + 4 * thick, head[1] - 4 * thick), cv2.FONT_HERSHEY_SIMPLEX,
                        0.5 * thick, colour, thick, cv2.LINE_AA)
    if label:
        cv2.putText(image, label, (6, 18 * thick), cv2.FONT_HERSHEY_SIMPLEX, 0.6 * thick, (0, 0, 255), thick,
                    cv2.LINE_AA)
    return image


def save_animals_preview(path, gray, arena, results) -> None:
    """The preview of a multi-animal run: the first frame, the arena and each animal's curve."""
    curves = np.stack([r.points for r in results])
    ok = np.stack([r.ok for r in results])
    scale = max(1.0, 480 / max(gray.shape[:2]))
    cv2.imwrite(str(path), draw_animals(gray, arena, curves, ok, scale))


def sheet(cells, columns: int = 3) -> np.ndarray:
    """BGR images of the same size laid out in a grid, ``columns`` wide."""
    cells = list(cells)
    h, w = cells[0].shape[:2]
    rows = -(-len(cells) // columns)
    out = np.full((rows * h, columns * w, 3), 255, np.uint8)
    for k, cell in enumerate(cells):
        r, c = divmod(k, columns)
        out[r * h:(r + 1) * h, c * w:(c + 1) * w] = cell
    return out
