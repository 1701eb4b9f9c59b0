"""The Fig. 4 sweep (sss.analysis.sweep) plus the sensor reconstructions of one subset for Fig. 4B."""
import numpy as np
import pandas as pd

from sss.analysis import random_subsets, reconstruction_nmse, ridge_path, sweep
from sss.cases.config import log_to

with log_to(snakemake.log[0]) as log:
    m = snakemake.params.memory
    with np.load(snakemake.input[0]) as d:
        states, u, sensors = d["states"], d["u"], d["sensors"]
    sizes = [n for n in m["sizes"] if n <= states.shape[1]]
    if len(sizes) < len(m["sizes"]):
        log.warning("N_select above the %d nodes dropped: %s", states.shape[1], sorted(set(m["sizes"]) - set(sizes)))
    split = dict(n_train=m["n_train"], n_eval=m["n_eval"], washout=m["washout"])
    memory, capacity, nmse = sweep(states, u, sensors if sensors.shape[1] else None, sizes=sizes,
                                   trials=m["trials"], delays=range(m["delays"] + 1), seed=m["seed"],
                                   n_jobs=snakemake.threads, **split)
    memory.to_csv(snakemake.output.memory, index=False)
    capacity.to_csv(snakemake.output.capacity, index=False)
    nmse.to_csv(snakemake.output.nmse, index=False)
    # Fig. 4B left: each sensor and its ridge reconstruction from one random subset, evaluation part
    n = min(m["example_n_select"], states.shape[1])
    rows = []
    if sensors.shape[1]:
        (_, _, idx), = random_subsets(states.shape[1], [n], 1, m["seed"])
        x = states[:, idx].astype(float)
        alphas = reconstruction_nmse(x, sensors, **split).attrs["alpha"]
        w, t = m["washout"], m["washout"] + m["n_train"]
        for j, a in enumerate(alphas):
            pred = ridge_path(x[w:t], sensors[w:t, j:j + 1], x[t:t + m["n_eval"]], [a])[0, :, 0]
            rows.append(pd.DataFrame({"n_select": n, "sensor": j, "step": np.arange(t, t + m["n_eval"]),
                                      "actual": sensors[t:t + m["n_eval"], j], "predicted": pred}))
    (pd.concat(rows) if rows else pd.DataFrame(columns=["n_select", "sensor", "step", "actual", "predicted"])
     ).to_csv(snakemake.output.reconstruction, index=False)
    log.info("capacity by N_select:\n%s", capacity.groupby("n_select", sort=False)["capacity"].agg(["mean", "std"]))
