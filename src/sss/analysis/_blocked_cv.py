"""Shared helpers for the read-outs: data split, standardisation, eigenbasis, blocked CV.

Every read-out in :mod:`sss.analysis` (logistic memory task, ridge reconstruction) follows the same
recipe: discard a washout, fit on the next ``n_train`` samples, score on the next ``n_eval``;
standardise features with training statistics; pick the regularisation by cross-validation on
contiguous blocks of the training part (never shuffled: samples are a time series).
"""

from __future__ import annotations

import numpy as np


def split_parts(n_samples, washout, n_train, n_eval):
    """Slices of the training and evaluation parts of a time series.

    Parameters
    ----------
    n_samples : int
        Length of the series (sampled steps t').
    washout, n_train, n_eval : int
        Steps discarded at the start, then training steps, then evaluation steps.

    Returns
    -------
    train, evaluate : slice
    """
    washout, n_train, n_eval = int(washout), int(n_train), int(n_eval)
    if min(washout, n_train, n_eval) < 0 or n_train < 2 or n_eval < 2:
        raise ValueError(f"need washout >= 0 and n_train, n_eval >= 2 "
                         f"(got washout={washout}, n_train={n_train}, n_eval={n_eval})")
    need = washout + n_train + n_eval
    if n_samples < need:
        raise ValueError(f"the series has {n_samples} samples but washout + n_train + n_eval = "
                         f"{washout} + {n_train} + {n_eval} = {need}; record longer or lower them")
    return slice(washout, washout + n_train), slice(washout + n_train, need)


def as_matrix(states, name="states"):
    """``states`` as a float64 ``[samples, features]`` array (1-D input becomes one feature)."""
    x = np.asarray(states, dtype=float)
    if x.ndim == 1:
        x = x[:, None]
    if x.ndim != 2 or x.shape[1] == 0:
        raise ValueError(f"{name} must be [samples, features], got shape {np.shape(states)}")
    if not np.all(np.isfinite(x)):
        raise ValueError(f"{name} contains NaN or inf; drop or interpolate those samples first")
    return x


def standardise(train, *others):
    """Centre and scale every column by the mean and standard deviation of ``train``.

    Constant columns are only centred. Returns ``[train, *others]`` standardised.
    """
    mu = train.mean(axis=0)
    sd = train.std(axis=0)
    sd[sd <= 1e-12 * max(1.0, float(np.abs(mu).max(initial=0.0)))] = 1.0
    return [(x - mu) / sd for x in (train, *others)]


def eigen_basis(x, rtol=1e-10):
    """Orthonormal basis of the row space of ``x`` with the squared singular values.

    Parameters
    ----------
    x : ndarray [n, d]

    Returns
    -------
    s2 : ndarray [r]
        Squared singular values above ``rtol * max`` (r <= min(n, d)).
    v : ndarray [d, r]
        Right singular vectors: ``x @ v`` has orthogonal columns with squared norms ``s2``.
        Uses the eigendecomposition of the smaller Gram matrix.
    """
    n, d = x.shape
    if d <= n:
        s2, v = np.linalg.eigh(x.T @ x)
    else:
        s2, u = np.linalg.eigh(x @ x.T)
    keep = s2 > rtol * max(float(s2.max(initial=0.0)), 1e-300)
    s2 = s2[keep]
    v = v[:, keep] if d <= n else (x.T @ u[:, keep]) / np.sqrt(s2)
    return s2, v


def blocked_folds(n, n_folds):
    """Contiguous cross-validation folds of ``range(n)``.

    Returns
    -------
    list of (train_index, validation_index) : ndarray [n - n_k], ndarray [n_k]
    """
    if not 2 <= n_folds <= n:
        raise ValueError(f"n_folds must be in [2, {n}], got {n_folds}")
    edges = np.linspace(0, n, n_folds + 1).astype(int)
    idx = np.arange(n)
    return [(np.r_[idx[:a], idx[b:]], idx[a:b]) for a, b in zip(edges[:-1], edges[1:])]


def cv_predictions(fit_path, x, y, grid, n_folds, start=None):
    """Pooled out-of-fold predictions of a regularisation path on contiguous folds.

    Parameters
    ----------
    fit_path : callable
        ``fit_path(x_train, y_train, x_new, grid, start=state) -> (predictions [len(grid), n_new, m],
        state)``; ``state`` (None on the first fold) lets a fold warm-start from the previous one.
    x : ndarray [n, d]
    y : ndarray [n, m]
    grid : sequence of float
    n_folds : int
    start : object or None
        Warm start of the first fold (e.g. the state of a previous call on a neighbouring grid).

    Returns
    -------
    predictions : ndarray [len(grid), n, m]
        Prediction for every training sample from the model fitted without its block.
    state : object
        The state returned by the last fold.
    """
    out = np.empty((len(grid),) + y.shape)
    state = start
    for tr, va in blocked_folds(len(x), n_folds):
        out[:, va], state = fit_path(x[tr], y[tr], x[va], grid, start=state)
    return out, state
