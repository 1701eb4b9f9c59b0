"""The skeleton of one frame, as the tracker hands it to the drivers and the writers."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class FrameResult:
    """The skeleton of one frame: curves [arms, N, 2], basal [2], tips [arms, 2] in frame pixels (x, y).

    ``reasons``: per arm, the quality flags (empty: ok; see :data:`sss.track.flags.REASONS`);
    ``lengths`` [arms] px; ``mask_area`` px; ``ms`` the frame's time; ``mask`` and ``box`` the
    body mask and its box (x0, y0, x1, y1) when there was one; ``tracked`` [arms, 2] the tips the
    tracker follows where they differ from the curves' ends (the mask's end before a traced faint
    tip, :mod:`sss.track.faint_end`); ``contact_ends`` the indices (0, -1) of the one curve's ends
    that lie against another part of the body (:mod:`sss.track.self_contact`), where the frame shows
    no faint part beyond them.
    """

    points: np.ndarray
    basal: np.ndarray
    tips: np.ndarray
    reasons: list[list[str]]
    lengths: np.ndarray
    mask_area: int
    ms: float = 0.0
    mask: np.ndarray | None = None
    box: tuple[int, int, int, int] | None = None
    tracked: np.ndarray | None = None
    contact_ends: tuple = ()

    @property
    def followed(self) -> np.ndarray:
        """The tips the tracker follows: ``tracked``, else ``tips``."""
        return self.tips if self.tracked is None else self.tracked

    @property
    def ok(self) -> np.ndarray:
        return np.array([not r for r in self.reasons])


def flagged_result(arms: int, n_points: int, reasons: list[str], seg=None) -> FrameResult:
    """A frame with no curves: every arm flagged with ``reasons`` (``seg``: the body mask, if any)."""
    return FrameResult(np.full((arms, n_points, 2), np.nan), np.full(2, np.nan), np.full((arms, 2), np.nan),
                       [list(reasons) for _ in range(arms)], np.zeros(arms), 0 if seg is None else seg.area,
                       mask=None if seg is None else seg.mask, box=None if seg is None else seg.box)
