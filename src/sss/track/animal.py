"""One of several animals (:mod:`sss.track.animals`): what it last looked like and how it moves."""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np

from .tracker import Tracker


@dataclass
class Animal:
    """One animal: its number (1-based), the arena region it lives in, its Tracker while it is
    tracked, and what it last looked like (mask in box, centre, area, axis, length)."""

    number: int
    region: int
    tracker: Tracker | None = None
    state: str = "missing"          # "tracking", "touch" or "missing"
    box: tuple | None = None
    mask: np.ndarray | None = None
    centre: np.ndarray | None = None
    axis: np.ndarray | None = None
    length: float = 0.0
    areas: deque = field(default_factory=lambda: deque(maxlen=9))
    history: deque = field(default_factory=lambda: deque(maxlen=6))  # (frame index, centre) when ok
    waited: int = 0  # frames of a contact it was held through without a curve (sss.track.contact)
    partners: tuple = ()  # the animals it was tracked through a contact with on the last frame

    @property
    def area(self) -> float:
        return float(np.median(self.areas)) if self.areas else 0.0

    def predicted(self, index: int) -> np.ndarray | None:
        """Where the motion of the last good frames puts the centre on frame ``index``."""
        if self.centre is None:
            return None
        velocity = self.velocity()
        if velocity is None:
            return self.centre
        last, centre = self.history[-1]
        return centre + velocity * min(index - last, 30)

    def velocity(self) -> np.ndarray | None:
        """px per frame its centre moved over its last good frames (x, y); None when not known."""
        if len(self.history) < 2:
            return None
        (i0, c0), (i1, c1) = self.history[0], self.history[-1]
        return (c1 - c0) / max(i1 - i0, 1)

    def speed(self) -> float | None:
        """px per frame, the length of :meth:`velocity`; None when not known."""
        velocity = self.velocity()
        return None if velocity is None else float(np.hypot(*velocity))

    def ahead(self) -> tuple:
        """(mask, box): its last mask moved on by its velocity, over the frames since (its last
        frame and those of a contact it was held through without a curve)."""
        velocity = self.velocity()
        if velocity is None:
            return self.mask, self.box
        dx, dy = (int(round(v)) for v in velocity * (self.waited + 1))
        x0, y0, x1, y1 = self.box
        return self.mask, (x0 + dx, y0 + dy, x1 + dx, y1 + dy)
