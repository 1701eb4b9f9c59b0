"""Synthetic case studies with ground truth (issue 3).

Each case module exposes ``generate(outdir, n_frames=None, seed=0, quick=False) -> dict`` that writes
``video.mp4`` (or ``.avi``), ``truth.npz`` and ``meta.json`` into ``outdir`` (see ``docs/formats.md``)
and returns the metadata. The shared renderer is :mod:`sss.synth.render`.
"""

from __future__ import annotations

import importlib

CASES = ("dead_trout", "brittle_star", "hydra", "soft_arm", "stereo_arm")
_MODULES = {"dead_trout": "trout", "brittle_star": "brittle_star", "hydra": "hydra",
            "soft_arm": "soft_arm", "stereo_arm": "stereo_arm"}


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
    if case not in _MODULES:
        raise ValueError(f"unknown synthetic case {case!r}; valid cases: {', '.join(CASES)}")
    module = importlib.import_module(f"{__name__}.{_MODULES[case]}")
    return module.generate(outdir, n_frames=n_frames, seed=seed, quick=quick)
