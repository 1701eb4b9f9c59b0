"""State features from skeletons: tangent vectors, sampling, random node subsets, effective rank."""

from __future__ import annotations

import numpy as np

from ._blocked_cv import standardise


def tangent_features(points, k=10):
    """Tangent vectors x_i(t) = r_{i+k}(t) - r_i(t) of resampled skeletons, flattened.

    Parameters
    ----------
    points : ndarray [frames, N, 2]
        Skeletal points r_i(t), basal to tip, (x, y) pixels (one arm of ``skeleton.npz``).
    k : int
        Index offset (the paper: N_dim = 10,010 and k = 10 give 10,000 vectors = 20,000 nodes).

    Returns
    -------
    ndarray [frames, 2 * (N - k)]
        Nodes ordered ``x_0, y_0, x_1, y_1, ...`` (the x and y components of each vector).
    """
    points = np.asarray(points)
    if points.ndim != 3 or points.shape[-1] != 2:
        raise ValueError(f"points must be [frames, N, 2], got shape {points.shape}")
    if not 0 < k < points.shape[1]:
        raise ValueError(f"k must be in [1, N-1] = [1, {points.shape[1] - 1}], got {k}")
    return (points[:, k:] - points[:, :-k]).reshape(len(points), -1)


def sample_every(x, tau_state, offset=0):
    """Rows ``offset, offset + tau_state, ...`` of ``x``: the state at t = tau_state * t' + offset.

    Parameters
    ----------
    x : ndarray [frames, ...]
    tau_state : int
        Sampling interval in frames (the paper: 11, the switching interval of the input).
    offset : int
        First frame kept, in [0, tau_state).

    Returns
    -------
    ndarray [ceil((frames - offset) / tau_state), ...]
    """
    if tau_state < 1 or not 0 <= offset < tau_state:
        raise ValueError(f"need tau_state >= 1 and 0 <= offset < tau_state, got {tau_state}, {offset}")
    return np.asarray(x)[offset::tau_state]


def random_subsets(n_nodes, sizes, trials, seed):
    """Random node subsets, N_select nodes drawn without replacement, ``trials`` per size.

    Each subset comes from its own generator seeded by ``(seed, n_select, trial)``, so a subset does
    not change when other sizes or trials are added.

    Parameters
    ----------
    n_nodes : int
        Number of nodes to draw from (20,000 in the paper).
    sizes : sequence of int
        N_select values, each <= n_nodes.
    trials : int
    seed : int

    Returns
    -------
    list of (n_select, trial, index) : (int, int, ndarray [n_select] of int, sorted)
    """
    out = []
    for n in sizes:
        if not 1 <= n <= n_nodes:
            raise ValueError(f"N_select = {n} is outside [1, n_nodes = {n_nodes}]")
        for trial in range(trials):
            rng = np.random.default_rng([int(seed), int(n), int(trial)])
            out.append((int(n), trial, np.sort(rng.choice(n_nodes, size=int(n), replace=False))))
    return out


def effective_rank(states, method="entropy"):
    """Effective rank of a state matrix after standardising its columns.

    Parameters
    ----------
    states : ndarray [samples, features]
    method : {"entropy", "participation"}
        ``"entropy"``: exp of the Shannon entropy of the normalised singular values
        p_i = s_i / sum s (Roy & Vetterli 2007); ``"participation"``: participation ratio of the
        eigenvalues of the covariance, (sum s_i^2)^2 / sum s_i^4. Both equal r for r equal,
        nonzero singular values, and lie in [1, min(samples, features)].

    Returns
    -------
    float
        0 for an all-constant matrix.
    """
    (x,) = standardise(np.asarray(states, dtype=float).reshape(len(states), -1))
    gram = x.T @ x if x.shape[1] <= x.shape[0] else x @ x.T
    lam = np.clip(np.linalg.eigvalsh(gram), 0.0, None)        # s_i^2
    if lam.sum() <= 0:
        return 0.0
    if method == "participation":
        return float(lam.sum() ** 2 / (lam ** 2).sum())
    if method != "entropy":
        raise ValueError(f"method must be 'entropy' or 'participation', got {method!r}")
    p = np.sqrt(lam) / np.sqrt(lam).sum()
    p = p[p > 0]
    return float(np.exp(-(p * np.log(p)).sum()))
