"""Time the synthetic animal case studies (full and quick) and the renderer's per-frame cost.

Usage: python benchmarks/bench_synth.py [--cases dead_trout brittle_star hydra] [--out DIR]
Prints a table: case, mode, frames, frame size, seconds, ms per frame.
"""

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from sss import synth
from sss.synth.render import Style, body_coverage, compose_frame, curve_from_angles


def bench_renderer(repeat: int = 200) -> dict:
    """ms per 640 x 480 frame: coverage of one fish-like tube, of a 5-arm star, and compose_frame."""
    s = np.linspace(0, 320, 1000)
    fish = curve_from_angles(np.array([140.0, 240.0]), 0.6 * np.sin(s / 50), s[1])
    arms = [curve_from_angles(np.array([320.0, 240.0]), a + 0.3 * np.sin(s / 300), 0.15)
            for a in -np.pi / 2 + np.arange(5) * 2 * np.pi / 5]
    out = {}
    for name, cls, rs in (("coverage 1 tube", [fish], [np.linspace(18, 2, 1000)]),
                          ("coverage star", arms + [np.array([[320.0, 240.0]])],
                           [np.linspace(7.5, 1.8, 1000)] * 5 + [np.array([26.0])])):
        t = time.perf_counter()
        for _ in range(repeat):
            cov = body_coverage(cls, rs, (480, 640))
        out[name] = (time.perf_counter() - t) / repeat * 1e3
    rng = np.random.default_rng(0)
    for name, style in (("compose opaque", Style()), ("compose transparent", Style(transparent=True, blur_sigma=2.5))):
        t = time.perf_counter()
        for _ in range(repeat):
            compose_frame(cov, style, rng)
        out[name] = (time.perf_counter() - t) / repeat * 1e3
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", nargs="+", default=["dead_trout", "brittle_star", "hydra"])
    ap.add_argument("--out", type=Path, default=None, help="keep outputs here (default: a temp dir)")
    args = ap.parse_args()
    root = args.out or Path(tempfile.mkdtemp(prefix="bench_synth_"))
    print(f"{'case':<14}{'mode':<7}{'frames':>7}{'size':>10}{'s':>8}{'ms/frame':>10}")
    for case in args.cases:
        for quick in (False, True):
            t = time.perf_counter()
            meta = synth.generate(case, root / f"{case}_{'quick' if quick else 'full'}", quick=quick)
            dt = time.perf_counter() - t
            w, h = meta["frame_size"]
            print(f"{case:<14}{'quick' if quick else 'full':<7}{meta['n_frames']:>7}{f'{w}x{h}':>10}"
                  f"{dt:>8.2f}{dt / meta['n_frames'] * 1e3:>10.1f}")
    print()
    for name, ms in bench_renderer().items():
        print(f"{name:<24}{ms:>8.2f} ms (640x480)")


if __name__ == "__main__":
    main()
