"""3D skeletons from the front and side views (sss.stereo.run) and their error against the 3D truth."""
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.spatial import cKDTree

from sss.stereo import run
from sss.cases.config import log_to


def arc(curve):
    return np.concatenate(([0], np.cumsum(np.linalg.norm(np.diff(curve, axis=0), axis=1))))


def at_arc_length(curve, s):
    """Points of a polyline [M, 3] at arc lengths ``s`` (px) from its first point."""
    a = arc(curve)
    return np.stack([np.interp(s, a, curve[:, i]) for i in range(curve.shape[1])], axis=1)


def point_errors(points, truth):
    """Distance between the points at the same arc length from the basal point, along the truth's
    length: the skeleton runs on to the silhouette's extreme point, the truth ends at the tip cap's
    centre (docs/formats.md), and that part is left out as in the 2D accuracy measure."""
    s = np.linspace(0, arc(truth)[-1], len(points))
    return np.linalg.norm(at_arc_length(points, s) - at_arc_length(truth, s), axis=1)


with log_to(snakemake.log[0]) as log:
    out = Path(snakemake.output.npz).parent
    result = run(Path(snakemake.input.front).parent, Path(snakemake.input.side).parent, out)
    with np.load(snakemake.input.truth) as d:
        truth = d["points"]
    pts, ok, frame = result["points"], np.asarray(result["ok"]), np.asarray(result["frame"])
    # point to point (same arc length from the basal point), and to the nearest point of the truth curve
    err = [point_errors(pts[i], truth[f]) if ok[i] else np.full(1, np.nan) for i, f in enumerate(frame)]
    near = [cKDTree(at_arc_length(truth[f], np.linspace(0, arc(truth[f])[-1], 10 * pts.shape[1])))
            .query(pts[i])[0] if ok[i] else np.full(1, np.nan) for i, f in enumerate(frame)]
    table = pd.DataFrame({"frame": frame, "ok": ok, "mean_error_px": [np.mean(e) for e in err],
                          "max_error_px": [np.max(e) for e in err],
                          "curve_distance_px": [np.mean(e) for e in near]})
    table.to_csv(snakemake.output.error, index=False)
    log.info("3D: %d of %d frames ok, mean error %.3f px", ok.sum(), len(ok), table["mean_error_px"].mean())
