"""Each segmentation method on each real recording and on the synthetic cases.

Methods: ``auto`` (the default: hysteresis, or adaptive on a lightly blurred frame where the masks say
hysteresis misses part of the body; the row says what it chose), the thresholds otsu, triangle,
hysteresis and adaptive, and a median
background image (the median of 50 frames spread over the whole video, handed to sss as a background
image file so that short excerpts use it too). Every other setting is the one of
tests/test_real_references.py SETTINGS: the defaults, but for the dead trout's ROI and inpainted line
and each dish larva's include rectangle.

Real recordings (../shared/realdata), against the reference frames read by eye
(tests/data/real_references.csv):
- ms/frame and fraction ok on the first --frames frames, run as one sequence;
- median length / reference: over the ok reference frames, each tracked on the 8 frames before it
  (as in the test);
- ends ok: the fraction of the ok reference frames whose two ends lie within 2 x the reading's
  uncertainty of the reference ends (tests/test_real_references.py end_errors);
- short / head off: the ok reference frames under 90 % of the reference length, and those whose head
  end is farther than that tolerance from the reference head (between a larva's eyes).

Synthetic cases (sss.synth, --quick sizes, the first --synth-frames frames), scored against the
generator's ground truth as benchmarks/bench_cases.py does: ms/frame, fraction ok, and the mean
distance from the ok curves to the true centrelines.

    python benchmarks/bench_segmentation.py [--frames 60] [--synth-frames 60] [--work /tmp/sss-seg] [--write-docs]
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import cv2
import numpy as np
import pandas as pd

from sss.errors import InputError
from sss.params import SkeletonParams
from sss.run import skeletonize_video
from sss.run.sequential import background_model
from sss.synth import generate

HERE = Path(__file__).resolve().parent
sys.path[:0] = [str(HERE), str(HERE.parent / "tests")]
from bench_baseline import update_docs  # noqa: E402
from bench_cases import params_from_meta, score  # noqa: E402
from test_real_references import (  # noqa: E402
    END_TOLERANCE,
    HEAD_KNOWN,
    REAL,
    SETTINGS,
    curve_length,
    end_errors,
    reference_rows,
    skeletonize_reference_frame,
    source_of,
)

METHODS = ["auto", "otsu", "triangle", "hysteresis", "adaptive", "median background"]
#: also runnable (--methods): threshold auto on the frames less their temporal floor (background: temporal)
EXTRA_METHODS = ["temporal background"]
SYNTH_CASES = ["dead_trout", "brittle_star", "hydra", "soft_arm"]


def method_settings(method: str, background_png: Path | None) -> dict:
    """The SkeletonParams keys that select ``method``."""
    if method == "median background":
        return {"background": str(background_png)}
    if method == "temporal background":
        return {"background": "temporal"}
    return {"threshold": method}


def median_background_png(source, settings: dict, path: Path) -> Path:
    """Write sss's median background of the whole video (50 frames spread over it) as a PNG."""
    params = SkeletonParams(**{**settings, "background": "median"})
    path.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(path), np.clip(background_model(params, source).image, 0, 255).astype(np.uint8))
    return path


def bench_real(recording: str, method: str, frames: int, work: Path) -> dict:
    base = dict(SETTINGS[recording])
    base.pop("threshold", None)
    background_png = median_background_png(source_of(recording), base, work / "background.png") \
        if method == "median background" else None
    settings = {**base, **method_settings(method, background_png)}
    out = work / "sequence"
    tick = time.perf_counter()
    try:
        npz = skeletonize_video(source_of(recording), out, SkeletonParams(**settings, frames=(0, frames)),
                                progress=False, preview=False)
    except InputError as exc:
        return {"error": str(exc)}
    seconds = time.perf_counter() - tick
    table = pd.read_csv(out / "frames.csv", keep_default_na=False)
    chosen = json.loads(str(np.load(npz)["params"])).get("segmentation", {}).get("chosen")
    ratios, ends_ok, heads_off = [], [], []
    for row in reference_rows(recording).itertuples():
        try:
            ok, _, curve = skeletonize_reference_frame(recording, int(row.frame), work / f"ref{row.frame}", settings)
        except InputError:
            continue
        if ok:
            ratios.append(curve_length(curve) / row.length_px)
            errors = end_errors(curve, row, recording in HEAD_KNOWN)
            ends_ok.append(max(errors) <= END_TOLERANCE * row.uncertainty_px)
            heads_off.append(recording in HEAD_KNOWN and errors[0] > END_TOLERANCE * row.uncertainty_px)
    n_refs = len(reference_rows(recording))
    return {"ms": 1e3 * seconds / len(table), "ok": float((table.status == "ok").mean()),
            "length": float(np.median(ratios)) if ratios else np.nan, "refs_ok": len(ends_ok), "refs": n_refs,
            "ends": float(np.mean(ends_ok)) if ends_ok else np.nan, "chosen": chosen,
            "short": int(np.sum(np.array(ratios) < 0.9)), "heads_off": int(np.sum(heads_off))}


def bench_synthetic(case: str, method: str, frames: int, work: Path) -> dict:
    case_dir = work / "synth" / case
    if not (case_dir / "meta.json").exists():
        generate(case, case_dir, quick=True)
    meta = json.loads((case_dir / "meta.json").read_text())
    params = params_from_meta(meta, case_dir)
    background_png = None
    if method == "median background":
        base = {k: v for k, v in vars(params).items() if k in ("roi", "channel")}
        background_png = median_background_png(next(case_dir.glob("video.*")), base, work / f"{case}_bg.png")
    settings = {**vars(params), **method_settings(method, background_png), "frames": (0, frames)}
    tick = time.perf_counter()
    try:
        npz = skeletonize_video(next(case_dir.glob("video.*")), work / f"{case}_{method.replace(' ', '_')}",
                                SkeletonParams(**settings), progress=False, preview=False)
    except InputError as exc:
        return {"error": str(exc)}
    except ValueError as exc:  # a traceback sss should not give (reported, so the table still shows it)
        return {"error": f"traceback: ValueError: {exc}"}
    seconds = time.perf_counter() - tick
    skeleton, truth = np.load(npz), np.load(case_dir / "truth.npz")
    errors, _, _ = score(skeleton, truth, exclude_basal=params.resolved_mode() == "end")
    return {"ms": 1e3 * seconds / len(skeleton["ok"]), "ok": float(skeleton["ok"].mean()),
            "error": None, "mean_px": float(np.nanmean(errors))}


def fmt(value, pattern):
    return "-" if value is None or (isinstance(value, float) and np.isnan(value)) else pattern.format(value)


def real_table(rows) -> str:
    lines = ["| recording | method | ms/frame | ok | median length / reference | ends within tolerance (ok refs) "
             "| short / head off (ok refs) |", "|---|---|---|---|---|---|---|"]
    for recording, method, r in rows:
        if "error" in r:
            lines.append(f"| {recording} | {method} | error: {r['error'][:90]} | | | |")
            continue
        label = f"auto: {r['chosen']}" if method == "auto" and r.get("chosen") else method
        lines.append(f"| {recording} | {label} | {r['ms']:.1f} | {r['ok']:.0%} | {fmt(r['length'], '{:.3f}')} | "
                     f"{fmt(r['ends'], '{:.0%}')} ({r['refs_ok']} of {r['refs']}) | {r['short']} / {r['heads_off']} |")
    return "\n".join(lines)


def synthetic_table(rows) -> str:
    lines = ["| case (quick) | method | ms/frame | ok | mean error px (ok curves) |", "|---|---|---|---|---|"]
    for case, method, r in rows:
        if r.get("error"):
            lines.append(f"| {case} | {method} | error: {r['error'][:90]} | | |")
            continue
        lines.append(f"| {case} | {method} | {r['ms']:.1f} | {r['ok']:.0%} | {fmt(r['mean_px'], '{:.3f}')} |")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=60, help="frames of each real recording run as one sequence")
    ap.add_argument("--synth-frames", type=int, default=60, help="frames of each synthetic case")
    ap.add_argument("--work", default="/tmp/sss-seg")
    ap.add_argument("--recordings", nargs="*", default=list(SETTINGS))
    ap.add_argument("--cases", nargs="*", default=SYNTH_CASES)
    ap.add_argument("--methods", nargs="*", default=METHODS)
    ap.add_argument("--write-docs", action="store_true", help="write the tables into docs/benchmarks.md")
    args = ap.parse_args()
    if not REAL.exists():
        sys.exit(f"bench_segmentation: {REAL} (the real recordings) is missing")
    work = Path(args.work)
    real_rows, synth_rows = [], []
    for recording in args.recordings:
        for method in args.methods:
            r = bench_real(recording, method, args.frames, work / Path(recording).stem / method.replace(" ", "_"))
            real_rows.append((recording, method, r))
            print(real_rows[-1], flush=True)
    for case in args.cases:
        for method in args.methods:
            synth_rows.append((case, method, bench_synthetic(case, method, args.synth_frames, work)))
            print(synth_rows[-1], flush=True)
    text = "\n\n".join([real_table(real_rows), synthetic_table(synth_rows)])
    print(text)
    if args.write_docs:
        load = os.getloadavg()[0]
        update_docs("segmentation", f"`python benchmarks/bench_segmentation.py --frames {args.frames} --synth-frames "
                    f"{args.synth_frames} --write-docs` (load average {load:.1f} while it ran)\n\n{text}")


if __name__ == "__main__":
    main()
