"""Speed of a several-animal run with workers (issue 28, "Scale"): a generated recording of 14 larvae
tracked with ``--workers 1`` and ``--workers 2``, and one larva alone, for the cost per animal-frame.

1. Writes (if missing) two mp4 videos of :func:`sss.synth.several.scene` larvae (``--length`` px, in
   a tank with dark walls by default): ``--animals`` of them (14), and one alone (the same larva and
   motion, in the scene's frame for one), ``--frames`` frames each (2,000: two chunks of 1,000 with
   two workers; the run's start, about 2.5 s of arena, threshold and floor in the main process, is
   the part that does not get faster).
2. Times the whole command as a subprocess, Python start-up, decoding and the run's start (arena,
   threshold, count, floor) included: ``sss skeletonize VIDEO -o OUT --animals N --no-progress
   --workers W`` with this checkout's ``src/``; the rounds alternate the settings, so a burst of other
   work on the machine hits them alike, and the best of ``--repeat`` rounds is kept. Also the child's
   CPU time (user + sys) and the load average.
3. The cost per animal-frame: the wall time over frames x animals; and the tracking alone, the sum of
   frames.csv's ``ms`` (each frame's time in its tracker, all animals) over frames x animals. The
   ratio of the 14-animal run (one worker) to the larva alone is the bar (<= 1.2x); the speed-up is
   the wall time with one worker over that with two (>= 1.7x).
4. The ok share of each run and, for two workers, whether the run was stitched (``workers`` in the
   written params).

    python benchmarks/bench_animals_speed.py [--frames 2000] [--animals 14] [--repeat 1]
        [--workdir /tmp/sss_bench_animals] [--write-docs]
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(REPO / "src"))
from bench_baseline import update_docs  # noqa: E402
from bench_speed import timed  # noqa: E402
import release  # noqa: E402


def write_recording(path: Path, arena: str, count: int, length: float, frames: int) -> Path:
    """The scene's frames streamed into an mp4 (kept for the next run)."""
    from sss.synth.files import VideoWriter
    from sss.synth.several import scene_frames

    if path.exists():
        return path
    stream = scene_frames(arena, count, length, frames)
    first = next(stream)
    partial = path.with_suffix(".partial.mp4")
    with VideoWriter(partial, 25.0, (first.shape[1], first.shape[0])) as writer:
        writer.write(first)
        for frame in stream:
            writer.write(frame)
    partial.replace(path)
    return path


def run_facts(outdir: Path) -> dict:
    """The ok share, the tracking time (frames.csv's ms, once per frame), frames and animals, workers."""
    with np.load(outdir / "skeleton.npz") as data:
        ok, used = data["ok"], json.loads(str(data["params"]))
    rows = pd.read_csv(outdir / "frames.csv", usecols=["frame", "ms"]).drop_duplicates("frame")
    return {"ok": float(ok.mean()), "tracking_s": float(rows["ms"].sum()) / 1e3, "frames": int(ok.shape[0]),
            "animals": int(ok.shape[1]) if ok.ndim == 3 else 1, "chunks": used.get("workers", 1)}


def measure(videos: dict, workdir: Path, repeat: int) -> list[dict]:
    """The best of ``repeat`` rounds of every setting: (label, video, animals, workers)."""
    argv, env = release.sss_command(REPO / "src")
    plan = [("one larva alone", videos[1], 1, 1), (f"{videos['n']} larvae", videos["many"], videos["n"], 1),
            (f"{videos['n']} larvae", videos["many"], videos["n"], 2)]
    best: dict = {}
    for k, (_, video, animals, workers) in enumerate(plan):  # numba's on-disk cache filled, files warm
        timed(argv + ["skeletonize", str(video), "-o", str(workdir / f"warm{k}"), "--animals", str(animals),
                      "--frames", "0:5", "--no-progress", "--workers", "1"], False, env)
    for _ in range(repeat):
        for k, (label, video, animals, workers) in enumerate(plan):
            out = workdir / f"out{k}"
            load = os.getloadavg()[0]
            wall, cpu, _ = timed(argv + ["skeletonize", str(video), "-o", str(out), "--animals", str(animals),
                                         "--no-progress", "--workers", str(workers)], False, env)
            row = dict(label=label, workers=workers, wall=wall, cpu=cpu, load=load, **run_facts(out))
            print({k: round(v, 3) if isinstance(v, float) else v for k, v in row.items()}, flush=True)
            if k not in best or wall < best[k]["wall"]:
                best[k] = row
    return [best[k] for k in range(len(plan))]


def table(rows) -> str:
    lines = ["| run | workers | frames | animals | wall s | CPU s | load | wall ms per animal-frame | "
             "tracking ms per animal-frame | ok % | stitched |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        n = r["frames"] * r["animals"]
        lines.append(f"| {r['label']} | {r['workers']} | {r['frames']} | {r['animals']} | {r['wall']:.1f} | "
                     f"{r['cpu']:.1f} | {r['load']:.1f} | {1e3 * r['wall'] / n:.2f} | "
                     f"{1e3 * r['tracking_s'] / n:.2f} | {100 * r['ok']:.1f} | {'yes' if r['chunks'] > 1 else 'no'} |")
    return "\n".join(lines)


def summary(rows) -> str:
    alone, one, two = rows
    per = [1e3 * r["wall"] / (r["frames"] * r["animals"]) for r in rows]
    track = [1e3 * r["tracking_s"] / (r["frames"] * r["animals"]) for r in rows]
    return (f"Speed-up with 2 workers: {one['wall'] / two['wall']:.2f}x (bar >= 1.7x). Per animal-frame, "
            f"{one['animals']} larvae with one worker against a larva alone: {per[1] / per[0]:.2f}x the whole "
            f"command's wall time, {track[1] / track[0]:.2f}x the tracking alone (bar <= 1.2x); with two "
            f"workers {per[2] / per[0]:.2f}x the wall time.")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=2000)
    ap.add_argument("--animals", type=int, default=14)
    ap.add_argument("--length", type=float, default=60.0)
    ap.add_argument("--arena", default="tank")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--workdir", type=Path, default=Path("/tmp/sss_bench_animals"))
    ap.add_argument("--write-docs", action="store_true")
    args = ap.parse_args()
    args.workdir.mkdir(parents=True, exist_ok=True)
    name = f"{args.arena}_{{}}_{int(args.length)}_{args.frames}.mp4"
    videos = {"n": args.animals,
              1: write_recording(args.workdir / name.format(1), args.arena, 1, args.length, args.frames),
              "many": write_recording(args.workdir / name.format(args.animals), args.arena, args.animals,
                                      args.length, args.frames)}
    rows = measure(videos, args.workdir, args.repeat)
    text = (f"Generated by `python benchmarks/bench_animals_speed.py --frames {args.frames} --animals {args.animals} "
            f"--repeat {args.repeat}` ({time.strftime('%Y-%m-%d')}, {os.cpu_count()} cores, load average in the "
            f"table): `sss.synth.several.scene(\"{args.arena}\", n, {args.length:g})` larvae, the whole `sss "
            f"skeletonize` command, best of {args.repeat}.\n\n" + table(rows) + "\n\n" + summary(rows))
    print(text)
    if args.write_docs:
        update_docs("animals_speed", text)


if __name__ == "__main__":
    main()
