"""Where a one-frame run's start-up goes: ``sss skeletonize VIDEO -o OUT --frames 0:1`` in this
process, its steps timed (wall and this process's CPU time, all threads). The library is imported
first here, to wrap the driver's steps: in the command the read-ahead of the start's samples
(sss.io.prefetch) begins before those imports, here after them (its decoding then overlaps the
compiled functions' loading only).

    python benchmarks/startup_steps.py VIDEO [--arms A] [--json OUT]

Runs the code on ``sys.path`` (put a release's ``src`` on PYTHONPATH to time it). Steps: the
imports of the command's library, then the driver's steps in order (those the release has).
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time

STEPS = ["resolve_channel", "background_model", "warm_compiled", "recording_sample", "resolve_arena", "resolve",
         "animals_counted", "counted_on_floor", "resolve_faint_ends", "survey_body", "track_range",
         "track_parallel", "track_animals"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("video")
    ap.add_argument("--arms", type=int, default=0)
    ap.add_argument("--json")
    args = ap.parse_args()
    times = {}
    t0, c0 = time.perf_counter(), time.process_time()
    from sss import cli

    argv = ["skeletonize", args.video, "-o", tempfile.mkdtemp(), "--n-points", "1000", "--no-progress",
            "--frames", "0:1"] + (["--arms", str(args.arms)] if args.arms else [])
    import importlib
    t1, c1 = time.perf_counter(), time.process_time()
    driver = importlib.import_module("sss.run.driver")
    times["imports (sss.run)"] = (time.perf_counter() - t1, time.process_time() - c1)
    for name in STEPS:
        fn = getattr(driver, name, None)
        if fn is None:
            continue

        def timed(*a, _fn=fn, _name=name, **k):
            t, c = time.perf_counter(), time.process_time()
            try:
                return _fn(*a, **k)
            finally:
                w, p = times.get(_name, (0.0, 0.0))
                times[_name] = (w + time.perf_counter() - t, p + time.process_time() - c)
        setattr(driver, name, timed)
    t2, c2 = time.perf_counter(), time.process_time()
    try:
        cli.main(argv)
    except SystemExit:
        pass
    times["command (after the imports)"] = (time.perf_counter() - t2, time.process_time() - c2)
    times["all, from the first import"] = (time.perf_counter() - t0, time.process_time() - c0)
    for k, (w, c) in times.items():
        print(f"{k:32s} wall {w:6.3f} s  CPU {c:6.3f} s")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(times, f)


if __name__ == "__main__":
    sys.exit(main())
