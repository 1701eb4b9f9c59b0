"""The Fig. 4 sweep: memory task and sensor reconstruction over random node subsets, as tidy tables."""

from __future__ import annotations

import os

import numpy as np
import pandas as pd
from joblib import Parallel, delayed

from ._blocked_cv import split_parts
from .features import effective_rank, random_subsets
from .memory import DEFAULT_CS, memory_capacity, memory_function
from .reconstruct import DEFAULT_ALPHAS, reconstruction_nmse

#: N_select values of the paper.
PAPER_SIZES = (1, 2, 5, 10, 20, 50, 100, 200, 500, 1000)
#: Label of the sensor-baseline rows in the ``n_select`` column.
SENSORS = "sensors"
#: Columns of memory.csv, capacity.csv and nmse.csv.
MEMORY_COLUMNS = ["n_select", "trial", "delay", "mi_bits", "mi_bits_corrected"]
CAPACITY_COLUMNS = ["n_select", "trial", "capacity", "capacity_corrected", "rank", "regularisation"]
NMSE_COLUMNS = ["n_select", "trial", "sensor", "nmse"]


def _evaluate(label, trial, states, u, targets, kw, blas_threads=None):
    """Tables of one state matrix: memory rows, one capacity row, NMSE rows (or None).

    ``blas_threads`` caps the BLAS threads of this process: with several workers each must use its
    share of the cores, whatever OMP/OPENBLAS_NUM_THREADS the caller's environment says (Snakemake
    sets them to the job's threads), or the workers' spinning BLAS threads slow everything down
    many times over."""
    if blas_threads is not None:
        from threadpoolctl import threadpool_limits

        with threadpool_limits(limits=blas_threads):
            return _evaluate(label, trial, states, u, targets, kw)
    common = {k: kw[k] for k in ("n_train", "n_eval", "washout")}
    mem = memory_function(states, u, kw["delays"], seed=kw["seed"], Cs=kw["Cs"],
                          n_folds=kw["n_folds"], **common)
    cap, cap_corr = memory_capacity(mem)
    train, _ = split_parts(len(states), **common)
    cap_row = {"n_select": label, "trial": trial, "capacity": cap, "capacity_corrected": cap_corr,
               "rank": effective_rank(states[train]), "regularisation": mem.attrs["regularisation"]}
    mem.insert(0, "trial", trial)
    mem.insert(0, "n_select", label)
    rec = None
    if targets is not None:
        rec = reconstruction_nmse(states, targets, alphas=kw["alphas"], n_folds=kw["n_folds"], **common)
        rec = pd.DataFrame({"n_select": label, "trial": trial, "sensor": rec["target"],
                            "nmse": rec["nmse"]})
    return mem, cap_row, rec


def sweep(states_all_nodes, u, sensors=None, sizes=PAPER_SIZES, trials=10, delays=range(31),
          n_train=1250, n_eval=1250, washout=100, seed=0, n_jobs=2, Cs=DEFAULT_CS,
          alphas=DEFAULT_ALPHAS, n_folds=5, verbose=0):
    """Memory function, capacity, effective rank and sensor NMSE for random node subsets (Fig. 4).

    For every N_select in ``sizes`` and every trial, the nodes of :func:`random_subsets` ``(n_nodes,
    sizes, trials, seed)`` are the states of :func:`memory_function` (target u) and of
    :func:`reconstruction_nmse` (targets: the sensor signals). The sensors themselves are the
    baseline states of the memory task (rows with ``n_select = "sensors"``, ``trial = 0``); they have
    no NMSE rows, since reconstructing a sensor from a set that contains it is trivial.

    Parameters
    ----------
    states_all_nodes : ndarray [samples, n_nodes]
        All nodes x(t'), sampled every tau_state frames (e.g. 20,000 tangent-vector components).
    u : ndarray [samples]
        Binary input aligned with the states.
    sensors : ndarray [samples, n_sensors] or None
        Sensor signals x_sensor(t') aligned with the states; None skips the baseline and the NMSE.
    sizes, trials, seed :
        Passed to :func:`random_subsets`; ``seed`` also seeds the bias shifts.
    delays, n_train, n_eval, washout, Cs, alphas, n_folds :
        Passed to :func:`memory_function` and :func:`reconstruction_nmse`.
    n_jobs : int
        Parallel state matrices (joblib processes; each gets cores // n_jobs BLAS threads).

    Returns
    -------
    memory : DataFrame
        ``n_select, trial, delay, mi_bits, mi_bits_corrected``.
    capacity : DataFrame
        ``n_select, trial, capacity, capacity_corrected, rank, regularisation``.
    nmse : DataFrame
        ``n_select, trial, sensor, nmse``.
        ``n_select`` is a string column (``"1"``, ..., ``"sensors"``); read the CSVs back with
        ``pd.read_csv(path, dtype={"n_select": str})``.
    """
    x = np.asarray(states_all_nodes)
    if x.ndim != 2:
        raise ValueError(f"states_all_nodes must be [samples, n_nodes], got shape {x.shape}")
    targets = None if sensors is None else np.asarray(sensors, float).reshape(len(x), -1)
    kw = dict(delays=list(delays), n_train=n_train, n_eval=n_eval, washout=washout, seed=seed,
              Cs=list(Cs), alphas=list(alphas), n_folds=n_folds)
    subsets = random_subsets(x.shape[1], sizes, trials, seed)
    subsets.sort(key=lambda s: -s[0])                   # largest first: balances the workers
    blas = max(1, (os.cpu_count() or 1) // max(1, n_jobs)) if n_jobs != 1 else None

    def jobs():                                         # lazy: one subset matrix in memory per worker
        for n, t, idx in subsets:
            yield delayed(_evaluate)(str(n), t, x[:, idx].astype(float), u, targets, kw, blas)
        if targets is not None:
            yield delayed(_evaluate)(SENSORS, 0, targets, u, None, kw, blas)
    results = Parallel(n_jobs=n_jobs, verbose=verbose)(jobs())

    order = {str(n): i for i, n in enumerate(sizes)} | {SENSORS: len(sizes)}

    def tidy(frames, columns):
        if not frames:
            return pd.DataFrame(columns=columns)
        df = pd.concat(frames, ignore_index=True)[columns]
        df.attrs = {}
        return df.iloc[np.lexsort((df["trial"], df["n_select"].map(order)))].reset_index(drop=True)

    memory = tidy([r[0] for r in results], MEMORY_COLUMNS)
    capacity = tidy([pd.DataFrame([r[1]]) for r in results], CAPACITY_COLUMNS)
    nmse = tidy([r[2] for r in results if r[2] is not None], NMSE_COLUMNS)
    return memory, capacity, nmse
