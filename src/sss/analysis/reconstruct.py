"""Linear reconstruction of target signals (the bend sensors) from states: ridge regression, NMSE."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ._blocked_cv import (
    as_matrix,
    cv_predictions,
    eigen_basis,
    split_parts,
    standardise,
)

#: Default grid of the ridge strength lambda, per sample: the loss is
#: mean squared error + lambda * ||w||^2 on standardised features.
DEFAULT_ALPHAS = tuple(10.0 ** np.arange(-8, 3))


def nmse(y, z):
    """Normalised mean square error, eq. 7: sum (y - z)^2 / sum (z - mean z)^2 along axis 0.

    Parameters
    ----------
    y, z : array_like [n] or [n, m]
        Output and target.

    Returns
    -------
    float or ndarray [m]
        0 for a perfect fit, 1 for predicting the mean of z; inf for a constant target.
    """
    y, z = np.asarray(y, float), np.asarray(z, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return ((y - z) ** 2).sum(axis=0) / ((z - z.mean(axis=0)) ** 2).sum(axis=0)


def ridge_path(x_train, y_train, x_new, alphas):
    """Ridge regression with intercept for every column of ``y_train`` and every ``alpha``.

    Features are standardised with the statistics of ``x_train``; one eigendecomposition serves
    all ridge strengths and targets.

    Parameters
    ----------
    x_train : ndarray [n, d]
    y_train : ndarray [n, m]
    x_new : ndarray [n_new, d]
    alphas : sequence of float [k]
        Ridge strength lambda per sample (the penalty is ``n * lambda * ||w||^2`` on the sum of
        squares).

    Returns
    -------
    ndarray [k, n_new, m]
        Predictions.
    """
    x_train, x_new = standardise(x_train, x_new)
    n = len(x_train)
    s2, v = eigen_basis(x_train)
    mean = y_train.mean(axis=0)
    proj = (x_train @ v).T @ (y_train - mean)            # [r, m]
    z_new = x_new @ v
    return np.stack([z_new @ (proj / (s2 + n * a)[:, None]) + mean for a in alphas])


def reconstruction_nmse(states, targets, n_train=1250, n_eval=1250, washout=100,
                        alphas=DEFAULT_ALPHAS, n_folds=5):
    """NMSE of the ridge reconstruction of each target signal from the states.

    The ridge strength is chosen per target by ``n_folds``-fold cross-validation on contiguous blocks
    of the training part (minimum NMSE of the pooled out-of-fold predictions; ties go to the
    strongest ridge); the model refitted on the whole training part is scored on the evaluation part.

    Parameters
    ----------
    states : ndarray [samples, features]
    targets : ndarray [samples, m] or DataFrame
        z(t), e.g. the 10 bend-sensor signals; DataFrame column names become the target labels.
    n_train, n_eval, washout : int
    alphas : sequence of float
        Grid of ridge strengths (per sample, on standardised features).
    n_folds : int

    Returns
    -------
    pandas.DataFrame
        One row per target: ``target`` (column name or index), ``nmse`` (eq. 7 on the evaluation
        part). ``df.attrs["alpha"]`` lists the chosen ridge strength of each target.
    """
    names = list(targets.columns) if isinstance(targets, pd.DataFrame) else None
    x, z = as_matrix(states), as_matrix(targets, "targets")
    if len(x) != len(z):
        raise ValueError(f"states has {len(x)} samples but targets has {len(z)}")
    names = names if names is not None else list(range(z.shape[1]))
    train, evaluate = split_parts(len(x), washout, n_train, n_eval)
    alphas = [float(a) for a in alphas]

    oof, _ = cv_predictions(lambda *args, start: (ridge_path(*args), None), x[train], z[train],
                            alphas, n_folds)
    score = np.stack([nmse(p, z[train]) for p in oof])  # [k, m]
    order = np.argsort(alphas)[::-1]                    # strongest ridge first wins ties
    best = order[np.argmin(score[order], axis=0)]
    pred = ridge_path(x[train], z[train], x[evaluate], alphas)[best, :, np.arange(z.shape[1])].T
    df = pd.DataFrame({"target": names, "nmse": nmse(pred, z[evaluate])})
    df.attrs["alpha"] = [alphas[b] for b in best]
    return df
