"""Write a synthetic benchmark video: a moving shape of ``sss.synth.shapes`` (tapered tubes, the
accuracy benchmark's look: anti-aliased, noise, uneven light, blur), optionally with its ground truth.

    python benchmarks/make_video.py OUT.mp4 --shape s_shape --frames 1500 [--size 640x480]
        [--period 300] [--seed 0] [--truth]

The shapes are defined on a 640x480 frame; another ``--size`` scales the geometry by W/640 (the
half-widths too, kept at least 1.5 px). ``--period`` is the number of frames of one cycle of the
shape's motion (phase 2 pi frame / period). ``--truth`` also writes ``truth.npz`` next to the video
(docs/formats.md; large for long videos). Prints the path written and the rendering rate.
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from sss.synth import shapes
from sss.synth.files import VideoWriter, save_truth


def moving_arms(name: str, frame: int, period: float, scale: float = 1.0):
    """The arms [(centreline [M, 2], radius [M]), ...] of shape ``name`` at ``frame``, scaled."""
    arms = shapes.SHAPES[name](2 * np.pi * frame / period)
    if scale == 1.0:
        return arms
    return [(xy * scale, np.maximum(r * scale, 1.5)) for xy, r in arms]


def make_video(path, name="s_shape", frames=1500, size=(640, 480), period=300.0, seed=0,
               truth=False) -> Path:
    """Render the moving shape into ``path``; returns the path written (mp4, or avi on fallback)."""
    W, H = size
    scale = W / shapes.SIZE[1]
    rng = np.random.default_rng(seed)
    lines, radii = [], []
    with VideoWriter(path, 25.0, (W, H)) as writer:
        for i in range(frames):
            arms = moving_arms(name, i, period, scale)
            writer.write(shapes.render(arms, rng, shape=(H, W)))
            if truth:
                lines.append([a[0] for a in arms])
                radii.append([a[1] for a in arms])
    if truth:
        basal = np.array([a[0][0] for a in lines]) if len(lines[0]) == 1 else \
            np.array([np.mean([c[0] for c in a], axis=0) for a in lines])
        save_truth(Path(writer.path).with_name("truth.npz"), np.array(lines), np.array(radii), basal, 25.0)
    return writer.path


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("--shape", default="s_shape", choices=sorted(shapes.SHAPES))
    ap.add_argument("--frames", type=int, default=1500)
    ap.add_argument("--size", default="640x480", help="WxH")
    ap.add_argument("--period", type=float, default=300.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--truth", action="store_true")
    args = ap.parse_args()
    W, H = (int(v) for v in args.size.lower().split("x"))
    start = time.perf_counter()
    path = make_video(args.out, args.shape, args.frames, (W, H), args.period, args.seed, args.truth)
    elapsed = time.perf_counter() - start
    print(f"wrote {path}: {args.frames} frames {W}x{H} of {args.shape} ({args.frames / elapsed:.0f} frames/s)")


if __name__ == "__main__":
    main()
