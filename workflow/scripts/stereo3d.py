"""3D skeletons from the front and side views (sss.stereo.run) and their error against the 3D truth."""
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.spatial import cKDTree

from sss.stereo import run
from sss.workflow_config import log_to


def resample(curve, n):
    """A polyline [M, 3] resampled to n points equally spaced by arc length."""
    s = np.concatenate(([0], np.cumsum(np.linalg.norm(np.diff(curve, axis=0), axis=1))))
    t = np.linspace(0, s[-1], n)
    return np.stack([np.interp(t, s, curve[:, i]) for i in range(curve.shape[1])], axis=1)


with log_to(snakemake.log[0]) as log:
    out = Path(snakemake.output.npz).parent
    result = run(Path(snakemake.input.front).parent, Path(snakemake.input.side).parent, out)
    with np.load(snakemake.input.truth) as d:
        truth = d["points"]
    pts, ok, frame = result["points"], np.asarray(result["ok"]), np.asarray(result["frame"])
    # point i against truth point i (both equally spaced), and against the nearest point of the truth
    # curve (blind to a skeleton a little longer or shorter at its ends than the truth centreline)
    err = [np.linalg.norm(pts[i] - resample(truth[f], pts.shape[1]), axis=1) if ok[i] else np.full(1, np.nan)
           for i, f in enumerate(frame)]
    near = [cKDTree(resample(truth[f], 10 * pts.shape[1])).query(pts[i])[0] if ok[i] else np.full(1, np.nan)
            for i, f in enumerate(frame)]
    table = pd.DataFrame({"frame": frame, "ok": ok, "mean_error_px": [np.mean(e) for e in err],
                          "max_error_px": [np.max(e) for e in err],
                          "curve_distance_px": [np.mean(e) for e in near]})
    table.to_csv(snakemake.output.error, index=False)
    log.info("3D: %d of %d frames ok, mean error %.3f px", ok.sum(), len(ok), table["mean_error_px"].mean())
