"""Running the tracker over a video: :func:`skeletonize_video` (:mod:`.driver`), the sequential
driver (:mod:`.sequential`) and the parallel one (:mod:`.parallel`: chunks and their stitching)."""
from .driver import skeletonize_video

__all__ = ["skeletonize_video"]
