"""Where to put k sensors along the body: greedy placement that maximises memory capacity.

Beyond the paper (issue 13). The paper counts how many randomly drawn skeleton nodes match the 10
bend sensors; this module chooses *which* positions along the arm a given number of sensors should
take. A sensor at arc-length position s is the two components of the tangent vector there (or the
curvature there). Positions are chosen on the training part by greedy forward selection plus swap
refinement over a fast surrogate of the memory capacity, then every placement (greedy, evenly spaced,
random, the actual sensors) is scored by the exact logistic short-term memory task and the ridge
sensor reconstruction of :mod:`.sweep` on the held-out evaluation part.

The surrogate is the linear memory capacity of a ridge read-out, mapped per delay to the bits a
thresholded read-out would carry if its error were Gaussian (:func:`gaussian_channel_bits`); it is
computed in closed form from one Gram matrix of all candidates, so one score costs a d x d solve.
Method and validation: ``docs/placement.md``.
"""

from __future__ import annotations

import os

import numpy as np
import pandas as pd
from joblib import Parallel, delayed
from scipy.special import ndtr
from scipy.stats import spearmanr

from ..errors import InputError
from ._blocked_cv import as_matrix, split_parts, standardise
from .features import random_subsets
from .memory import DEFAULT_CS, _binary, delayed_targets
from .reconstruct import DEFAULT_ALPHAS
from .sweep import _evaluate

#: Methods of the placement table, in the order they are drawn.
METHODS = ("greedy", "even", "random", "sensor_positions", "sensors")
#: Columns of placement.csv.
COLUMNS = ["k", "method", "trial", "positions", "capacity", "capacity_corrected", "nmse", "surrogate"]
#: Ridge strength of the surrogate, per sample on standardised features (a floor for collinear
#: neighbouring positions). On the soft arm the surrogate ranks random placements alike from 1e-6 to
#: 1e-3 (Spearman with the exact task 0.90 within k) and worse at 1e-2 (0.79).
SURROGATE_RIDGE = 1e-4


# -- positions and their features ------------------------------------------------------------------

def candidate_positions(n):
    """``n`` evenly spaced arc-length fractions, the middles of ``n`` equal segments: [n] in (0, 1)."""
    if n < 1:
        raise InputError(f"need at least 1 candidate position, got n = {n}")
    return (np.arange(n) + 0.5) / n


def tangent_index(positions, n_vectors, k):
    """Index of the tangent vector x_i = r_{i+k} - r_i centred nearest each arc-length fraction.

    The skeleton has N = n_vectors + k points equally spaced from the basal point (0) to the tip
    (1); vector i is centred at (i + k / 2) / (N - 1).

    Returns
    -------
    ndarray [len(positions)] of int in [0, n_vectors)
    """
    positions = np.asarray(positions, float)
    if positions.size and (positions.min() < 0 or positions.max() > 1):
        raise InputError(f"positions are arc-length fractions in [0, 1], got {positions.min()}..{positions.max()}")
    i = np.rint(positions * (n_vectors + k - 1) - k / 2).astype(int)
    return np.clip(i, 0, n_vectors - 1)


def position_features(states, positions, k, kind="tangent", span=0.1):
    """The sensor a position stands for, read off the tangent features.

    Parameters
    ----------
    states : ndarray [samples, 2 * n_vectors]
        Tangent features of :func:`~sss.analysis.features.tangent_features` (``x_0, y_0, x_1, ...``).
    positions : array_like [p]
        Arc-length fractions (0 basal, 1 tip).
    k : int
        Tangent offset the features were made with.
    kind : {"tangent", "curvature"}
        ``"tangent"``: the two components of the vector at the position; ``"curvature"``: the signed
        mean curvature there (1/px), the turn between the vectors ``span / 2`` before and after, over
        the arc between them (what a bend sensor of length ``span`` reads).
    span : float
        Arc-length fraction a curvature sensor averages over (at least one tangent length each side;
        the soft arm's 10 sensors each cover 0.1). A shorter span is dominated by pixel noise.

    Returns
    -------
    ndarray [samples, p, 2] (tangent) or [samples, p, 1] (curvature)
    """
    states = np.asarray(states)
    if states.ndim != 2 or states.shape[1] % 2:
        raise InputError(f"states must be [samples, 2 * n_vectors] tangent features, got shape {states.shape}")
    vectors = states.reshape(len(states), -1, 2)
    idx = tangent_index(positions, vectors.shape[1], k)
    if kind == "tangent":
        return vectors[:, idx].astype(float)
    if kind != "curvature":
        raise InputError(f"kind must be 'tangent' or 'curvature', got {kind!r}")
    half = max(k, int(round(span / 2 * (vectors.shape[1] + k - 1))))     # points on each side
    lo, hi = np.clip(idx - half, 0, None), np.clip(idx + half, None, vectors.shape[1] - 1)
    a, b = vectors[:, lo].astype(float), vectors[:, hi].astype(float)
    turn = np.arctan2(a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0], (a * b).sum(axis=-1))
    arc = np.maximum(hi - lo, 1) / k * np.linalg.norm(vectors[:, idx], axis=-1)   # |x_i| / k px per point
    return (turn / np.maximum(arc, 1e-12))[..., None]


# -- surrogate score ---------------------------------------------------------------------------------

def gaussian_channel_bits(r2):
    """Bits a thresholded linear read-out carries about a balanced bit, from its squared correlation.

    If the read-out is a t + e with t = +-1 and Gaussian e, thresholding at 0 errs with probability
    p = Phi(-sqrt(r2 / (1 - r2))) and the mutual information is 1 - H2(p) bits (eq. A5 for that
    channel). Monotone in r2: 0 at r2 = 0, 1 at r2 = 1.
    """
    r2 = np.clip(np.asarray(r2, float), 0.0, 1.0 - 1e-12)
    p = ndtr(-np.sqrt(r2 / (1.0 - r2)))
    with np.errstate(divide="ignore", invalid="ignore"):
        h = -(p * np.log2(p) + (1 - p) * np.log2(1 - p))
    return 1.0 - np.nan_to_num(h)


def memory_scorer(features, u, delays, rows, ridge=SURROGATE_RIDGE, score="gaussian_mi"):
    """Surrogate memory capacity of any subset of positions, from the samples ``rows`` only.

    Ridge regression (on standardised features, intercept free) from the features of the chosen
    positions to each delayed input 2 u(t' - n) - 1, in closed form from the Gram matrix of all
    candidates: the explained fraction is r2_n = (2 b'w - w'Gw) / SST_n with w = (G_S + n ridge I)^-1 b.
    In-sample r2 is inflated by about d / n for every set of d features alike, so sets of the same size
    rank correctly.

    Parameters
    ----------
    features : ndarray [samples, p, f]
        The f features of each of p candidate positions (:func:`position_features`).
    u : ndarray [samples]
        Binary input.
    delays : sequence of int
    rows : slice
        The samples the score may see (the training part; never the evaluation part).
    ridge : float
        Ridge strength per sample.
    score : {"gaussian_mi", "linear"}
        ``"linear"``: the linear memory capacity sum_n r2_n; ``"gaussian_mi"``: sum_n of
        :func:`gaussian_channel_bits` (r2_n), in bits like the exact task.

    Returns
    -------
    callable
        ``scorer(positions) -> float`` for a sequence of candidate indices.
    """
    features = np.asarray(features, float)
    if features.ndim != 3:
        raise InputError(f"features must be [samples, positions, features], got shape {features.shape}")
    if score not in ("gaussian_mi", "linear"):
        raise InputError(f"score must be 'gaussian_mi' or 'linear', got {score!r}")
    n_samples, p, f = features.shape
    u = _binary(u)
    if len(u) != n_samples:
        raise InputError(f"features have {n_samples} samples but u has {len(u)}")
    (z,) = standardise(as_matrix(features.reshape(n_samples, p * f), "features")[rows])
    y = 2.0 * delayed_targets(u, delays, rows) - 1.0
    y -= y.mean(axis=0)
    gram, cross, sst = z.T @ z, z.T @ y, np.maximum((y * y).sum(axis=0), 1e-12)
    penalty = len(z) * ridge
    to_bits = gaussian_channel_bits if score == "gaussian_mi" else (lambda r2: np.clip(r2, 0.0, 1.0))

    def scorer(positions):
        cols = (np.asarray(positions, int)[:, None] * f + np.arange(f)).ravel()
        if cols.size == 0:
            return 0.0
        g, b = gram[np.ix_(cols, cols)], cross[cols]
        w = np.linalg.solve(g + penalty * np.eye(len(cols)), b)
        r2 = (2.0 * (b * w).sum(axis=0) - (w * (g @ w)).sum(axis=0)) / sst
        return float(to_bits(r2).sum())

    return scorer


# -- search ------------------------------------------------------------------------------------------

def swap_refine(scorer, chosen, n_candidates, max_passes=10):
    """Swap refinement: replace one chosen position by an unchosen one while the score improves.

    Each pass tries every (chosen, unchosen) pair and applies the best swap; stops after a pass without
    improvement or ``max_passes`` passes.

    Returns
    -------
    (positions, score) : (tuple of int, sorted; float)
    """
    chosen = sorted(int(c) for c in chosen)
    best = scorer(chosen)
    for _ in range(max_passes):
        others = sorted(set(range(n_candidates)) - set(chosen))
        trials = [(scorer(sorted(set(chosen) - {out} | {into})), out, into) for out in chosen for into in others]
        if not trials:
            break
        score, out, into = max(trials)
        if score <= best + 1e-12:
            break
        chosen, best = sorted(set(chosen) - {out} | {into}), score
    return tuple(chosen), best


def greedy_placement(scorer, n_candidates, k_max, swap=True, max_passes=10):
    """Greedy forward selection of up to ``k_max`` positions, each size refined by swaps.

    Size k starts from the (refined) set of size k - 1 plus the candidate that raises the score most,
    then :func:`swap_refine` (if ``swap``) improves it; the sets need not be nested.

    Parameters
    ----------
    scorer : callable
        ``scorer(positions) -> float`` to maximise (e.g. :func:`memory_scorer`).
    n_candidates : int
    k_max : int
        Largest number of positions, <= n_candidates.

    Returns
    -------
    list of (positions, score) : [k_max] of (tuple of int, float), for k = 1..k_max
    """
    if not 1 <= k_max <= n_candidates:
        raise InputError(f"k_max must be in [1, n_candidates = {n_candidates}], got {k_max}")
    chosen, out = [], []
    for _ in range(k_max):
        rest = [c for c in range(n_candidates) if c not in chosen]
        gains = [scorer(sorted(chosen + [c])) for c in rest]
        chosen = sorted(chosen + [rest[int(np.argmax(gains))]])
        if swap:
            refined, score = swap_refine(scorer, chosen, n_candidates, max_passes)
            chosen = list(refined)
        else:
            score = scorer(chosen)
        out.append((tuple(chosen), float(score)))
    return out


# -- the comparison table ----------------------------------------------------------------------------

def _format_positions(positions):
    return " ".join(f"{p:.4f}" for p in positions)


def parse_positions(text):
    """Arc-length fractions from a ``positions`` cell of placement.csv (space separated): [k]."""
    return np.array([float(v) for v in str(text).split()])


def placement_table(states, u, k, sensors=None, sensor_positions=None, k_max=20, trials=10,
                    n_candidates=100, kind="tangent", delays=range(31), n_train=1250, n_eval=1250,
                    washout=100, seed=0, n_jobs=2, score="gaussian_mi", swap=True, verbose=0):
    """Greedy, evenly spaced, random and actual-sensor placements, scored on the evaluation part.

    Positions are chosen from ``n_candidates`` evenly spaced arc-length positions with
    :func:`greedy_placement` on the surrogate :func:`memory_scorer` of the training part. Each placement's
    features (:func:`position_features`) are then the states of the exact memory task and of the ridge
    reconstruction of the sensors (the per-matrix evaluation of :func:`~sss.analysis.sweep.sweep`), both
    fitted on the training part and scored on the held-out evaluation part.

    Parameters
    ----------
    states : ndarray [samples, 2 * n_vectors]
        Tangent features (features.npz ``states``), sampled every tau_state frames.
    u : ndarray [samples]
        Binary input aligned with the states.
    k : int
        Tangent offset of the features.
    sensors : ndarray [samples, m] or None
        Sensor signals: the NMSE targets, and the ``sensors`` baseline (their own capacity, k = m).
    sensor_positions : array_like [m] or None
        Arc-length fractions of the actual sensors: the ``sensor_positions`` rows (skeleton features
        at those positions).
    k_max, trials, n_candidates :
        Sizes k = 1..k_max; random placements per size (k positions drawn from the candidates, seeded
        by (seed, k, trial)); candidate positions for greedy and random.
    kind : {"tangent", "curvature"}
        What a sensor reads (:func:`position_features`).
    delays, n_train, n_eval, washout, seed :
        The memory task (:func:`~sss.analysis.memory.memory_function`); ``seed`` also seeds the random
        placements.
    n_jobs, verbose : int
        Parallel exact evaluations (joblib processes) and joblib's progress verbosity.
    score, swap :
        Surrogate (:func:`memory_scorer`) and whether sizes are swap-refined.

    Returns
    -------
    pandas.DataFrame
        Columns :data:`COLUMNS`: ``k``, ``method`` (:data:`METHODS`), ``trial`` (0 except for random),
        ``positions`` (arc-length fractions, space separated), ``capacity`` and ``capacity_corrected``
        (bits, evaluation part), ``nmse`` (sum over the sensors of eq. 7, evaluation part; NaN without
        sensors and for the sensors themselves), ``surrogate`` (the surrogate score on the training
        part; NaN for the sensor signals).
    """
    x = np.asarray(states)                 # float32 stays float32: only the chosen columns are copied
    if x.ndim != 2:
        raise InputError(f"states must be [samples, 2 * n_vectors] tangent features, got shape {x.shape}")
    if not 1 <= n_candidates <= x.shape[1] // 2:
        raise InputError(f"n_candidates = {n_candidates} must be in [1, {x.shape[1] // 2}] (the tangent "
                         f"vectors of the states); lower it")
    train, _ = split_parts(len(x), washout, n_train, n_eval)
    delays = list(delays)
    cand = candidate_positions(n_candidates)
    cand_features = position_features(x, cand, k, kind)
    scorer = memory_scorer(cand_features, u, delays, train, score=score)
    k_max = min(int(k_max), n_candidates)

    placements = [("greedy", 0, cand[list(pos)]) for pos, _ in greedy_placement(scorer, n_candidates, k_max, swap)]
    placements += [("even", 0, candidate_positions(n)) for n in range(1, k_max + 1)]
    placements += [("random", t, cand[idx]) for _, t, idx in random_subsets(n_candidates, range(1, k_max + 1),
                                                                            trials, seed)]
    if sensor_positions is not None and len(sensor_positions):
        placements.append(("sensor_positions", 0, np.sort(np.asarray(sensor_positions, float))))

    targets = None if sensors is None or np.size(sensors) == 0 else np.asarray(sensors, float).reshape(len(x), -1)
    kw = dict(delays=delays, n_train=n_train, n_eval=n_eval, washout=washout, seed=seed, Cs=list(DEFAULT_CS),
              alphas=list(DEFAULT_ALPHAS), n_folds=5)
    blas = max(1, (os.cpu_count() or 1) // max(1, n_jobs)) if n_jobs != 1 else None
    jobs = [delayed(_evaluate)(m, t, position_features(x, pos, k, kind).reshape(len(x), -1), u, targets, kw, blas)
            for m, t, pos in placements]
    if targets is not None:
        jobs.append(delayed(_evaluate)("sensors", 0, targets, u, None, kw, blas))
    results = Parallel(n_jobs=n_jobs, verbose=verbose)(jobs)

    rows = []
    for (method, trial, pos), (_, cap, rec) in zip(placements, results):
        surrogate = memory_scorer(position_features(x, pos, k, kind), u, delays, train, score=score)(range(len(pos)))
        rows.append(dict(k=len(pos), method=method, trial=trial, positions=_format_positions(pos),
                         capacity=cap["capacity"], capacity_corrected=cap["capacity_corrected"],
                         nmse=float(rec["nmse"].sum()) if rec is not None else np.nan, surrogate=surrogate))
    if targets is not None:
        cap = results[-1][1]
        pos = np.asarray(sensor_positions, float) if sensor_positions is not None else np.full(targets.shape[1], np.nan)
        rows.append(dict(k=targets.shape[1], method="sensors", trial=0, positions=_format_positions(pos),
                         capacity=cap["capacity"], capacity_corrected=cap["capacity_corrected"], nmse=np.nan,
                         surrogate=np.nan))
    return pd.DataFrame(rows, columns=COLUMNS)


def surrogate_rank_correlation(table, method="random"):
    """How well the surrogate ranks placements of the same size like the exact task.

    Spearman correlation between ``surrogate`` (training part) and ``capacity`` (exact task,
    evaluation part) over the rows of ``method``, within each k (sizes with fewer than 3 rows or a
    constant column are skipped) and pooled over all k.

    Returns
    -------
    dict
        ``within_k_mean`` (mean over k of the per-k rho), ``per_k`` ({k: rho}), ``pooled`` (rho over
        all rows).
    """
    rows = table[table["method"] == method]
    per_k = {}
    for size, g in rows.groupby("k"):
        if len(g) >= 3 and g["surrogate"].nunique() > 1 and g["capacity"].nunique() > 1:
            per_k[int(size)] = float(spearmanr(g["surrogate"], g["capacity"]).statistic)
    pooled = float(spearmanr(rows["surrogate"], rows["capacity"]).statistic) if len(rows) >= 3 else np.nan
    return dict(within_k_mean=float(np.mean(list(per_k.values()))) if per_k else np.nan, per_k=per_k,
                pooled=pooled)


def sensors_matched(table, column="capacity_corrected"):
    """Smallest number of greedy and of evenly spaced positions whose capacity reaches the sensors'.

    Returns
    -------
    dict
        ``sensors`` (the sensor signals' capacity, NaN without sensors), ``n_sensors``, and for
        ``greedy`` and ``even`` the smallest k with capacity >= the sensors' (None if no k does).
    """
    ref = table[table["method"] == "sensors"]
    out = dict(sensors=float(ref[column].iloc[0]) if len(ref) else np.nan,
               n_sensors=int(ref["k"].iloc[0]) if len(ref) else 0)
    for method in ("greedy", "even"):
        rows = table[table["method"] == method].sort_values("k")
        hit = rows.loc[rows[column] >= out["sensors"], "k"]
        out[method] = int(hit.iloc[0]) if len(hit) else None
    return out
