"""Running the tracker over a video: :func:`skeletonize_video` (:mod:`.driver`), the sequential
driver (:mod:`.sequential`), the parallel one (:mod:`.parallel`: chunks and their stitching) and a
run with the user's corrections (:mod:`.corrected`)."""
from .corrected import skeletonize_corrected
from .driver import skeletonize_video

__all__ = ["skeletonize_corrected", "skeletonize_video"]
