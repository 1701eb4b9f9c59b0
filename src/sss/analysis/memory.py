"""Short-term memory task: logistic read-out of past binary inputs, mutual information, capacity.

The task (paper, soft-arm section and appendix eq. A5): from the state x(t') predict the input
u(t' - n) with a linear logistic regression, threshold the probability at 1/2, and score the output
y(t') against the target by the mutual information MI_n in bits. The capacity is C = sum_n MI_n.
"""

from __future__ import annotations

from functools import partial

import numpy as np
import pandas as pd
from scipy.optimize import minimize

from ._blocked_cv import (
    as_matrix,
    cv_predictions,
    eigen_basis,
    split_parts,
    standardise,
)

#: Default grid of the inverse regularisation strength C (scikit-learn convention: the loss is
#: C * sum of log-losses + ||w||^2 / 2, on standardised features).
DEFAULT_CS = (1e-3, 1e-2, 1e-1, 1.0, 10.0)
#: L-BFGS tolerance of the cross-validation fits (the final fit uses 1e-6); the thresholded outputs
#: agree with a fully converged fit on > 99.9 % of the samples.
CV_TOL = 1e-5
#: Adaptive extension of the C grid: while the best C is the largest one and the CV capacity still
#: rose by more than ``MIN_GAIN`` bits over the previous grid point, the grid grows by ``C_GROWTH``
#: up to ``MAX_C``. On the real soft-arm features the CV capacity of N_select >= 20 is still rising
#: at C = 10 and peaks at C ~ 1e5 - 1e7 for N_select = 500 - 1000.
C_GROWTH, MAX_C, MIN_GAIN = 10.0, 1e4, 2e-3


def mutual_information(a, b):
    """Plug-in mutual information (bits) between binary sequences, eq. A5 with log base 2.

    Parameters
    ----------
    a, b : array_like of bool or {0, 1}, [n] or [n, m]
        Sequences along axis 0; columns are scored independently.

    Returns
    -------
    float or ndarray [m]
        MI in [0, 1] bits (0 when either sequence is constant).
    """
    a = np.asarray(a).astype(bool)
    b = np.asarray(b).astype(bool)
    n = a.shape[0]
    n11 = (a & b).sum(axis=0)
    na, nb = a.sum(axis=0), b.sum(axis=0)
    joint = np.stack([n - na - nb + n11, nb - n11, na - n11, n11]) / n      # (a, b) = 00 01 10 11
    pa, pb = na / n, nb / n
    indep = np.stack([(1 - pa) * (1 - pb), (1 - pa) * pb, pa * (1 - pb), pa * pb])
    with np.errstate(divide="ignore", invalid="ignore"):
        terms = np.where(joint > 0, joint * np.log2(joint / indep), 0.0)
    return terms.sum(axis=0)


def _lbfgs_logistic(z, y, penalty, a0, tol, max_iter):
    """All columns of ``y`` at once: min_a sum log-loss(y, z @ a) + sum penalty * a**2 / 2.

    The problems are independent; they share one L-BFGS run on the stacked parameters, so every
    iteration is two matrix products ``[n, r] x [r, m]``, done in float32 (the objective and the
    L-BFGS state stay float64).
    """
    sign = (2.0 * y - 1.0).astype(np.float32)
    z32 = z.astype(np.float32)
    shape = a0.shape

    def fun(flat):
        a = flat.reshape(shape)
        margin = sign * (z32 @ a.astype(np.float32))
        e = np.exp(-np.abs(margin))                       # log-loss and its derivative, stably
        loss = np.log1p(e, dtype=np.float64).sum() + np.maximum(-margin, 0).sum(dtype=np.float64)
        resid = -sign * np.where(margin > 0, e, 1.0) / (1.0 + e)
        grad = (z32.T @ resid).astype(float) + penalty[:, None] * a
        return loss + 0.5 * (penalty[:, None] * a * a).sum(), grad.ravel()

    res = minimize(fun, a0.ravel(), jac=True, method="L-BFGS-B",
                   options={"maxiter": max_iter, "ftol": tol, "gtol": 1e-5, "maxcor": 20})
    return res.x.reshape(shape)


def logistic_path(x_train, y_train, x_new, Cs, tol=1e-6, max_iter=2000, return_decision=False,
                  start=None):
    """L2 logistic regression (intercept not penalised) for every column of ``y_train``, along ``Cs``.

    Features are standardised with the statistics of ``x_train``. The problem is solved in the
    eigenbasis of the training features, each coordinate scaled by the inverse square root of its
    Hessian bound (s^2/4 + 1/C), which removes the ill-conditioning of correlated features. Each fit
    starts from ``start`` (e.g. the solution of a neighbouring cross-validation fold) or else from
    the previous C (``Cs`` are visited in ascending order, i.e. from strong to weak penalty).
    Equivalent to scikit-learn's ``LogisticRegression(C=C)`` run to convergence.

    Parameters
    ----------
    x_train : ndarray [n, d]
    y_train : ndarray [n, m] of {0, 1}
    x_new : ndarray [n_new, d]
    Cs : sequence of float [k]
        Inverse regularisation strengths.
    tol, max_iter : float, int
        L-BFGS relative objective tolerance and iteration cap (1e-6 agrees with scikit-learn run to
        1e-10 on > 99.9 % of the thresholded outputs).
    return_decision : bool
        Return the decision function instead of the thresholded output.
    start : list of ndarray [d + 1, m] or None
        Initial weights for each C (standardised features, intercept last), as returned.

    Returns
    -------
    out : ndarray [k, n_new, m]
        Output y = 1 where p > 1/2 (bool), or the decision function (float), in the order of ``Cs``.
    weights : list of ndarray [d + 1, m]
        Fitted weights on the standardised features, intercept in the last row, for each C.
    """
    x_train, x_new = standardise(x_train, x_new)
    n = len(x_train)
    s2, v = eigen_basis(x_train)
    z = np.hstack([x_train @ v, np.ones((n, 1))])
    z_new = np.hstack([x_new @ v, np.ones((len(x_new), 1))])
    curv = np.r_[s2, n] / 4.0                          # Hessian bound of each coordinate
    w = np.zeros((z.shape[1], y_train.shape[1]))
    out = np.empty((len(Cs), len(x_new), y_train.shape[1]))
    weights = [None] * len(Cs)
    for i in np.argsort(Cs):
        if start is not None:                          # into this fold's eigenbasis
            w = np.vstack([v.T @ start[i][:-1], start[i][-1:]])
        pen = np.r_[np.full(len(s2), 1.0 / Cs[i]), 0.0]
        scale = 1.0 / np.sqrt(curv + pen)
        a = _lbfgs_logistic(z * scale, y_train, pen * scale ** 2, w / scale[:, None], tol, max_iter)
        w = a * scale[:, None]
        out[i] = z_new @ w
        weights[i] = np.vstack([v @ w[:-1], w[-1:]])
    return (out if return_decision else out > 0), weights


def _binary(u):
    u = np.asarray(u)
    if u.ndim != 1:
        raise ValueError(f"u must be 1-D [samples], got shape {u.shape}")
    levels = np.unique(u)
    if len(levels) > 2:
        raise ValueError(f"u must be binary (two levels), found {len(levels)} distinct values")
    return u == levels[-1] if len(levels) == 2 else np.zeros(len(u), bool)


def delayed_targets(u, delays, rows):
    """Targets u(t' - n) for the sampled steps ``rows``, one column per delay: [len(rows), n_delays]."""
    rows = np.arange(len(u))[rows]
    return np.stack([u[rows - n] for n in delays], axis=1)


def memory_function(states, u, delays=range(31), n_train=1250, n_eval=1250, washout=100, seed=0,
                    Cs=DEFAULT_CS, n_folds=5, n_shifts=20, max_C=MAX_C):
    """Short-term memory function MI_n of a state time series.

    Logistic regression from x(t') to u(t' - n) for each delay n, on standardised features. One
    regularisation C (shared by all delays) is chosen by ``n_folds``-fold cross-validation on
    contiguous blocks of the training part, maximising the summed MI of the pooled out-of-fold
    outputs (ties go to the strongest regularisation); each fold warm-starts from the previous one.
    While the best C is the largest of the grid and the CV capacity is still rising (by more than
    ``MIN_GAIN`` bits), the grid is extended by factors of ``C_GROWTH`` up to ``max_C``, each new C
    warm-started from the previous one.
    The model refitted on the whole training part is scored on the evaluation part. The bias of the
    plug-in MI is the mean MI between the output and the evaluation target circularly shifted by
    ``n_shifts`` random lags in [n_eval/4, 3 n_eval/4] (far from any memory of the system), which
    keeps both marginals and autocorrelations.

    Parameters
    ----------
    states : ndarray [samples, features]
        x(t'), sampled every tau_state frames (row t' aligned with u[t']).
    u : ndarray [samples]
        Binary input (two levels; the higher one counts as 1).
    delays : sequence of int
        Delays n >= 0 (in sampled steps); ``washout`` must be >= max(delays).
    n_train, n_eval, washout : int
        Samples after the washout used to fit, then to score.
    seed : int
        Seed of the shift lags.
    Cs : sequence of float
        Initial grid of inverse regularisation strengths (scikit-learn convention).
    max_C : float
        Largest C the adaptive extension may add (``max_C <= max(Cs)`` disables it).
    n_folds : int
        Contiguous cross-validation blocks of the training part.
    n_shifts : int
        Circular shifts averaged for the bias estimate.

    Returns
    -------
    pandas.DataFrame
        Columns ``delay``, ``mi_bits`` (raw plug-in MI on the evaluation part) and
        ``mi_bits_corrected`` (minus the shift bias; may be slightly negative). ``df.attrs`` holds
        ``regularisation`` (chosen C), ``Cs`` (the grid after extension, ascending) and ``cv_capacity``
        (CV capacity for each C).
    """
    x = as_matrix(states)
    u = _binary(u)
    delays = np.asarray(list(delays), dtype=int)
    if len(u) != len(x):
        raise ValueError(f"states has {len(x)} samples but u has {len(u)}")
    if delays.size == 0:
        raise ValueError("delays is empty")
    if delays.min() < 0 or delays.max() > washout:
        raise ValueError(f"delays must be in [0, washout={washout}], got {delays.min()}..{delays.max()}")
    train, evaluate = split_parts(len(x), washout, n_train, n_eval)
    y_tr, y_ev = delayed_targets(u, delays, train), delayed_targets(u, delays, evaluate)
    Cs = sorted(float(c) for c in Cs)

    fit = partial(logistic_path, tol=CV_TOL)
    oof, last = cv_predictions(fit, x[train], y_tr, Cs, n_folds)
    cv_capacity = [mutual_information(p, y_tr).sum() for p in oof]
    while (int(np.argmax(cv_capacity)) == len(Cs) - 1 and Cs[-1] * C_GROWTH <= max_C * (1 + 1e-9)
           and (len(Cs) < 2 or cv_capacity[-1] - cv_capacity[-2] > MIN_GAIN)):
        Cs.append(Cs[-1] * C_GROWTH)                    # best C at the top edge and still rising
        oof, state = cv_predictions(fit, x[train], y_tr, Cs[-1:], n_folds, start=last[-1:])
        last.append(state[0])
        cv_capacity.append(mutual_information(oof[0], y_tr).sum())
    cv_capacity = np.array(cv_capacity)                 # Cs ascending: ties go to the strongest
    best = int(np.argmax(cv_capacity >= cv_capacity.max() - 1e-12))   # regularisation
    out = logistic_path(x[train], y_tr, x[evaluate], [Cs[best]], start=[last[best]])[0][0]

    mi = mutual_information(out, y_ev)
    lags = np.random.default_rng(seed).integers(n_eval // 4, 3 * n_eval // 4 + 1, size=n_shifts)
    bias = np.mean([mutual_information(out, np.roll(y_ev, lag, axis=0)) for lag in lags], axis=0)
    df = pd.DataFrame({"delay": delays, "mi_bits": mi, "mi_bits_corrected": mi - bias})
    df.attrs.update(regularisation=Cs[best], Cs=Cs, cv_capacity=cv_capacity.tolist())
    return df


def memory_capacity(df):
    """Capacity C = sum_n MI_n of a :func:`memory_function` table.

    Returns
    -------
    (capacity, capacity_corrected) : (float, float)
        Sums of ``mi_bits`` and of ``mi_bits_corrected`` (bits).
    """
    return float(df["mi_bits"].sum()), float(df["mi_bits_corrected"].sum())
