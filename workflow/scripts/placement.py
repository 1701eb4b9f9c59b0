"""Sensor placement (sss.analysis.placement): rule `placement` writes placement.csv, rule
`placement_figure` draws it (sss.plots.placement) on a frame of the arm."""
import json
from pathlib import Path

import numpy as np
import pandas as pd

from sss.cases.config import log_to


def sensor_positions(meta):
    """Arc-length fractions of the actual sensors (sensor_positions.json next to a generator's
    meta.json), or None."""
    meta = [meta] if isinstance(meta, str) else list(meta)      # one path, or none for a video case
    path = Path(meta[0]).parent / "sensor_positions.json" if meta else None
    return np.asarray(json.loads(path.read_text())["arc_length_fraction"]) if path and path.exists() else None


def bent_frame(points, ok, n_first=2000):
    """Row of the frame (among the first ``n_first``) whose tip is farthest sideways from its base."""
    p = points[:n_first, 0]
    side = np.abs(p[:, -1, 0] - p[:, 0, 0])
    return int(np.nanargmax(np.where(ok[:n_first, 0], side, -np.inf)))


def table(log):
    from sss.analysis.placement import (
        placement_table,
        sensors_matched,
        surrogate_rank_correlation,
    )

    m, p = snakemake.params.memory, snakemake.params.placement
    with np.load(snakemake.input.features) as d:
        states, u, sensors = d["states"], d["u"], d["sensors"]
    n_candidates = min(p["n_candidates"], states.shape[1] // 2)
    if n_candidates < p["n_candidates"]:
        log.warning("only %d tangent vectors: %d candidate positions", states.shape[1] // 2, n_candidates)
    out = placement_table(states, u, m["k"], sensors=sensors if sensors.shape[1] else None,
                          sensor_positions=sensor_positions(snakemake.input.meta),
                          k_max=p["k_max"], trials=m["trials"], n_candidates=n_candidates, kind=p["kind"],
                          delays=range(m["delays"] + 1), n_train=m["n_train"], n_eval=m["n_eval"],
                          washout=m["washout"], seed=m["seed"], n_jobs=snakemake.threads, score=p["score"])
    out.to_csv(snakemake.output[0], index=False)
    log.info("surrogate vs exact capacity (random placements): %s", surrogate_rank_correlation(out))
    log.info("sizes that reach the sensors: %s", sensors_matched(out))
    summary = out.groupby(["method", "k"])["capacity_corrected"].agg(["mean", "std", "min", "max"])
    log.info("capacity_corrected by method and k:\n%s", summary.to_string())


def figure(log):
    from sss.io.skeleton_file import load_skeleton, source_video
    from sss.plots.figures import read_frames, save
    from sss.plots.placement import placement_figure

    sk = load_skeleton(snakemake.input.skeleton)
    row = bent_frame(sk["points"], sk["ok"])
    frame = int(sk["frame"][row])
    gray = read_frames(source_video(snakemake.input.source), [frame])[frame]
    fig = placement_figure(pd.read_csv(snakemake.input.table), gray, sk["points"][row, 0], snakemake.wildcards.case,
                           sensor_positions=sensor_positions(snakemake.input.meta))
    save(fig, list(snakemake.output))
    log.info("frame %d; wrote %s", frame, ", ".join(snakemake.output))


with log_to(snakemake.log[0]) as log:
    (figure if snakemake.rule == "placement_figure" else table)(log)
