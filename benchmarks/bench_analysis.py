"""Timing of the full Fig. 4 sweep at the paper's scale on a synthetic reservoir (docs/analysis.md).

    python benchmarks/bench_analysis.py [--n-jobs 2] [--out DIR] [--quick] [--features NPZ]

With ``--features results/soft_arm/analysis/features.npz`` the sweep runs on those features
(keys ``states``, ``u``, ``sensors``) exactly as workflow/scripts/sweep.py calls it, instead of the
synthetic reservoir.

The reservoir is an echo-state-like bank of K linear filters (leaky integrators and damped
oscillators) driven by a random binary input, read out through a fixed random mixing and a tanh
into 20,000 noisy nodes; 10 further mixtures are the "sensors". 2,600 samples = washout 100 +
1,250 training + 1,250 evaluation steps. The sweep: 10 sizes x 10 trials x 31 delays, the NMSE of
the 10 sensors for every subset, and the sensor baseline.
"""
from __future__ import annotations

import argparse
import os
import time

import numpy as np
from joblib.externals.loky import get_reusable_executor

from sss.analysis import PAPER_SIZES, sweep

N_NODES, N_SENSORS, WASHOUT, N_TRAIN, N_EVAL = 20_000, 10, 100, 1250, 1250


def reservoir(n_samples, n_nodes, n_sensors, n_filters=60, noise=0.05, seed=0):
    """Synthetic states [n_samples, n_nodes] (float32), sensors [n_samples, n_sensors], input u."""
    rng = np.random.default_rng(seed)
    u = rng.integers(0, 2, n_samples)
    half = n_filters // 2
    poles = np.r_[rng.uniform(0.2, 0.95, half),                                   # leaky
                  rng.uniform(0.6, 0.95, n_filters - half)
                  * np.exp(1j * rng.uniform(0.2, 2.5, n_filters - half))]       # oscillators
    h = np.zeros((n_samples, n_filters), complex)
    for t in range(1, n_samples):
        h[t] = poles * h[t - 1] + (2 * u[t] - 1)
    h = np.c_[h.real[:, :half], h.real[:, half:], h.imag[:, half:]]
    h /= h.std(axis=0)
    mix = rng.normal(size=(h.shape[1], n_nodes + n_sensors)) / np.sqrt(h.shape[1])
    x = np.empty((n_samples, n_nodes + n_sensors), np.float32)
    for a in range(0, x.shape[1], 2000):                                          # chunks: memory
        b = min(a + 2000, x.shape[1])
        x[:, a:b] = np.tanh(h @ mix[:, a:b]) + noise * rng.normal(size=(n_samples, b - a))
    return x[:, :n_nodes], x[:, n_nodes:].astype(float), u


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--n-jobs", type=int, default=2)
    ap.add_argument("--out", help="write memory.csv, capacity.csv, nmse.csv here")
    ap.add_argument("--quick", action="store_true", help="3 trials instead of 10")
    ap.add_argument("--features", help="features.npz of the workflow (states, u, sensors) instead "
                                       "of the synthetic reservoir")
    args = ap.parse_args()

    t0 = time.perf_counter()
    if args.features:
        with np.load(args.features) as d:
            states, u, sensors = d["states"], d["u"], d["sensors"]
        sensors = sensors if sensors.shape[1] else None
        source = args.features
    else:
        states, sensors, u = reservoir(WASHOUT + N_TRAIN + N_EVAL, N_NODES, N_SENSORS)
        source = "reservoir"
    t1 = time.perf_counter()
    print(f"{source} {states.shape} ready in {t1 - t0:.1f} s; load average "
          f"{os.getloadavg()[0]:.2f} on {os.cpu_count()} cores", flush=True)
    trials = 3 if args.quick else 10
    mem, cap, nmse = sweep(states, u, sensors, sizes=PAPER_SIZES, trials=trials, delays=range(31),
                           n_train=N_TRAIN, n_eval=N_EVAL, washout=WASHOUT, seed=0,
                           n_jobs=args.n_jobs)
    t2 = time.perf_counter()
    get_reusable_executor().shutdown(wait=True)          # reap the workers: their CPU time counts
    cpu = sum(os.times()[:4])
    n_sensors = 0 if sensors is None else sensors.shape[1]
    print(f"sweep ({len(PAPER_SIZES)} sizes x {trials} trials x 31 delays + NMSE of {n_sensors} "
          f"sensors + baseline, n_jobs={args.n_jobs}): {t2 - t1:.1f} s; load average "
          f"{os.getloadavg()[0]:.2f}; CPU time (parent + workers) {cpu:.1f} s")
    summary = cap.groupby("n_select", sort=False).agg(
        capacity=("capacity", "mean"), capacity_corrected=("capacity_corrected", "mean"),
        sd=("capacity_corrected", "std"), rank=("rank", "mean"),
        C=("regularisation", "median"), C_min=("regularisation", "min"),
        C_max=("regularisation", "max"))
    summary["nmse_sum"] = nmse.groupby(["n_select", "trial"], sort=False)["nmse"].sum() \
        .groupby("n_select", sort=False).mean()
    print(summary.round(3).to_string())
    if args.out:
        os.makedirs(args.out, exist_ok=True)
        for name, df in {"memory": mem, "capacity": cap, "nmse": nmse}.items():
            df.to_csv(os.path.join(args.out, f"{name}.csv"), index=False)
        print("tables in", args.out)


if __name__ == "__main__":
    main()
