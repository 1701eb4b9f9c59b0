"""Speed per animal-frame with several animals against one body of the same size (issue 19: within
1.5x), and memory that does not grow with the video's length.

Three swimmers apart from each other in a 560 x 640 frame against a video of the first of them alone
(same frame, same body); frames rendered in memory, so only the solve is timed. Then the whole
run (`skeletonize_video`, frames.csv and skeleton.npz written as they come) on two lengths, with
Python's peak traced memory.

    PYTHONPATH=src python benchmarks/bench_animals.py [--frames 120]
"""
from __future__ import annotations

import argparse
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

from sss.params import SkeletonParams
from sss.run import skeletonize_video
from sss.segment.arena_regions import frame_arena
from sss.synth import several as sv
from sss.synth.files import VideoWriter
from sss.track import Tracker
from sss.track.animals import AnimalTracker

SHAPE = (560, 640)
BODIES = [sv.Swimmer((150, 120), (1.5, 0.0), turn=0.02, phase=0.0),
          sv.Swimmer((470, 150), (0.0, 1.5), turn=0.02, phase=1.0),
          sv.Swimmer((300, 420), (-1.5, 0.0), turn=0.02, phase=2.0)]


def frames_of(bodies, n, seed=0):
    rng = np.random.default_rng(seed)
    return [sv.render_frame([sv.body(b, t) for b in bodies], rng, SHAPE) for t in range(n)]


def timed(step, frames, repeat=3):
    """Best of ``repeat`` passes: seconds for the frames (a fresh tracker each pass)."""
    best = np.inf
    for _ in range(repeat):
        track = step()
        tick = time.perf_counter()
        for i, f in enumerate(frames):
            track(f, i)
        best = min(best, time.perf_counter() - tick)
    return best


def peak_memory(n, outdir):
    video = Path(outdir) / f"three_{n}.mp4"
    with VideoWriter(video, 25.0, (SHAPE[1], SHAPE[0])) as writer:
        rng = np.random.default_rng(3)
        for t in range(n):
            writer.write(sv.render_frame([sv.body(b, t) for b in BODIES], rng, SHAPE))
    tracemalloc.start()
    skeletonize_video(writer.path, Path(outdir) / f"out_{n}", SkeletonParams(animals=3, n_points=200),
                      progress=False, preview=False)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak / 2**20


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=120)
    args = ap.parse_args()
    n = args.frames
    three, one = frames_of(BODIES, n), frames_of(BODIES[:1], n)
    arena = frame_arena(SHAPE, 0.0)
    t_three = timed(lambda: AnimalTracker(SkeletonParams(animals=3), arena, 3), three)
    t_one = timed(lambda: Tracker(SkeletonParams()), one)
    per_animal, single = 1e3 * t_three / (3 * n), 1e3 * t_one / n
    print(f"{n} frames {SHAPE[1]}x{SHAPE[0]}: one body {single:.2f} ms/frame; three animals "
          f"{1e3 * t_three / n:.2f} ms/frame = {per_animal:.2f} ms per animal-frame; ratio {per_animal / single:.2f} "
          "(target <= 1.5)")
    with tempfile.TemporaryDirectory() as tmp:
        short, long = peak_memory(n // 2, tmp), peak_memory(2 * n, tmp)
    print(f"peak traced memory of a whole run: {short:.1f} MB ({n // 2} frames), {long:.1f} MB ({2 * n} frames)")


if __name__ == "__main__":
    main()
