"""Timing of the sensor placement (issue 13) at the paper's scale: 2,600 samples, 2 cores.

    python benchmarks/bench_placement.py [--features NPZ] [--n-jobs 2] [--out CSV] [--k 5 10]

With ``--features results/soft_arm/analysis/features.npz`` (plus ``--meta`` for the sensor
positions, default: ``data/meta.json`` next to the case's analysis folder) it runs exactly what rule
``placement`` runs (workflow/scripts/placement.py, the workflow's defaults: 100 candidates, k = 1..20,
10 random placements per k, delays 0..30, tangent sensors, gaussian_mi surrogate). Without it, the states
are the synthetic reservoir of bench_analysis.py (20,000 nodes read as 10,000 tangent vectors), which
has no spatial structure: that run times the code, it says nothing about where sensors belong.

Prints the time of the greedy search alone, of the whole table (search + exact evaluation of every
placement), the surrogate's rank correlation with the exact task, and capacity per method for the
sizes ``--k``.
"""
from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np
from joblib.externals.loky import get_reusable_executor

from sss.analysis._blocked_cv import split_parts
from sss.analysis.placement import (
    candidate_positions,
    greedy_placement,
    memory_scorer,
    placement_table,
    position_features,
    sensors_matched,
    surrogate_rank_correlation,
)

WASHOUT, N_TRAIN, N_EVAL, K_TANGENT = 100, 1250, 1250, 10
N_CANDIDATES, K_MAX, TRIALS, DELAYS = 100, 20, 10, range(31)


def load(args):
    """(states, u, sensors or None, sensor positions or None, label)."""
    if not args.features:
        from bench_analysis import reservoir

        states, sensors, u = reservoir(WASHOUT + N_TRAIN + N_EVAL, 20_000, 10)
        return states, u, sensors, None, "reservoir"
    with np.load(args.features) as d:
        states, u, sensors = d["states"], d["u"], d["sensors"]
    meta = Path(args.meta) if args.meta else Path(args.features).parents[1] / "data" / "meta.json"
    pos_file = meta.parent / "sensor_positions.json"
    positions = np.asarray(json.loads(pos_file.read_text())["arc_length_fraction"]) if pos_file.exists() else None
    return states, u, sensors if sensors.shape[1] else None, positions, args.features


def summary(table, ks):
    """Capacity (corrected) and summed NMSE per method at the sizes ``ks``; random as mean, std, min-max."""
    lines = ["| k | method | capacity (bits) | random std | random min-max | sum NMSE |", "|---|---|---|---|---|---|"]
    for k in ks:
        for method in ("greedy", "even", "random", "sensor_positions"):
            rows = table[(table["method"] == method) & (table["k"] == k)]
            if not len(rows):
                continue
            c = rows["capacity_corrected"]
            spread = (f"{c.std():.3f}", f"{c.min():.3f}-{c.max():.3f}") if method == "random" else ("", "")
            lines.append(f"| {k} | {method} | {c.mean():.3f} | {spread[0]} | {spread[1]} | {rows['nmse'].mean():.3f} |")
    ref = table[table["method"] == "sensors"]
    if len(ref):
        lines.append(f"| {int(ref['k'].iloc[0])} | sensors (own signals) | {ref['capacity_corrected'].iloc[0]:.3f} |"
                     " | | |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--features", help="features.npz of the workflow (states, u, sensors)")
    ap.add_argument("--meta", help="the case's meta.json (sensor_positions.json lies next to it)")
    ap.add_argument("--n-jobs", type=int, default=2)
    ap.add_argument("--out", help="write the placement table (placement.csv) here")
    ap.add_argument("--k", type=int, nargs="+", default=[5, 10], help="sizes to summarise")
    ap.add_argument("--kind", default="tangent", choices=["tangent", "curvature"], help="what a sensor reads")
    args = ap.parse_args()

    t0 = time.perf_counter()
    states, u, sensors, positions, label = load(args)
    t1 = time.perf_counter()
    print(f"{label} {states.shape} ready in {t1 - t0:.1f} s; load average {os.getloadavg()[0]:.2f} on "
          f"{os.cpu_count()} cores", flush=True)

    train, _ = split_parts(len(states), WASHOUT, N_TRAIN, N_EVAL)
    feats = position_features(states, candidate_positions(N_CANDIDATES), K_TANGENT, args.kind)
    greedy_placement(memory_scorer(feats, u, DELAYS, train), N_CANDIDATES, K_MAX)
    t2 = time.perf_counter()
    print(f"greedy + swaps, k = 1..{K_MAX} over {N_CANDIDATES} candidates: {t2 - t1:.1f} s", flush=True)

    table = placement_table(states, u, K_TANGENT, sensors=sensors, sensor_positions=positions, k_max=K_MAX,
                            trials=TRIALS, n_candidates=N_CANDIDATES, kind=args.kind, delays=DELAYS, n_train=N_TRAIN,
                            n_eval=N_EVAL, washout=WASHOUT, seed=0, n_jobs=args.n_jobs)
    t3 = time.perf_counter()
    get_reusable_executor().shutdown(wait=True)          # reap the workers: their CPU time counts
    cpu = sum(os.times()[:4])
    print(f"placement table ({len(table)} placements scored by the exact task, n_jobs={args.n_jobs}): "
          f"{t3 - t2:.1f} s; load average {os.getloadavg()[0]:.2f}; CPU time (parent + workers) {cpu:.1f} s")
    rho = surrogate_rank_correlation(table)
    print(f"surrogate vs exact capacity, random placements: Spearman within k (mean over k) "
          f"{rho['within_k_mean']:.3f}, pooled {rho['pooled']:.3f}; per k "
          + ", ".join(f"{k}: {r:.2f}" for k, r in rho["per_k"].items()))
    print("sizes that reach the sensors' capacity:", sensors_matched(table))
    print(summary(table, args.k))
    if args.out:
        table.to_csv(args.out, index=False)
        print("table in", args.out)


if __name__ == "__main__":
    main()
