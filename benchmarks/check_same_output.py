"""Does this code give the same skeletons as the previous release? (the check for a restructuring)

Runs ``sss skeletonize`` of the previous release (``--ref``) and of this checkout (or ``--src``) on
the same inputs with the same options, into separate folders, and compares their outputs frame by
frame: the same frames, the same status and reason per frame and arm (frames.csv), the same NaN
pattern, and the largest |difference| of the curve points (and basal and tip points), in px.
Exits with status 1 when a difference exceeds ``--tolerance`` px, a reason differs, the frames or
NaN pattern differ, or a run fails.

    python benchmarks/check_same_output.py [--ref SHA] [--src PATH|REF] [--only NAME ...]
        [--jobs 2] [--tolerance 1e-6] [--workdir DIR] [--synth-frames 40]

Only what is stable across releases is used: the ``sss skeletonize`` command line and the
skeleton.npz / frames.csv formats (docs/formats.md). The one exception is a config entry with a
key the command line has no flag for (``paper_hydra``'s ``max_tip_jump``): that input is run through
the Python API of each release (``SkeletonParams.from_dict`` + ``skeletonize_video``, the way the
workflow runs it) in a small subprocess, marked ``api`` in the table.

Inputs:
- ``synth_<shape>_<given|auto>``: the synthetic accuracy set of benchmarks/bench_accuracy.py: every
  shape of ``sss.synth.shapes`` moving over ``--synth-frames`` frames (phase 2 pi i / frames, noise
  from ``default_rng(0)``), rendered once by the reference release's ``shapes.render`` into a
  lossless PNG folder; skeletonized with ``--arms n`` and either the given first-frame points
  (basal = the centreline's first point, tips = its last points, ``--basal-mode max-distance``:
  bench_accuracy's ``params_for``) or the automatic start;
- every recording in /work/shared/realdata with the defaults (no options), except the paper GIFs,
  which get the ``skeletonize:`` block of their entries in config/config.yaml (paper_dead_trout,
  paper_hydra); WormTracer's 1500 frames are cut to ``--frames 0:300`` (said in the table).

Releases up to a9b0238 do not reproduce themselves bit for bit: OpenCV 5.1's ``distanceTransform``
(DIST_L2, DIST_MASK_PRECISE) gives values ~5e-7 px apart from one call to the next, and a flipped tie
can move a curve by up to a pixel on some real recordings. ``sss.fields.distance_field`` rounds the
squared distance since; ``--deterministic-ref`` gives an older reference that one fix, to check a
change against it at 1e-6 px (the restructuring of issue 16: ``--deterministic-ref --src bb46932``). ``--repeat-ref`` runs the reference twice and
shows its own floor next to each input (docs/benchmarks.md).
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from release import PREVIOUS, REPO, release_src, sss_command  # noqa: E402

REALDATA = REPO.parent / "shared" / "realdata"
SHAPES = ["straight", "arc", "s_shape", "spiral", "star"]  # sss.synth.shapes.SHAPES, in its order


@dataclass
class Case:
    name: str
    input: Path
    flags: list = field(default_factory=list)   # sss skeletonize options (cli mode)
    api: dict | None = None                       # SkeletonParams.from_dict values (api mode)
    note: str = ""
    make: object = None                           # callable(ref_src) that writes the input first


# ---------------------------------------------------------------- inputs

_SYNTH = r"""
import json, sys
from pathlib import Path
import cv2
import numpy as np
from sss.synth import shapes
name, frames, out = sys.argv[1], int(sys.argv[2]), Path(sys.argv[3])
out.mkdir(parents=True, exist_ok=True)
rng = np.random.default_rng(0)           # as bench_accuracy.run_sequence (seed=0)
make = shapes.SHAPES[name]
first = make(0.0)
for i in range(frames):
    arms = make(2 * np.pi * i / max(frames, 1))
    cv2.imwrite(str(out / f"{i:05d}.png"), shapes.render(arms, rng))
start = {"arms": len(first), "basal": [float(v) for v in first[0][0][0]],
         "tips": [[float(v) for v in a[0][-1]] for a in first]}
(out.parent / (out.name + ".json")).write_text(json.dumps(start))
"""


def _synth_maker(shape: str, frames: int, folder: Path):
    def make(ref_src: Path):
        done = folder.parent / (folder.name + ".json")
        if not done.exists() or len(list(folder.glob("*.png"))) != frames:
            argv, env = sss_command(ref_src)
            subprocess.run([sys.executable, "-c", _SYNTH, shape, str(frames), str(folder)], env=env,
                           check=True)
        return json.loads(done.read_text())
    return make


def _config_block(case: str) -> dict:
    import yaml

    config = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    return dict(config["cases"][case]["skeletonize"])


def _hsv(v):
    return [str(int(x)) for x in list(v["lower"]) + list(v["upper"])]


def _num(x):
    return repr(float(x)) if isinstance(x, float) else str(x)


#: config key -> sss skeletonize flags (None: the command line has no such flag)
def yaml_to_flags(block: dict) -> list | None:
    """The ``skeletonize:`` block of a config entry as command-line options, or None when a key
    has no flag (then the Python API runs it)."""
    flags = []
    for key, value in block.items():
        opt = "--" + key.replace("_", "-")
        if key in ("roi", "basal"):
            flags += [opt] + [_num(v) for v in value]
        elif key == "tips":
            for tip in value:
                flags += ["--tip"] + [_num(v) for v in tip]
        elif key in ("include", "exclude"):
            for region in value:
                flat = [v for p in region for v in p] if isinstance(region[0], (list, tuple)) else region
                flags += [opt] + [_num(v) for v in flat]
        elif key in ("remove_colour", "colour_range"):
            flags += [opt] + _hsv(value)
        elif key == "frames":
            flags += [opt, f"{'' if value[0] is None else value[0]}:{'' if value[1] is None else value[1]}"]
        elif key in ("arms", "basal_mode", "basal_track", "track_point", "track_min_confidence", "threshold",
                     "noise_sigmas", "adaptive_block", "presmooth", "polarity", "background", "opening",
                     "closing", "masks", "alpha", "delta", "smooth", "smooth_ends", "n_points", "epsilon",
                     "channel"):
            flags += [opt, _num(value)]
        else:
            return None
    return flags


def cases(workdir: Path, synth_frames: int) -> list[Case]:
    out = []
    for shape in SHAPES:
        folder = workdir / "inputs" / f"synth_{shape}_{synth_frames}"
        make = _synth_maker(shape, synth_frames, folder)
        out.append(Case(f"synth_{shape}_given", folder, make=make, note=f"{synth_frames} frames rendered"))
        out.append(Case(f"synth_{shape}_auto", folder, make=make, note=f"{synth_frames} frames rendered"))
    r = REALDATA
    out += [Case("tierpsy", r / "tierpsy/test.avi"),
            Case("wormtracer", r / "wormtracer/WT_grayscale.avi", ["--frames", "0:300"],
                 note="frames 0:300 of 1500"),
            Case("trackter_trout", r / "trackter/trout.avi"),
            Case("trackter_sunfish", r / "trackter/sunfish_pect.avi"),
            Case("zebrafish_larva", r / "zebrafish_larva")]
    for name, gif in (("paper_dead_trout", "dead_trout.gif"), ("paper_hydra", "hydra.gif")):
        block = _config_block(name)
        flags = yaml_to_flags(block)
        out.append(Case(name, r / "inoue" / gif, flags or [], None if flags is not None else block,
                        note="config options" + ("" if flags is not None else
                                                 f" (api: {', '.join(k for k in block if yaml_to_flags({k: block[k]}) is None)})")))
    out.append(Case("zebrafish_dish", r / "zebrafish_dish"))
    return out


# ---------------------------------------------------------------- running

_API = r"""
import json, os, sys
try:
    from sss import SkeletonParams, skeletonize_video
except ImportError:
    from sss.skeletonize import SkeletonParams, skeletonize_video
values = json.loads(sys.argv[3])
for key in ("basal", "roi", "frames"):
    if values.get(key) is not None:
        values[key] = tuple(values[key])
if values.get("tips") is not None:
    values["tips"] = [tuple(t) for t in values["tips"]]
workers = min(4, len(os.sched_getaffinity(0)))   # the command line's default
skeletonize_video(sys.argv[1], sys.argv[2], SkeletonParams.from_dict(values), progress=False, workers=workers)
"""


def run_one(src: Path, case: Case, out: Path) -> tuple[bool, float, str]:
    """Skeletonize ``case`` with the code in ``src`` into ``out``; (succeeded, seconds, log path)."""
    out.mkdir(parents=True, exist_ok=True)
    for stale in ("skeleton.npz", "frames.csv"):
        (out / stale).unlink(missing_ok=True)
    argv, env = sss_command(src)
    if case.api is not None:
        cmd = [sys.executable, "-c", _API, str(case.input), str(out), json.dumps(case.api)]
    else:
        cmd = argv + ["skeletonize", str(case.input), "-o", str(out), "--no-progress"] + case.flags
    log = out.parent / f"{out.name}.log"
    t0 = time.perf_counter()
    with open(log, "w") as fh:
        fh.write(shlex.join(cmd) + "\n")
        fh.flush()
        rc = subprocess.run(cmd, env=env, stdout=fh, stderr=subprocess.STDOUT, cwd=str(out.parent)).returncode
    return rc == 0 and (out / "skeleton.npz").exists(), time.perf_counter() - t0, str(log)


# ---------------------------------------------------------------- comparing

def _reasons(path: Path) -> dict:
    """{frame: ((arm, status, reason), ...)} of a frames.csv."""
    rows: dict = {}
    with open(path, newline="") as fh:
        for row in csv.DictReader(fh):
            rows.setdefault(int(row["frame"]), []).append((int(row["arm"]), row["status"], row["reason"]))
    return {f: tuple(sorted(v)) for f, v in rows.items()}


def compare(a: Path, b: Path) -> dict:
    """Frame-by-frame comparison of two sss skeletonize output folders."""
    A, B = np.load(a / "skeleton.npz"), np.load(b / "skeleton.npz")
    fa, fb = A["frame"], B["frame"]
    common, ia, ib = np.intersect1d(fa, fb, return_indices=True)
    res = {"frames": f"{len(fa)}" if len(fa) == len(fb) else f"{len(fa)} vs {len(fb)}",
           "compared": len(common), "same_frames": bool(np.array_equal(fa, fb))}
    nan_same, diff, shape_same = True, 0.0, True
    for key in ("points", "basal", "tips"):
        x, y = A[key], B[key]
        if x.shape[1:] != y.shape[1:]:
            shape_same = False
            continue
        x, y = x[ia].astype(np.float64), y[ib].astype(np.float64)
        nx, ny = np.isnan(x), np.isnan(y)
        nan_same &= bool(np.array_equal(nx, ny))
        both = ~nx & ~ny
        if both.any():
            d = float(np.max(np.abs(x[both] - y[both])))
            diff = max(diff, d)
            if key == "points":
                res["max_points"] = d
    res["max_diff"] = diff if shape_same else math.inf
    res["nan_same"] = nan_same and shape_same
    res["ok_same"] = A["ok"].shape == B["ok"].shape and bool(np.array_equal(A["ok"][ia], B["ok"][ib]))
    ra, rb = _reasons(a / "frames.csv"), _reasons(b / "frames.csv")
    res["reasons_differ"] = sorted(f for f in set(ra) | set(rb) if ra.get(f) != rb.get(f))
    return res


def _fmt_frames(frames: list) -> str:
    """[3, 4, 5, 9] -> '4 (3-5, 9)'."""
    if not frames:
        return "0"
    spans, start = [], frames[0]
    for prev, cur in zip(frames, frames[1:] + [None]):
        if cur != prev + 1:
            spans.append(f"{start}" if start == prev else f"{start}-{prev}")
            start = cur
    text = ", ".join(spans[:6]) + (", ..." if len(spans) > 6 else "")
    return f"{len(frames)} ({text})"


# ---------------------------------------------------------------- main

#: the distance field of releases up to a9b0238, and issue 16's deterministic one
OLD_D = "    return cv2.distanceTransform(mask.view(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)\n"
NEW_D = ("    D = cv2.distanceTransform(mask.view(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)\n"
         "    return np.sqrt(np.rint(D * D, out=D), out=D)\n")


def deterministic_copy(src: Path) -> Path:
    """A copy of the release ``src`` whose distance field is the same on every run (the fix of issue
    16, the only change); ``src`` itself when it has the fix already."""
    fields = (src / "sss" / "fields.py").read_text()
    if OLD_D not in fields:
        return src
    copy = src.parent.with_name(src.parent.name + "-deterministic") / "src"
    if not copy.is_dir():
        shutil.copytree(src, copy)
        (copy / "sss" / "fields.py").write_text(fields.replace(OLD_D, NEW_D))
    return copy


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ref", default=PREVIOUS, help="the release to compare with (git ref; default release.PREVIOUS)")
    ap.add_argument("--src", help="the code to check: a src folder, or a git ref whose src/ is extracted "
                                  "(default: this checkout's src/)")
    ap.add_argument("--only", nargs="+", metavar="NAME", help="run only these inputs (names or prefixes, e.g. synth)")
    ap.add_argument("--jobs", type=int, default=1, help="runs at a time (2: the two releases in parallel)")
    ap.add_argument("--tolerance", type=float, default=1e-6, help="largest |difference| allowed, px (default 1e-6)")
    ap.add_argument("--workdir", type=Path, default=Path(tempfile.gettempdir()) / "sss_same_output")
    ap.add_argument("--synth-frames", type=int, default=40, help="frames of each synthetic clip (default 40)")
    ap.add_argument("--repeat-ref", action="store_true",
                    help="also run the reference a second time and show its own run-to-run difference "
                         "(the noise floor; OpenCV's distanceTransform is not bit-reproducible)")
    ap.add_argument("--deterministic-ref", action="store_true",
                    help="give the reference the distance field of issue 16 (rounded squared distance), so a "
                         "release older than that fix reproduces itself and can be checked at 1e-6 px")
    ap.add_argument("--list", action="store_true", help="list the inputs and exit")
    args = ap.parse_args(argv)

    ref_sha = subprocess.run(["git", "-C", str(REPO), "rev-parse", args.ref], check=True, capture_output=True,
                             text=True).stdout.strip()
    ref_src = release_src(ref_sha)
    if args.deterministic_ref:
        ref_src = deterministic_copy(ref_src)
    if args.src is None:
        new_src, new_label = REPO / "src", f"this checkout ({REPO / 'src'})"
    elif Path(args.src).is_dir():
        new_src = Path(args.src).resolve()
        new_label = str(new_src)
    else:
        new_src = release_src(args.src)
        new_label = f"{args.src} ({new_src})"
    workdir = args.workdir.resolve()

    todo = cases(workdir, args.synth_frames)
    if args.list:
        for c in todo:
            print(f"{c.name:24s} {c.input}  {shlex.join(c.flags) if c.api is None else 'api ' + json.dumps(c.api)}")
        return 0
    if args.only:
        todo = [c for c in todo if any(c.name == o or c.name.startswith(o) for o in args.only)]
        if not todo:
            ap.error(f"--only {' '.join(args.only)}: no such input (see --list)")

    print(f"reference: {ref_sha[:12]} ({ref_src})\nchecked:   {new_label}\nworkdir:   {workdir}", flush=True)
    for c in todo:
        if c.make is not None:
            start = c.make(ref_src)
            n = start["arms"]
            if c.name.endswith("_given"):
                c.flags = ["--arms", str(n), "--basal", *map(_num, start["basal"])]
                for tip in start["tips"]:
                    c.flags += ["--tip", *map(_num, tip)]
                c.flags += ["--basal-mode", "max-distance"]
            else:
                c.flags = ["--arms", str(n)]

    sides = [("ref", ref_src), ("new", new_src)] + ([("ref2", ref_src)] if args.repeat_ref else [])
    tasks = [(c, side, src) for c in todo for side, src in sides]
    t0 = time.perf_counter()
    with ThreadPoolExecutor(max(1, args.jobs)) as pool:
        results = list(pool.map(lambda t: run_one(t[2], t[0], workdir / t[1] / t[0].name), tasks))
    runs = {(t[0].name, t[1]): r for t, r in zip(tasks, results)}

    header = ["input", "mode", "frames", "frames compared", "max diff px", "NaN pattern",
              "frames whose reasons differ", "s ref / new", "note", "result"]
    if args.repeat_ref:
        header.insert(-2, "ref vs ref: max diff px, reasons differ")
    rows, failed = [], False
    for c in todo:
        (ok_a, s_a, log_a), (ok_b, s_b, log_b) = runs[(c.name, "ref")], runs[(c.name, "new")]
        mode = "api" if c.api is not None else "cli"
        times = f"{s_a:.0f} / {s_b:.0f}"
        if not (ok_a and ok_b):
            failed = True
            which = " and ".join(s for s, ok, log in (("ref", ok_a, log_a), ("new", ok_b, log_b)) if not ok)
            rows.append([c.name, mode, "-", "-", "-", "-", "-", times] + (["-"] if args.repeat_ref else [])
                        + [f"{which} run failed: {log_b if not ok_b else log_a}", "FAIL"])
            continue
        r = compare(workdir / "ref" / c.name, workdir / "new" / c.name)
        bad = (r["max_diff"] > args.tolerance or r["reasons_differ"] or not r["same_frames"]
               or not r["nan_same"] or not r["ok_same"])
        failed |= bool(bad)
        floor = []
        if args.repeat_ref:
            if runs[(c.name, "ref2")][0]:
                f = compare(workdir / "ref" / c.name, workdir / "ref2" / c.name)
                floor = [f"{f['max_diff']:.3g}, {len(f['reasons_differ'])}"]
            else:
                floor = ["second run failed"]
        rows.append([c.name, mode, r["frames"], str(r["compared"]), f"{r['max_diff']:.3g}",
                     "same" if r["nan_same"] else "differs", _fmt_frames(r["reasons_differ"]), times] + floor
                    + [c.note + ("" if r["ok_same"] else "; ok differs"), "FAIL" if bad else "pass"])

    print(f"\n| {' | '.join(header)} |\n|{'---|' * len(header)}")
    for row in rows:
        print(f"| {' | '.join(row)} |")
    print(f"\n{sum(r[-1] == 'pass' for r in rows)} of {len(rows)} inputs the same within {args.tolerance:g} px "
          f"({time.perf_counter() - t0:.0f} s); max diff covers points, basal and tips of the frames both have.")
    again = [sys.executable, str(Path(__file__).resolve()), "--ref", ref_sha,
             "--src", str(args.src if args.src and not Path(args.src).is_dir() else new_src),
             "--workdir", str(workdir), "--jobs", str(args.jobs), "--tolerance", f"{args.tolerance:g}",
             "--synth-frames", str(args.synth_frames)] + (["--only", *args.only] if args.only else []) \
        + (["--repeat-ref"] if args.repeat_ref else []) + (["--deterministic-ref"] if args.deterministic_ref else [])
    print("reproduce:", shlex.join(again))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
