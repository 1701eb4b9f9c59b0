"""Tracking a body from frame to frame: the :class:`Tracker` (state carried between frames), the
automatic start and restart (:mod:`.start`), every quality check (:mod:`.flags`), and the path and
curve of one end (:mod:`.curves`)."""
from .flags import LOST, REASONS, body_length
from .result import FrameResult, flagged_result
from .start import anchor_point, automatic_start, geodesic
from .tracker import Tracker

__all__ = ["LOST", "REASONS", "FrameResult", "Tracker", "anchor_point", "automatic_start", "body_length",
           "flagged_result", "geodesic"]
