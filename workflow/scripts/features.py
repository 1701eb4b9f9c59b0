"""State features for the memory task: tangent vectors x_i = r_(i+k) - r_i of the full skeleton,
sampled once per input step, with the input u and the sensor signals at the same frames."""
import numpy as np
import pandas as pd

from sss.analysis import tangent_features
from sss.io.skeleton_file import open_points
from sss.cases.config import find_file, log_to

with log_to(snakemake.log[0]) as log:
    m, src = snakemake.params.memory, snakemake.params.source
    tau = m["tau_state"]
    offset = tau - 1 if m["sample_offset"] is None else m["sample_offset"]
    if "synth" in src:
        from pathlib import Path
        data = Path(snakemake.input.meta).parent
        input_csv, sensors_csv = data / "input.csv", data / "sensors.csv"
    else:
        input_csv = find_file(src["input"], snakemake.params.search)
        sensors_csv = find_file(src["sensors"], snakemake.params.search) if "sensors" in src else None
    points = open_points(snakemake.input.skeleton)                 # [frames, arms, N, 2], memory-mapped
    with np.load(snakemake.input.skeleton) as d:
        frame, ok = d["frame"], d["ok"][:, 0]
    rows = np.arange(offset, len(frame), tau)
    states = tangent_features(np.asarray(points[rows, 0], np.float32), m["k"])
    bad = ~np.isfinite(states).all(axis=1) | ~ok[rows]
    if bad.any():   # a flagged frame keeps the previous step's state (logged)
        states = pd.DataFrame(np.where(bad[:, None], np.nan, states)).ffill().bfill().to_numpy(np.float32)
        log.warning("%d of %d sampled frames were flagged; their state is the previous step's", bad.sum(), len(rows))
    u = pd.read_csv(input_csv).set_index("frame").iloc[:, 0].reindex(frame[rows]).to_numpy()
    sensors = (pd.read_csv(sensors_csv).set_index("frame").reindex(frame[rows]).to_numpy(np.float32)
               if sensors_csv else np.zeros((len(rows), 0), np.float32))
    np.savez(snakemake.output[0], states=states.astype(np.float32), u=u, sensors=sensors,
             frame=frame[rows], flagged=bad)
    log.info("states %s (k = %d, every %d frames from frame %d), sensors %s", states.shape, m["k"], tau,
             offset, sensors.shape)
