"""Synthetic case studies with ground truth (issue 3).

Each case module exposes ``generate(outdir, n_frames=None, seed=0, quick=False) -> dict`` that writes
``video.mp4`` (or ``.avi``), ``truth.npz`` and ``meta.json`` into ``outdir`` (see ``docs/formats.md``)
and returns the metadata. The shared renderer is :mod:`sss.synth.render`.
"""

from __future__ import annotations

import importlib
from numbers import Integral

from ..errors import InputError

CASES = ("dead_trout", "brittle_star", "hydra", "soft_arm", "stereo_arm", "swimmers")
_MODULES = {"dead_trout": "trout", "brittle_star": "brittle_star", "hydra": "hydra",
            "soft_arm": "soft_arm", "stereo_arm": "stereo_arm", "swimmers": "several"}


def generate(case: str, outdir, n_frames: int | None = None, seed: int = 0, quick: bool = False) -> dict:
    """Generate one synthetic case study into ``outdir``; returns its metadata dict.

    Parameters
    ----------
    case : one of :data:`CASES`.
    outdir : output directory (created).
    n_frames : number of frames (None: the paper's length, or the quick-mode length).
    seed : random seed; the same seed gives identical files.
    quick : small, fast version (a few hundred frames at reduced size) for tests and tiny configs.
    """
    check_arguments(case, n_frames, seed)
    module = importlib.import_module(f"{__name__}.{_MODULES[case]}")
    return module.generate(outdir, n_frames=n_frames, seed=seed, quick=quick)


def check_arguments(case: str, n_frames, seed) -> None:
    """Raise InputError (one line: what is wrong and the valid values) for an unknown case, a frame
    count below 1 or a negative seed (NumPy's generators take seeds >= 0)."""
    if case not in _MODULES:
        raise InputError(f"unknown synthetic case {case!r}; valid cases: {', '.join(CASES)}")
    if n_frames is not None and (isinstance(n_frames, bool) or not isinstance(n_frames, Integral) or n_frames < 1):
        raise InputError(f"number of frames must be an integer >= 1 (or left out for the paper's), got {n_frames!r}")
    if isinstance(seed, bool) or not isinstance(seed, Integral) or seed < 0:
        raise InputError(f"seed must be an integer >= 0, got {seed!r}")
