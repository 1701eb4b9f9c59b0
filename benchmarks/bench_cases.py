"""Skeletonize each synthetic case study and score it against the generator's ground truth.

For every case: mean and 99th-percentile distance from the extracted curves to the true centrelines
(points farther than one tip radius from the tip, and, where the curve runs to the body's basal end,
farther than one radius from the basal end), median and max tip distance to the silhouette's extreme
point, arm identity swaps, and the fraction of frames flagged. Generated data is cached in --work.

    python benchmarks/bench_cases.py [--quick] [--work /tmp/sss-cases] [--cases dead_trout brittle_star ...]
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from sss.params import SkeletonParams
from sss.run import skeletonize_video
from sss.synth import generate

VIEWS = {"stereo_arm": ["front", "side"]}


def params_from_meta(meta: dict, case_dir: Path) -> SkeletonParams:
    """The generator's suggested skeletonize parameters, as SkeletonParams (the workflow does the same)."""
    suggested = dict(meta["skeletonize"])
    if "basal_track" in suggested:
        suggested["basal_track"] = str(case_dir / suggested["basal_track"])
    if "basal_row" in suggested:
        row = suggested.pop("basal_row")
        suggested.setdefault("basal_mode", "fixed-row")
        suggested.setdefault("basal", [meta["frame_size"][0] / 2, row])
    known = SkeletonParams.__dataclass_fields__
    return SkeletonParams.from_dict({k: v for k, v in suggested.items() if k in known})


def score(skeleton: dict, truth: dict, exclude_basal: bool):
    points, tips, ok = skeleton["points"], skeleton["tips"], skeleton["ok"]
    centre, radius = truth["centerlines"], truth["radius"]
    errors, tip_errors, swaps = [], [], 0
    for f in range(len(points)):
        extremes = []
        for a in range(points.shape[1]):
            c, r = centre[f, a], radius[f, a]
            tangent = (c[-1] - c[-2]) / np.hypot(*(c[-1] - c[-2]))
            extremes.append(c[-1] + r[-1] * tangent)
            if not ok[f, a]:
                continue
            curve = points[f, a]
            keep = np.hypot(*(curve - extremes[-1]).T) > 2 * r[-1]
            if exclude_basal:
                keep &= np.hypot(*(curve - c[0]).T) > r[0] + 1
            errors.append(cKDTree(c).query(curve[keep])[0])
            tip_errors.append(np.hypot(*(tips[f, a] - extremes[-1])))
        good = ok[f]
        if good.sum() > 1:
            d = np.hypot(*(tips[f][good][:, None] - np.array(extremes)[None]).transpose(2, 0, 1))
            swaps += int((d.argmin(axis=1) != np.nonzero(good)[0]).any())
    errors = np.concatenate(errors) if errors else np.array([np.nan])
    return errors, np.array(tip_errors), swaps


def run_case(case: str, work: Path, quick: bool):
    case_dir = work / case
    if not (case_dir / "meta.json").exists():
        generate(case, case_dir, quick=quick)
    rows = []
    for view in VIEWS.get(case, [""]):
        view_dir = case_dir / view if view else case_dir
        meta = json.loads((view_dir / "meta.json").read_text()) if (view_dir / "meta.json").exists() else \
            json.loads((case_dir / "meta.json").read_text())["views"][view]
        meta.setdefault("frame_size", json.loads((case_dir / "meta.json").read_text()).get("frame_size"))
        params = params_from_meta(meta, view_dir)
        video = next(view_dir.glob("video.*"))
        tick = time.perf_counter()
        npz = skeletonize_video(video, work / f"{case}{'_' + view if view else ''}_skeleton", params,
                                progress=False, workers=2)
        seconds = time.perf_counter() - tick
        skeleton, truth = np.load(npz), np.load(view_dir / "truth.npz")
        errors, tips, swaps = score(skeleton, truth, exclude_basal=params.resolved_mode() == "end")
        rows.append((f"{case} {view}".strip(), len(skeleton["ok"]), errors, tips, swaps,
                     1 - skeleton["ok"].mean(), len(skeleton["ok"]) / seconds))
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--work", default="/tmp/sss-cases")
    ap.add_argument("--cases", nargs="*", default=["dead_trout", "brittle_star", "hydra", "soft_arm", "stereo_arm"])
    args = ap.parse_args()
    work = Path(args.work) / ("quick" if args.quick else "full")
    print("| case | frames | mean px | p99 px | tip median px | tip max px | swaps | flagged | frames/s |")
    print("|---|---|---|---|---|---|---|---|---|")
    for case in args.cases:
        for name, n, err, tips, swaps, flagged, fps in run_case(case, work, args.quick):
            print(f"| {name} | {n} | {np.nanmean(err):.3f} | {np.nanpercentile(err, 99):.3f} | "
                  f"{np.median(tips):.2f} | {tips.max():.2f} | {swaps} | {flagged:.1%} | {fps:.0f} |", flush=True)


if __name__ == "__main__":
    main()
