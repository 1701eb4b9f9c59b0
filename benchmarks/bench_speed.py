"""Speed of the whole ``sss skeletonize`` command (issue 2's bar), next to OpenCV's decode floor,
and where the time goes per frame.

1. Writes two 1,500-frame 640x480 mp4 videos with ``benchmarks/make_video.py`` (if missing): a moving
   single tapered arm (``s_shape``) and a moving 5-armed ``star``.
2. Times the whole command as a subprocess, Python start-up and decoding included
   (``sss skeletonize VIDEO -o OUT --arms A --n-points 1000 --no-progress``): this checkout's
   ``src/`` and, back to back in the same rounds, the previous release's (``release.PREVIOUS``,
   extracted with ``release.release_src``), each with the default ``--workers`` and with
   ``--workers 1``; with ``--pinned`` also this checkout pinned to one core (``taskset -c 0``).
   frames/s = frames / wall time; the ratio to the decode floor = command wall time / decode time
   (issue 20's bar: one arm <= 3x, five arms <= 5x on 2 cores). Also the child's CPU time
   (user + sys) and the load average, because other processes on the machine lower the wall-clock
   figure. The rounds alternate the settings, so a burst of other work hits them alike.
3. The decode floor: a subprocess that only reads the file with ``cv2.VideoCapture`` and converts to
   grey (as ``sss.io.video`` does), once per round.
4. Same output: this checkout's skeleton.npz ``points`` against the previous release's, run with the
   same ``--workers``: the largest difference where both are finite, and the count of values finite
   in one and NaN in the other.
5. The per-frame breakdown: in-process, frames decoded one by one (no prefetch thread), every stage
   wrapped with ``time.perf_counter`` (decode, segmentation, distance field, basal point, travel
   time with scikit-fmm's solver inside it, outside extension, tips, backtracking, tip refinement,
   curve, the rest of the tracker, the output writer), frame 0 (automatic start) left out, OpenCV on
   one thread as in the command's tracking loop; then the top functions of a cProfile run.

    python benchmarks/bench_speed.py [--workdir /tmp/sss_bench_speed] [--repeat 2] [--pinned]
        [--previous REF] [--write-docs]

6. ``--split`` (issue 30's bar) instead: per video (one arm, five arms, a larva with its faint tail
   traced, three larvae) the whole command, the per-frame cost (the difference of a 1,500-frame and
   a 100-frame run over the 1,400 frames between them) and the start-up (a one-frame run), each
   beside the decode of the same frames, wall and CPU, this checkout and ``--previous`` alternated
   in the same rounds (``benchmarks/speed_split.py``; ``--videos LABEL,...`` for some of them):

    python benchmarks/bench_speed.py --split [--previous REF] [--repeat 2] [--write-docs]

The in-process breakdown imports ``sss`` from this checkout's ``src/``.
"""
from __future__ import annotations

import argparse
import cProfile
import io
import os
import pstats
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))
# the in-process breakdown times this checkout's src/ (or --breakdown-src), whatever is installed
_src = next((a.split("=", 1)[1] for a in sys.argv if a.startswith("--breakdown-src=")), str(REPO / "src"))
sys.path.insert(0, _src)
from bench_baseline import update_docs  # noqa: E402
from make_video import make_video  # noqa: E402
import release  # noqa: E402

VIDEOS = {1: ("arm1.mp4", "s_shape"), 5: ("star5.mp4", "star")}
N_FRAMES = 1500
DECODE = """
import sys, time, cv2
cap = cv2.VideoCapture(sys.argv[1]); n = 0; t = time.perf_counter()
while True:
    ok, f = cap.read()
    if not ok: break
    g = cv2.cvtColor(f, cv2.COLOR_BGR2GRAY); n += 1
print(n, time.perf_counter() - t)
"""
#: the decode of the first argv[2] frames (in-loop seconds)
DECODE_N = """
import sys, time, cv2
cap = cv2.VideoCapture(sys.argv[1]); n = 0; stop = int(sys.argv[2]); t = time.perf_counter()
while n < stop:
    ok, f = cap.read()
    if not ok: break
    g = cv2.cvtColor(f, cv2.COLOR_BGR2GRAY); n += 1
print(n, time.perf_counter() - t)
"""


def sss_command(src: Path | None = None):
    """(argv prefix, env) of ``sss`` from ``src`` (None: this checkout's src/)."""
    return release.sss_command(REPO / "src" if src is None else src)


def timed(cmd, pin: bool, env=None):
    """Run ``cmd`` (pinned to CPU 0 with taskset when ``pin``); returns wall s, CPU s, stdout."""
    cmd = (["taskset", "-c", "0"] if pin else []) + cmd
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode:
        raise RuntimeError(f"{' '.join(cmd)} failed ({done.returncode}): {done.stderr.strip()[-500:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, done.stdout


def ok_fraction(outdir) -> float:
    with np.load(Path(outdir) / "skeleton.npz") as d:
        return float(d["ok"].mean())


def has_workers_option(argv, env) -> bool:
    done = subprocess.run(argv + ["skeletonize", "--help"], capture_output=True, text=True, env=env)
    return "--workers" in done.stdout


def same_output(a, b) -> tuple[float, int]:
    """(largest |difference| of skeleton.npz ``points`` where both are finite, count of values finite
    in one output and NaN in the other)."""
    with np.load(Path(a) / "skeleton.npz") as x, np.load(Path(b) / "skeleton.npz") as y:
        p, q = x["points"], y["points"]
    if p.shape != q.shape:
        return float("inf"), -1
    both = np.isfinite(p) & np.isfinite(q)
    return (float(np.abs(p - q)[both].max()) if both.any() else 0.0), int((np.isfinite(p) != np.isfinite(q)).sum())


def settings(previous: str, pinned: bool):
    """[(label, code, src, extra argv, pinned), ...]: this checkout and the previous release, default
    workers and --workers 1 (when the code has the option), this checkout on one core with ``pinned``."""
    out = []
    codes = [("this checkout", None), (f"previous release {previous[:7]}", release.release_src(previous))]
    for code, src in codes:
        argv, env = sss_command(src)
        out.append((code, "2", src, [], False))
        if has_workers_option(argv, env):
            out.append((code, "2 (--workers 1)", src, ["--workers", "1"], False))
    if pinned:
        out.append(("this checkout", "1 (taskset -c 0)", None, [], True))
    return out


def run_speed(workdir: Path, repeat: int, previous: str = release.PREVIOUS, pinned: bool = False):
    rows, decode = [], []
    plan = settings(previous, pinned)
    for arms, (name, _) in VIDEOS.items():
        video = workdir / name
        best: dict = {}
        decodes = []
        for k, (code, cpus, src, extra, pin) in enumerate(plan):  # numba's on-disk cache filled, files warm
            argv, env = sss_command(src)
            base = argv + ["skeletonize", str(video), "-o", str(workdir / f"out{arms}_{k}"), "--arms", str(arms),
                           "--n-points", "1000", "--no-progress"]
            timed(base + ["--frames", "0:5"], False, env)
            startup, _, _ = timed(base + ["--frames", "0:1"], False, env)
            best[k] = dict(startup=startup)
        for _ in range(repeat):
            wall, _, stdout = timed([sys.executable, "-c", DECODE, str(video)], False)
            n, seconds = stdout.split()
            decodes.append(dict(video=name, cpus="2", fps=int(n) / float(seconds), fps_whole=int(n) / wall,
                                load=os.getloadavg()[0]))
            print(decodes[-1], flush=True)
            for k, (code, cpus, src, extra, pin) in enumerate(plan):
                argv, env = sss_command(src)
                out = workdir / f"out{arms}_{k}"
                load = os.getloadavg()[0]
                wall, cpu, _ = timed(argv + ["skeletonize", str(video), "-o", str(out), "--arms", str(arms),
                                             "--n-points", "1000", "--no-progress"] + extra, pin, env)
                print(dict(arms=arms, code=code, cpus=cpus, wall=round(wall, 2), cpu=round(cpu, 2),
                           load=load), flush=True)
                if "wall" not in best[k] or wall < best[k]["wall"]:
                    best[k].update(wall=wall, cpu=cpu, load=load)
        floor = max(decodes, key=lambda d: d["fps"])
        decode.append(floor)
        decode_s = N_FRAMES / floor["fps"]
        for k, (code, cpus, src, extra, pin) in enumerate(plan):
            b = best[k]
            rows.append(dict(arms=arms, code=code, cpus=cpus, wall=b["wall"], cpu=b["cpu"], fps=N_FRAMES / b["wall"],
                             cpu_fps=N_FRAMES / b["cpu"], load=b["load"], ok=ok_fraction(workdir / f"out{arms}_{k}"),
                             startup=b["startup"], ratio=b["wall"] / decode_s, decode_fps=floor["fps"]))
            twin = [j for j, other in enumerate(plan) if other[0] != code and other[1] == cpus and other[4] == pin]
            if src is None and twin:
                rows[-1]["same"] = same_output(workdir / f"out{arms}_{k}", workdir / f"out{arms}_{twin[0]}")
            print(rows[-1], flush=True)
    return rows, decode


# ------------------------------------------------------------------------------------------ profile

def layout():
    """The modules that hold each stage's name, in this release's layout (or in the one-module layout
    of releases up to a9b0238, for ``--breakdown-src``): a namespace with ``params`` (SkeletonParams),
    ``tracker`` (Tracker and the per-frame names it calls), ``segmenter`` (the Segmenter class or the
    Tracker, and the module whose foreground and body_mask it calls), ``curve_owner`` and ``curve_name``,
    ``time_owner`` (the module that calls ``travel_time``)."""
    from types import SimpleNamespace
    try:
        import sss.segment.segmenter as segmenter
        import sss.track.curves as curves
        import sss.track.tracker as tracker
        from sss.params import SkeletonParams
        return SimpleNamespace(SkeletonParams=SkeletonParams, Tracker=tracker.Tracker, tracker=tracker,
                               Segmenter=segmenter.Segmenter, segmenter=segmenter, curve_owner=tracker,
                               curve_name="smooth_curve", resample_owner=curves,
                               time_owner=curves if hasattr(curves, "travel_time") else tracker)
    except ImportError:
        import sss.skeletonize as sk
        return SimpleNamespace(SkeletonParams=sk.SkeletonParams, Tracker=sk.Tracker, tracker=sk, Segmenter=sk.Tracker,
                               segmenter=sk, curve_owner=sk.Tracker, curve_name="_curve", resample_owner=sk,
                               time_owner=sk)


def one_opencv_thread():
    """OpenCV on one thread, as the command's tracking loop runs it (releases before that: unchanged)."""
    try:
        from sss.run.sequential import one_opencv_thread as one
    except ImportError:
        return
    one()


def stage_breakdown(video: Path, arms: int, frames: int):
    """Mean ms per frame of each stage (frame 0 left out) and a cProfile summary."""
    one_opencv_thread()
    import sss.backtrack as bt
    import sss.fields as fields
    from sss.io.video import open_frames

    sk = layout()

    totals: dict[str, float] = {}
    originals, order = [], []

    def wrap(owner, attr, label):
        fn = getattr(owner, attr)
        originals.append((owner, attr, fn))
        order.append(label)

        def timed_fn(*a, **k):
            t = time.perf_counter()
            try:
                return fn(*a, **k)
            finally:
                totals[label] = totals.get(label, 0.0) + time.perf_counter() - t
        setattr(owner, attr, timed_fn)

    wrap(sk.Segmenter, "segment", "segmentation")
    wrap(sk.segmenter, "foreground", "  threshold (foreground)")
    wrap(sk.segmenter, "body_mask", "  components, holes (body_mask)")
    wrap(sk.tracker, "distance_field", "distance field D")
    wrap(sk.Tracker, "_basal_source", "basal point")
    wrap(sk.time_owner, "travel_time", "travel time T (FMM)")
    if hasattr(fields, "travel_time_fmm"):  # the compiled march (sss.fmm), scikit-fmm's as a fall-back
        wrap(fields, "travel_time_fmm", "  solver (compiled march, sss.fmm)")
        wrap(fields, "_solve", "  solver (scikit-fmm fall-back)")
    else:
        wrap(fields.skfmm, "travel_time", "  skfmm.travel_time solver")
    wrap(sk.tracker, "extend_outside", "extend T outside")
    wrap(sk.tracker, "track_tips", "tips")
    wrap(bt, "descend", "backtrack (RK2 descent)")
    wrap(bt, "refine_end", "tip refinement (ridge)")
    wrap(sk.curve_owner, sk.curve_name, "curve (smooth, cubic, resample)")
    try:
        params = sk.SkeletonParams(arms=arms, n_points=1000)
        tracker = sk.Tracker(params)
        with tempfile.TemporaryDirectory() as tmp:
            try:
                from sss.io.output import SkeletonWriter
            except ImportError:  # older layout
                from sss.output import SkeletonWriter
            writer = SkeletonWriter(tmp, arms, 1000)
            source = open_frames(video, frames=(0, frames))
            it = iter(source)
            decode = tracker_total = write = 0.0
            n = 0
            per_frame: dict[str, list] = {}
            last = {}
            while True:
                t0 = time.perf_counter()
                item = next(it, None)
                t1 = time.perf_counter()
                if item is None:
                    break
                index, gray = item
                result = tracker(gray, index)
                t2 = time.perf_counter()
                writer.add(index, result)
                t3 = time.perf_counter()
                if index == 0:  # automatic start: not a steady-state frame
                    totals.clear()
                    continue
                now = {"decode (read + grey)": t1 - t0, "tracker": t2 - t1, "output writer": t3 - t2}
                now.update({k: v - last.get(k, 0.0) for k, v in totals.items()})
                last = dict(totals)
                for k in set(per_frame) | set(now):
                    per_frame.setdefault(k, []).append(now.get(k, 0.0))
                decode += t1 - t0
                tracker_total += t2 - t1
                write += t3 - t2
                n += 1
            writer.close(source.fps, {})
        top = [k for k in order if not k.startswith("  ")]
        rest = tracker_total - sum(totals.get(k, 0.0) for k in top)
        stages = [("decode (read + grey)", decode)] + [(k, totals.get(k, 0.0)) for k in order] + \
            [("rest of the tracker (flags, bookkeeping)", rest), ("output writer", write)]
        total = decode + tracker_total + write
        tops = np.array(per_frame["tracker"]) - sum(np.array(per_frame.get(k, [0.0] * n)) for k in top)
        medians = {k: float(np.median(v)) for k, v in per_frame.items()}
        medians["rest of the tracker (flags, bookkeeping)"] = float(np.median(tops))
        stages = [(k, 1e3 * v / n, 100 * v / total, 1e3 * medians.get(k, 0.0)) for k, v in stages]
    finally:
        for owner, attr, fn in originals[::-1]:
            setattr(owner, attr, fn)
    profile = cprofile_top(video, arms, min(frames, 300))
    return stages, 1e3 * total / n, profile


def cprofile_top(video, arms, frames, top=15):
    from sss.io.video import open_frames

    sk = layout()

    tracker = sk.Tracker(sk.SkeletonParams(arms=arms, n_points=1000))
    decoded = list(open_frames(video, frames=(0, frames)))
    tracker(decoded[0][1], 0)
    prof = cProfile.Profile()
    prof.enable()
    for index, gray in decoded[1:]:
        tracker(gray, index)
    prof.disable()
    buf = io.StringIO()
    pstats.Stats(prof, stream=buf).sort_stats("tottime").print_stats(top)
    lines = [ln for ln in buf.getvalue().splitlines() if ln.strip()]
    start = next(i for i, ln in enumerate(lines) if ln.lstrip().startswith("ncalls"))
    return "\n".join(lines[start:start + top + 1])


def stage_ab(video: Path, arms: int, frames: int = 120, rounds: int = 15):
    """The replaced per-frame functions against the previous release's computations, interleaved in
    one process on the same frames' inputs (CPU ms per frame, median over ``rounds``): the travel time
    (scikit-fmm on a masked array, as before), the outside extension and the curve resampling. The
    NumPy references are kept in sss.fields / sss.curve; the results are checked to be identical."""
    import skfmm

    import sss.curve as curve
    import sss.fields as fields
    from sss.io.video import open_frames

    sk = layout()

    if not hasattr(fields, "extend_outside_numpy"):
        return None
    calls = {"tt": [], "rs": []}
    tt, rs = sk.time_owner.travel_time, sk.resample_owner.resample

    def spy_tt(mask, D, source, alpha, order=2):
        calls["tt"].append((mask, D, tuple(source), alpha, order))
        return tt(mask, D, source, alpha, order)

    def spy_rs(points, n):
        calls["rs"].append((np.array(points), n))
        return rs(points, n)

    sk.time_owner.travel_time, sk.resample_owner.resample = spy_tt, spy_rs
    try:
        tracker = sk.Tracker(sk.SkeletonParams(arms=arms, n_points=1000))
        for index, gray in open_frames(video, frames=(0, frames)):
            tracker(gray, index)
    finally:
        sk.time_owner.travel_time, sk.resample_owner.resample = tt, rs
    inputs = calls["tt"][1:]
    curves = calls["rs"][arms:]

    def old_travel_time(mask, D, source, alpha, order):  # the previous release's body of travel_time
        h, w = mask.shape
        sx, sy = source
        row, col = fields._nearest_body_pixel(mask, sx, sy)
        phi = np.ones((h, w))
        r0, r1 = max(int(sy) - 3, 0), min(int(sy) + 5, h)
        c0, c1 = max(int(sx) - 3, 0), min(int(sx) + 5, w)
        yy, xx = np.ogrid[r0:r1, c0:c1]
        phi[r0:r1, c0:c1] = np.hypot(xx - sx, yy - sy) - 1.0
        phi[row, col] = min(phi[row, col], -0.25)
        speed = np.exp(np.minimum(alpha * D, fields.MAX_EXPONENT), dtype=np.float64)
        return np.ma.filled(skfmm.travel_time(np.ma.MaskedArray(phi, ~mask), speed, order=order), np.nan)

    Ts = [(fields.travel_time(*args), args[0]) for args in inputs]
    same = all(np.array_equal(T, old_travel_time(*args), equal_nan=True) for (T, _), args in zip(Ts, inputs))
    same &= all(np.array_equal(fields.extend_outside(T, m), fields.extend_outside_numpy(T, m)) for T, m in Ts)
    same &= all(np.array_equal(curve.resample(p, n), curve.resample_numpy(p, n), equal_nan=True) for p, n in curves)
    per_frame = len(curves) / max(len(inputs), 1)
    pairs = {
        "travel time T": (lambda: [old_travel_time(*a) for a in inputs], lambda: [fields.travel_time(*a) for a in inputs]),
        "extend T outside": (lambda: [fields.extend_outside_numpy(T, m) for T, m in Ts],
                             lambda: [fields.extend_outside(T, m) for T, m in Ts]),
        "curve resampling (cubic)": (lambda: [curve.resample_numpy(p, n) for p, n in curves],
                                     lambda: [curve.resample(p, n) for p, n in curves]),
    }
    out = {}
    for name, (before, after) in pairs.items():
        tb, ta = [], []
        for _ in range(rounds):
            for fn, acc in ((before, tb), (after, ta)):
                t = time.process_time()
                fn()
                acc.append(time.process_time() - t)
        n = len(inputs)
        out[name] = (1e3 * float(np.median(tb)) / n, 1e3 * float(np.median(ta)) / n)
    return out, same, len(inputs), per_frame


# ------------------------------------------------------------------------------------------ report

def library_stamp() -> str:
    """Which version of the package was timed: a hash of its sources and their latest change."""
    import hashlib

    import sss

    files = sorted(Path(sss.__file__).parent.rglob("*.py"))
    digest = hashlib.sha1(b"".join(f.read_bytes() for f in files)).hexdigest()[:10]
    latest = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime(max(f.stat().st_mtime for f in files)))
    return f"sources of `sss` hashed {digest}, last changed {latest}"


def report(rows, decode, breakdowns, workdir, previous=release.PREVIOUS, ab=None):
    out = [f"Timed on {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {library_stamp()}.", "",
           f"Videos: {N_FRAMES} frames, 640x480, mp4 (mp4v), written by `python benchmarks/make_video.py "
           f"{workdir}/arm1.mp4 --shape s_shape --frames {N_FRAMES}` and `... {workdir}/star5.mp4 --shape star "
           f"--frames {N_FRAMES}`. Command timed: `sss skeletonize VIDEO -o OUT --arms A --n-points 1000 "
           "--no-progress` (automatic start), from this checkout's `src/` and, in the same rounds, from the "
           f"previous release's (`{previous[:10]}`, `benchmarks/release.py`); the default `--workers` is the "
           "number of CPUs the process may use, at most 4, so 2 chunks in parallel on 2 cores for a video of "
           "800 frames or more; `--workers 1` is the sequential path; best of the rounds. The decode floor "
           "(OpenCV `VideoCapture.read` + `cvtColor` to grey, nothing else, in-loop rate; in brackets the "
           "whole subprocess with Python start-up) is measured in the same rounds; x decode = the command's "
           "wall time / the decode time of the same file (issue 20's bar on 2 cores: 1 arm <= 3, 5 arms <= 5). "
           f"Machine: {os.cpu_count()} cores; the load average (1 min) at the run's start is given, "
           "as other processes share the cores. frames/CPU-s = frames / (user + sys time of the command). "
           "same output: the largest difference of skeleton.npz `points` from the previous release's run "
           "with the same `--workers` (px, where both are finite), and how many values are NaN in one only.",
           "",
           "| arms | code | cores | wall s | frames/s | decode frames/s | x decode | bar | CPU s | frames/CPU-s "
           "| ok | same output (max px, NaN differ) | load avg | start-up s (1 frame) |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        bar = 3 if r["arms"] == 1 else 5
        ratio = r.get("ratio")
        verdict = "(reported)"
        if ratio is not None and r["cpus"] == "2" and r.get("code", "this checkout") == "this checkout":
            verdict = f"<= {bar}x {'met' if ratio <= bar else 'NOT met'}"
        same = r.get("same")
        same = "" if same is None else f"{same[0]:.2g}, {same[1]}"
        out.append(f"| {r['arms']} | {r.get('code', 'this checkout')} | {r['cpus']} | {r['wall']:.1f} | "
                   f"**{r['fps']:.0f}** | {r.get('decode_fps', float('nan')):.0f} | "
                   f"{'' if ratio is None else f'{ratio:.1f}'} | {verdict} | {r['cpu']:.1f} | {r['cpu_fps']:.0f} | "
                   f"{r['ok']:.1%} | {same} | {r['load']:.1f} | {r['startup']:.1f} |")
    out += ["", "Decode floor, the best round:", "",
            "| video | cores | decode frames/s | load avg |", "|---|---|---|---|"]
    for d in decode:
        out.append(f"| {d['video']} | {d['cpus']} | {d['fps']:.0f} ({d['fps_whole']:.0f}) | {d['load']:.1f} |")
    for arms, (stages, per_frame, profile) in breakdowns.items():
        out += ["", f"Per-frame breakdown, {arms} arm(s) ({VIDEOS[arms][0]}, sequential, in-process, frame 0 "
                f"left out): {per_frame:.2f} ms per frame in all ({1e3 / per_frame:.0f} frames/s on one core "
                "without the decode/solve overlap). Indented rows are part of the row above. The median is "
                "less affected by other jobs' bursts on the shared cores than the mean.", "",
                "| stage | mean ms/frame | share of the mean | median ms/frame |", "|---|---|---|---|"]
        for name, ms, share, median in stages:
            label = name.replace("  ", "&nbsp;&nbsp;- ") if name.startswith("  ") else name
            out.append(f"| {label} | {ms:.2f} | {share:.0f} % | {median:.2f} |")
        out += ["", f"cProfile, {arms} arm(s), tracker only, sorted by own time:", "", "```", profile, "```"]
    if ab:
        out += ["", "The replaced functions against the previous release's computations, in one process on the "
                "same frames' inputs, alternated in rounds (CPU ms per frame, the median round; immune to "
                "other jobs' bursts between runs):", "",
                "| video | stage | previous release ms/frame | this checkout ms/frame | speed-up | same numbers |",
                "|---|---|---|---|---|---|"]
        for arms, (stages, same, n, _) in ab.items():
            for name, (before, after) in stages.items():
                out.append(f"| {VIDEOS[arms][0]} ({n} frames) | {name} | {before:.2f} | {after:.2f} | "
                           f"{before / after:.1f}x | {'bit for bit' if same else 'NO'} |")
    return "\n".join(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workdir", default="/tmp/sss_bench_speed")
    ap.add_argument("--repeat", type=int, default=2, help="runs per setting; the fastest is reported")
    ap.add_argument("--profile-frames", type=int, default=600)
    ap.add_argument("--previous", default=release.PREVIOUS, help="git ref of the release to compare with")
    ap.add_argument("--pinned", action="store_true", help="also this checkout on one core (taskset -c 0)")
    ap.add_argument("--breakdown-src", help="=PATH: the per-stage breakdown of the code in PATH (e.g. a "
                    "release_src folder) instead of this checkout's src/")
    ap.add_argument("--skip-runs", action="store_true",
                    help="only the per-stage breakdown (the command timings from the last full run)")
    ap.add_argument("--split", action="store_true",
                    help="issue 30's figures only: per video the whole command, the per-frame cost and the "
                    "start-up beside the decode of the same frames, back to back with --previous "
                    "(benchmarks/speed_split.py)")
    ap.add_argument("--videos", help="with --split: labels to run, comma-separated; a label's start names it "
                    "('larva' for 'larva, traced tail'; default all)")
    ap.add_argument("--write-docs", action="store_true")
    args = ap.parse_args()
    workdir = Path(args.workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    for arms, (name, shape) in VIDEOS.items():
        if not (workdir / name).exists():
            print(make_video(workdir / name, shape, N_FRAMES, (640, 480)), flush=True)
    if args.split:
        import speed_split

        speed_split.make_split_videos(workdir, N_FRAMES)
        labels = speed_split.labels_named(args.videos) if args.videos else None
        best, codes, n = speed_split.run_split(workdir, args.repeat, args.previous, labels, N_FRAMES)
        text = "\n".join([f"Timed on {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {library_stamp()}; "
                          f"load average {os.getloadavg()[0]:.1f} at the end.", ""] + speed_split.split_table(best, codes, n))
        print(text)
        if args.write_docs:
            update_docs("speed-split", f"Command: `python benchmarks/bench_speed.py --split --workdir {workdir} "
                        f"--repeat {args.repeat} --previous {args.previous[:10]} --write-docs`\n\n{text}")
        return
    import json

    cache = workdir / "speed_runs.json"
    if args.skip_runs and cache.exists():  # the last full run's figures
        rows, decode = json.loads(cache.read_text())
    elif args.skip_runs:
        rows, decode = [], []
    else:
        rows, decode = run_speed(workdir, args.repeat, args.previous, args.pinned)
        cache.write_text(json.dumps([rows, decode]))
    breakdowns = {arms: stage_breakdown(workdir / name, arms, args.profile_frames)
                  for arms, (name, _) in VIDEOS.items()}
    ab = {arms: stage_ab(workdir / name, arms) for arms, (name, _) in VIDEOS.items()}
    ab = {k: v for k, v in ab.items() if v is not None}
    text = report(rows, decode, breakdowns, workdir, args.previous, ab)
    print(text)
    if args.write_docs:
        update_docs("speed", f"Command: `python benchmarks/bench_speed.py --workdir {workdir} "
                    f"--repeat {args.repeat}{' --pinned' if args.pinned else ''} --write-docs`\n\n{text}")


if __name__ == "__main__":
    main()
