"""SSS, the Soft Skeleton Solver: skeletal curves of soft continuum bodies from video.

    from sss import SkeletonParams, Tracker, skeletonize_video

The layout follows the data flow (docs/architecture.md): :mod:`sss.params`, :mod:`sss.segment`,
the per-frame steps (:mod:`sss.fields`, :mod:`sss.endpoints`, :mod:`sss.backtrack`, :mod:`sss.curve`),
:mod:`sss.track`, :mod:`sss.run`, with :mod:`sss.io` at the edges.
"""
import os

# FFmpeg inside OpenCV prints decoder chatter on stderr; our own errors say what is wrong instead.
os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")
os.environ.setdefault("OPENCV_LOG_LEVEL", "ERROR")

__version__ = "0.1.0"

_PUBLIC = {"SkeletonParams": "params", "Tracker": "track", "FrameResult": "track", "skeletonize_video": "run"}
__all__ = sorted(_PUBLIC)


def __getattr__(name):
    """The public names, imported on first use (so ``import sss`` and ``sss --help`` stay light)."""
    if name in _PUBLIC:
        import importlib
        return getattr(importlib.import_module(f"{__name__}.{_PUBLIC[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
