import subprocess
from pathlib import Path

import numpy as np
import pytest

from sss.synth import shapes
from sss.synth.files import VideoWriter


ROOT = Path(__file__).resolve().parents[1]


def snakemake(workdir, config, *args, timeout: float = 600):
    """The project's workflow run on ``config`` in ``workdir`` with 2 cores and ``args``; the CompletedProcess."""
    cmd = ["snakemake", "--snakefile", str(ROOT / "Snakefile"), "--configfile", str(config),
           "--directory", str(workdir), "--cores", "2", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


@pytest.fixture
def rng():
    return np.random.default_rng(0)


def write_video(path, frames, fps=25.0):
    """Write uint8 [H, W] frames to a video file (mp4v)."""
    frames = list(frames)
    h, w = frames[0].shape
    with VideoWriter(path, fps, (w, h)) as writer:
        for frame in frames:
            writer.write(frame)
    return path


@pytest.fixture
def s_video(tmp_path):
    """A 30-frame video of the moving S-shaped tube, and its ground truth per frame."""
    rng = np.random.default_rng(1)
    truth = [shapes.s_shape(2 * np.pi * i / 120) for i in range(30)]
    path = write_video(tmp_path / "s.mp4", [shapes.render(t, rng) for t in truth])
    return path, truth
