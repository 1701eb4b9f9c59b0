"""Peak memory of ``sss skeletonize`` on a 30,000-frame video (issue 2's bar: peak RSS <= 500 MB).

The video is small-framed to keep its generation quick: 320x240 (the 640x480 shapes scaled by 0.5,
half-widths at least 1.5 px), a moving single tapered arm (``s_shape``), 30,000 frames, mp4,
written by ``benchmarks/make_video.py``. The whole command runs under ``/usr/bin/time -v`` (its
"Maximum resident set size"; ``resource.getrusage`` of the child when GNU time is missing), with
the default N = 1000 points per curve, with the default ``--workers`` and with ``--workers 1``, so the output itself is 30,000 x 1000 x 2 float32 = 240 MB
on disk. A prefix of 3,000 frames (``--frames 0:3000``) is measured too, to show whether memory grows
with the video's length.

    python benchmarks/bench_memory.py [--workdir /tmp/sss_bench_memory] [--frames 30000] [--write-docs]
"""
from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_baseline import update_docs  # noqa: E402
from bench_speed import ok_fraction, sss_command  # noqa: E402
from make_video import make_video  # noqa: E402

SIZE = (320, 240)


def peak_rss(cmd, interval: float = 0.2) -> tuple[float, float, float, float]:
    """Run ``cmd`` under GNU time; returns (largest single process's peak RSS MB from ``time -v``,
    peak over time of the summed RSS of the whole process tree MB, the same for USS MB, wall s).

    ``sss skeletonize`` may run chunks in worker processes (``--workers``), so the tree's sum is the
    figure that matters; RSS counts the shared libraries once per process (an upper bound), USS
    only each process's private memory (a lower bound).
    """
    import psutil

    gnu_time = shutil.which("time") or ("/usr/bin/time" if os.path.exists("/usr/bin/time") else None)
    full = ([gnu_time, "-v"] if gnu_time else []) + cmd
    start = time.perf_counter()
    proc = subprocess.Popen(full, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    root = psutil.Process(proc.pid)
    peak_rss_sum = peak_uss_sum = 0.0
    while proc.poll() is None:
        rss = uss = 0
        try:
            for p in [root] + root.children(recursive=True):
                try:
                    info = p.memory_full_info()
                    rss, uss = rss + info.rss, uss + getattr(info, "uss", info.rss)
                except (psutil.NoSuchProcess, psutil.AccessDenied):
                    pass
        except psutil.NoSuchProcess:
            break
        peak_rss_sum, peak_uss_sum = max(peak_rss_sum, rss / 2**20), max(peak_uss_sum, uss / 2**20)
        time.sleep(interval)
    stdout, stderr = proc.communicate()
    wall = time.perf_counter() - start
    if proc.returncode:
        raise RuntimeError(f"{' '.join(cmd)} failed: {stderr.strip()[-800:]}")
    single = float("nan")
    if gnu_time:
        single = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", stderr).group(1)) / 1024
    return single, peak_rss_sum, peak_uss_sum, wall


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workdir", default="/tmp/sss_bench_memory")
    ap.add_argument("--frames", type=int, default=30000)
    ap.add_argument("--write-docs", action="store_true")
    args = ap.parse_args()
    workdir = Path(args.workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    video = workdir / f"arm_{args.frames}.mp4"
    if not video.exists():
        start = time.perf_counter()
        video = make_video(video, "s_shape", args.frames, SIZE, period=300.0)
        print(f"wrote {video} in {time.perf_counter() - start:.0f} s", flush=True)
    rows = []
    for frames in sorted({min(3000, args.frames), args.frames}):
        for workers in ([], ["--workers", "1"]):
            out = workdir / f"out_{frames}"
            cmd = sss_command() + ["skeletonize", str(video), "-o", str(out), "--no-progress",
                                   "--frames", f"0:{frames}"] + workers
            single, rss, uss, wall = peak_rss(cmd)
            size = (out / "skeleton.npz").stat().st_size / 2**20
            rows.append((frames, " ".join(workers) or "default", single, rss, uss, wall, ok_fraction(out), size))
            print(rows[-1], flush=True)
    lines = [f"Video: {args.frames} frames, {SIZE[0]}x{SIZE[1]} (small frames to keep generation quick), moving "
             f"single arm (`python benchmarks/make_video.py {video} --shape s_shape --frames {args.frames} "
             f"--size {SIZE[0]}x{SIZE[1]}`). Command: `/usr/bin/time -v sss skeletonize {video} -o OUT "
             "--no-progress --frames 0:F` (N = 1000 points).", "",
             "Peak memory is sampled every 0.2 s over the whole process tree (the command, its worker "
             "processes and multiprocessing's manager): summed RSS (shared libraries counted once per "
             "process, an upper bound) and summed USS (each process's private memory only, a lower bound); "
             "`time -v` gives the largest single process. The bar is judged on the summed RSS.", "",
             "| frames | workers | peak RSS MB, process tree (sum) | bar | peak USS MB (sum) | largest process MB "
             "(`time -v`) | wall s | frames/s | ok | skeleton.npz MB |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for frames, workers, single, rss, uss, wall, ok, size in rows:
        lines.append(f"| {frames} | {workers} | **{rss:.0f}** | <= 500 {'met' if rss <= 500 else 'NOT met'} | "
                     f"{uss:.0f} | {single:.0f} | {wall:.0f} | {frames / wall:.0f} | {ok:.1%} | {size:.0f} |")
    text = "\n".join(lines)
    print(text)
    if args.write_docs:
        update_docs("memory", f"Command: `python benchmarks/bench_memory.py --workdir {workdir} "
                    f"--frames {args.frames} --write-docs`\n\n{text}")


if __name__ == "__main__":
    main()
