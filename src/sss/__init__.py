"""SSS, the Soft Skeleton Solver: skeletal curves of soft continuum bodies from video."""
import os

# FFmpeg inside OpenCV prints decoder chatter on stderr; our own errors say what is wrong instead.
os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")
os.environ.setdefault("OPENCV_LOG_LEVEL", "ERROR")

__version__ = "0.1.0"
