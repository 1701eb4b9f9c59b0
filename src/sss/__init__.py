"""SSS, the Soft Skeleton Solver: skeletal curves of soft continuum bodies from video."""

__version__ = "0.1.0"
