"""This checkout's curves against the previous release's on the speed videos and the shared recordings.

Runs ``sss skeletonize`` from this checkout's ``src/`` and from ``release.PREVIOUS`` (``--workers 1``
and, with ``--parallel``, the default workers too) and compares skeleton.npz ``points``: the largest
|difference| where both are finite, and how many values are finite in one and NaN in the other.
(A general tool, ``benchmarks/check_same_output.py``, is being written on another branch; this one
is the speed branch's own check.)

    python benchmarks/same_output_speed.py [--workdir /tmp/sss_same] [--parallel] [--twice] [--only WORD ...]
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import release  # noqa: E402
from bench_speed import REPO, same_output  # noqa: E402

REAL = REPO.parent / "shared" / "realdata"
if not REAL.exists():
    REAL = Path("/work/shared/realdata")

#: (name, input, extra options), the settings tests/test_real_references.py uses
CASES = [
    ("arm1 (1500 frames)", "{workdir}/arm1.mp4", []),
    ("star5 (1500 frames, 5 arms)", "{workdir}/star5.mp4", ["--arms", "5"]),
    ("trackter trout", str(REAL / "trackter" / "trout.avi"), []),
    ("trackter sunfish", str(REAL / "trackter" / "sunfish_pect.avi"), []),
    ("zebrafish larva", str(REAL / "zebrafish_larva"), ["--threshold", "adaptive", "--presmooth", "1.5",
                                                          "--noise-sigmas", "1.5"]),
    ("tierpsy worm", str(REAL / "tierpsy" / "test.avi"), []),
    ("wormtracer (300 frames)", str(REAL / "wormtracer" / "WT_grayscale.avi"), ["--frames", "0:300"]),
    ("paper dead trout (GIF)", str(REAL / "inoue" / "dead_trout.gif"),
     ["--roi", "0", "130", "480", "225", "--remove-colour", "40", "80", "60", "85", "255", "255",
      "--exclude", "0", "0", "125", "225", "--polarity", "dark"]),
]


def run(src, video, out, extra):
    argv, env = release.sss_command(src)
    t = time.perf_counter()
    done = subprocess.run(argv + ["skeletonize", video, "-o", str(out), "--no-progress"] + extra,
                          capture_output=True, text=True, env=env)
    if done.returncode:
        raise RuntimeError(done.stderr[-800:])
    return time.perf_counter() - t


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workdir", default="/tmp/sss_speed_wt")
    ap.add_argument("--previous", default=release.PREVIOUS)
    ap.add_argument("--parallel", action="store_true", help="also the default --workers")
    ap.add_argument("--only", nargs="*", help="case names containing these words")
    ap.add_argument("--twice", action="store_true", help="run the previous release a second time: its own "
                    "run-to-run differences (some recordings do not give the same curves twice)")
    args = ap.parse_args()
    work = Path(args.workdir) / "same"
    old = release.release_src(args.previous)
    print("| input | workers | this vs previous: max abs diff px, values NaN in one only | previous vs previous "
          "(a second run) | frames | this s | previous s |")
    print("|---|---|---|---|---|---|---|")
    for name, video, extra in CASES:
        if args.only and not any(w in name for w in args.only):
            continue
        video = video.format(workdir=args.workdir)
        for workers in (["--workers", "1"], []) if args.parallel else (["--workers", "1"],):
            tag = name.split()[0] + name.split()[1] + ("_w1" if workers else "_wd")
            a, b, c = work / f"{tag}_this", work / f"{tag}_prev", work / f"{tag}_prev2"
            ta = run(REPO / "src", video, a, extra + workers)
            tb = run(old, video, b, extra + workers)
            diff, nan = same_output(a, b)
            again = ""
            if args.twice:  # the previous release against itself: its own run-to-run spread
                run(old, video, c, extra + workers)
                d2, n2 = same_output(c, b)
                d3, n3 = same_output(a, c)
                again = f"{d2:.3g}, {n2} (this vs that run: {d3:.3g}, {n3})"
            import numpy as np
            with np.load(a / "skeleton.npz") as d:
                frames = d["points"].shape[0]
            print(f"| {name} | {'1' if workers else 'default'} | {diff:.3g}, {nan} | {again} | {frames} | {ta:.1f} | "
                  f"{tb:.1f} |", flush=True)


if __name__ == "__main__":
    main()
