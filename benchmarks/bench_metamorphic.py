"""The shared one-body recordings seen another way (:mod:`sss.synth.transformed`: half and double size,
rotated, inverted, noisier, padded), each run with no options as a user would run it, and compared with
the original recording's run, mapped through the transform: a known answer on real frames.

Usage: python benchmarks/bench_metamorphic.py [--only NAME ...] [--transforms T ...] [--jobs 2]
                                              [--workdir DIR] [--write-docs]

A run that loses frames the original holds, or reports ok a curve that lies far from the original's,
depends on a recording's scale, orientation, polarity or border, which a user's recording will not
share with the ones the method was built on. ``--write-docs`` writes the table into docs/benchmarks.md
(the "metamorphic" section).
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from sss.io.video import open_frames
from sss.synth.transformed import TRANSFORMS, compare, write_transformed

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_baseline import update_docs  # noqa: E402

REAL = Path(__file__).resolve().parents[2] / "shared" / "realdata"
#: name -> (path under ../shared/realdata, frames): the one-body recordings (long ones cut)
RECORDINGS = {"zebrafish_larva": ("zebrafish_larva", 98), "headfixed_larva": ("headfixed_larva", 300),
              "trout": ("trackter/trout.avi", 57), "sunfish": ("trackter/sunfish_pect.avi", 120),
              "tierpsy": ("tierpsy/test.avi", 150), "wormtracer": ("wormtracer/WT_grayscale.avi", 150)}
#: curves of one frame farther apart than this (px of the original) disagree: one of the two is wrong
FAR = 2.0


def grey_frames(path: Path, count: int) -> list[np.ndarray]:
    """The first ``count`` frames of ``path``, grey, as sss reads them."""
    return [frame for _, frame in open_frames(path, frames=(0, count))]


def run(folder: Path) -> dict | None:
    """``sss skeletonize FOLDER/frames -o FOLDER/run`` with no options (its output kept, its log in
    FOLDER/log.txt); the run's points and ok, or None where it wrote none."""
    out = folder / "run"
    done = subprocess.run(["sss", "skeletonize", str(folder / "frames"), "-o", str(out)],
                          capture_output=True, text=True)
    (folder / "log.txt").write_text(done.stdout + done.stderr)
    if not (out / "skeleton.npz").exists():
        return None
    with np.load(out / "skeleton.npz") as npz:
        return {"points": npz["points"], "ok": npz["ok"]}


def _frames_list(frames: list[int], most: int = 6) -> str:
    return ", ".join(map(str, frames[:most])) + (f" (+{len(frames) - most})" if len(frames) > most else "")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="*", default=list(RECORDINGS))
    ap.add_argument("--transforms", nargs="*", default=[t for t in TRANSFORMS if t != "original"])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--workdir", type=Path, default=None)
    ap.add_argument("--write-docs", action="store_true")
    args = ap.parse_args()
    work = args.workdir or Path(tempfile.mkdtemp(prefix="sss_metamorphic_"))
    names = ["original", *args.transforms]
    jobs, shapes = [], {}
    for rec in args.only:
        path, count = RECORDINGS[rec]
        frames = grey_frames(REAL / path, count)
        shapes[rec] = frames[0].shape
        for name in names:
            write_transformed(frames, TRANSFORMS[name], work / rec / name / "frames")
            jobs.append((rec, name))
    tick = time.perf_counter()
    with ThreadPoolExecutor(args.jobs) as pool:
        runs = dict(zip(jobs, pool.map(lambda job: run(work / job[0] / job[1]), jobs)))
    lines = ["| recording | seen | ok % (original's) | frames ok in both | median distance px | "
             f"ok in both, over {FAR:g} px apart | ok here only | ok in the original only |",
             "|---|---|---|---|---|---|---|---|"]
    for rec in args.only:
        original = runs[(rec, "original")]
        for name in args.transforms:
            got = runs[(rec, name)]
            if got is None or original is None:
                error = (work / rec / name / "log.txt").read_text().strip().splitlines()[-1:] or ["no output"]
                lines.append(f"| {rec} | {name} | stopped: {error[0][:120]} | - | - | - | - | - |")
                continue
            c = compare(original, got, TRANSFORMS[name], shapes[rec], FAR)
            lines.append(f"| {rec} | {name} | {100 * c['ok']:.1f} ({100 * c['ok_original']:.1f}) | {c['both']} | "
                         f"{c['median']:.2f} | {len(c['far'])}: {_frames_list(c['far']) or '-'} | "
                         f"{len(c['only_here'])} | {len(c['only_original'])} |")
        print("\n".join(lines[-len(args.transforms):]), flush=True)
    text = (f"Generated by `python benchmarks/bench_metamorphic.py` ({time.strftime('%Y-%m-%d')}, "
            f"{time.perf_counter() - tick:.0f} s with {args.jobs} jobs): each recording's first frames as sss reads "
            "them, transformed (`sss.synth.transformed`), written as PNG folders and run with `sss skeletonize` "
            "and no options; distances in px of the original frames.\n\n" + "\n".join(lines))
    print(f"\n{text}\n(runs in {work})")
    if args.write_docs:
        update_docs("metamorphic", text)


if __name__ == "__main__":
    main()
