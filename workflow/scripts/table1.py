"""Table 1 rows of one synthetic case: this pipeline against scikit-image skeletonize + skan longest
path (sss.baseline) on the same frames: error against the ground truth, length coverage, frames/s,
points set by hand."""
import json
import time
from pathlib import Path

import numpy as np
import pandas as pd

from sss.baseline import skimage_frame
from sss.io.skeleton_file import load_skeleton, params_from_skeleton, source_video
from sss.io.video import open_frames
from sss.synth.shapes import curve_errors
from sss.cases.config import log_to


def length(c):
    return float(np.linalg.norm(np.diff(c, axis=0), axis=1).sum())


def score(curves, truth, radius, times_ms, method, case, hand):
    err, cover, failed = [], [], 0
    for curve, cl, r in zip(curves, truth, radius):
        if curve is None or not np.isfinite(curve).all():
            failed += 1
            continue
        err.append(curve_errors(curve, cl, r))
        cover.append(length(curve) / length(cl))
    e = np.concatenate(err) if err else np.array([np.nan])
    return dict(case=case, method=method, frames=len(curves), failed_frames=failed,
                mean_error_px=float(np.mean(e)), p99_error_px=float(np.percentile(e, 99)),
                length_coverage=float(np.mean(cover)) if cover else np.nan,
                frames_per_s=float(1e3 / np.mean(times_ms)), points_by_hand=hand)


with log_to(snakemake.log[0]) as log:
    case = snakemake.wildcards.case
    sk = load_skeleton(snakemake.input.skeleton)
    with np.load(snakemake.input.truth) as d:
        truth_cl, truth_r = d["centerlines"][:, 0], d["radius"][:, 0]
    frames_csv = pd.read_csv(snakemake.input.frames)
    meta = json.loads(Path(snakemake.input.meta).read_text())
    suggested = {**meta.get("skeletonize", {}), **(snakemake.params.get("overrides") or {})}
    if sk["params"]["basal_mode"] == "track":
        hand = f"{len(sk['frame'])} (annotated basal track, every frame)"
    else:
        hand = str(int(suggested.get("basal") is not None) + len(suggested.get("tips") or []))
    picks = np.unique(np.linspace(0, len(sk["frame"]) - 1, snakemake.params.n_frames).astype(int))
    frames = sk["frame"][picks]
    ours = [sk["points"][k, 0] if sk["ok"][k, 0] else None for k in picks]
    rows = [score(ours, truth_cl[frames], truth_r[frames], frames_csv["ms"].to_numpy(),
                  "Soft Skeleton Solver (this pipeline)", case, hand)]
    p = params_from_skeleton(snakemake.input.skeleton)
    video = source_video(snakemake.input.get("video") or snakemake.input.meta)
    wanted = set(int(f) for f in frames)
    grays = {i: g for i, g in open_frames(video, p.roi, (int(frames[0]), int(frames[-1]) + 1), p.channel)
             if i in wanted}
    curves, ms = [], []
    for f in frames:  # timed like the skeletonizer's frames.csv: the per-frame work, not the decoding
        t0 = time.perf_counter()
        c = skimage_frame(grays[int(f)], 1, p.threshold, sk["params"]["polarity"], p.min_area)
        ms.append(1e3 * (time.perf_counter() - t0))
        curves.append(None if c is None else c[0])
    rows.append(score(curves, truth_cl[frames], truth_r[frames], ms,
                      "scikit-image skeletonize + skan longest path", case, "0 (no basal/tip identity)"))
    pd.DataFrame(rows).to_csv(snakemake.output[0], index=False)
    log.info("%s", pd.DataFrame(rows).to_string())
