"""Tests of sss.stereo: 3D skeletons from two perpendicular views (eq. A6)."""

import itertools

import numpy as np
import pandas as pd
import pytest

from sss.stereo import (
    align_views,
    monotone_align,
    reconstruct_3d,
    reconstruct_frame,
    run,
    write_outputs,
)

K_SIDE = 0.8                      # side camera magnification relative to the front one
OFF_F = np.array([200.0, 50.0])   # front image offset of (X, Z)
OFF_S = np.array([150.0, 30.0])   # side image offset of (Y, Z), after magnification


def helix(u):
    """Helix segment monotone in z, [len(u), 3] px, u in [0, 1]."""
    th = 1.5 * np.pi * np.asarray(u)
    return np.c_[60 * np.cos(th), 60 * np.sin(th), 40 * th]


def bent(u):
    """Bent, non-planar curve monotone in z (z' > 0 everywhere), [len(u), 3] px."""
    u = np.asarray(u)
    return np.c_[80 * np.sin(2.2 * u) - 30 * u ** 2, 50 * u ** 3 - 40 * np.sin(3 * u),
                 250 * u + 30 * u ** 2]


def project(curve, uf, us):
    """Orthographic front (X, Z) and magnified side (K Y, K Z) views, each on its own grid."""
    F = curve(uf)[:, [0, 2]] + OFF_F
    S = K_SIDE * curve(us)[:, [1, 2]] + OFF_S
    return F, S


def truth_front_px(curve, n):
    """Ground truth in the reconstruction's frame: y = x_s / K, resampled by 3D arc length."""
    P = curve(np.linspace(0, 1, 20001)) + np.array([OFF_F[0], OFF_S[0] / K_SIDE, OFF_F[1]])
    s = np.r_[0, np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))]
    v = np.linspace(0, s[-1], n)
    return np.stack([np.interp(v, s, P[:, d]) for d in range(3)], axis=1)


def grids():
    """Different, non-uniform parametrisations of the two views' polylines."""
    uf = np.linspace(0, 1, 150) ** 1.4
    us = 1 - (1 - np.linspace(0, 1, 237)) ** 1.3
    return uf, us


@pytest.mark.parametrize("curve", [helix, bent])
def test_reconstruct_analytic_curve(curve):
    F, S = project(curve, *grids())
    p, info = reconstruct_frame(F, S, n_points=500, expected_ratio=K_SIDE)
    assert info["status"] == "ok", info["reason"]
    assert info["scale"] == pytest.approx(1 / K_SIDE, rel=1e-6)
    err = np.linalg.norm(p - truth_front_px(curve, 500), axis=1)
    assert err.mean() < 0.05 and err.max() < 0.2
    assert info["cost"] < 0.01


def test_align_views_monotone_and_scaled():
    F, S = project(helix, *grids())
    t_f, t_s, cost, al = align_views(F, S, n_samples=120, return_info=True)
    for t in (t_f, t_s):
        assert t[0] == 0 and t[-1] == 1 and np.all(np.diff(t) >= 0)
    assert al["scale"] == pytest.approx(1 / K_SIDE)
    # refinement never makes the A6 cost worse than the exact grid optimum
    assert cost <= al["grid_cost"] + 1e-9
    _, _, cost_grid = align_views(F, S, n_samples=120, refine=False)
    assert cost_grid == pytest.approx(al["grid_cost"])


def brute_force(a, b):
    n, m = len(a), len(b)
    best = np.inf
    for mid in itertools.combinations_with_replacement(range(m), n - 2):
        k = (0, *mid, m - 1)
        best = min(best, sum(abs(a[i] - b[j]) for i, j in enumerate(k)))
    return best


@pytest.mark.parametrize("seed", range(6))
def test_dp_matches_brute_force(seed):
    rng = np.random.default_rng(seed)
    n, m = rng.integers(2, 7), rng.integers(1, 8)
    a, b = rng.normal(size=n), rng.normal(size=m)
    k, cost = monotone_align(a, b)
    assert k[0] == 0 and k[-1] == m - 1 and np.all(np.diff(k) >= 0)
    assert cost == pytest.approx(np.abs(a - b[k]).sum())
    assert cost == pytest.approx(brute_force(a, b))


def test_wild_z_range_is_flagged():
    F, S = project(helix, *grids())
    S_squashed = np.c_[S[:, 0], S[:, 1] * 0.3]              # side z range 0.3x of expected
    p, info = reconstruct_frame(F, S_squashed, n_points=100, expected_ratio=K_SIDE)
    assert info["status"] == "flagged" and "ratio" in info["reason"]
    assert np.isnan(p).all()


def test_nan_view_is_flagged():
    F, S = project(helix, *grids())
    p, info = reconstruct_frame(F, np.full_like(S, np.nan), n_points=100)
    assert info["status"] == "flagged" and "side" in info["reason"]
    assert np.isnan(p).all()


def test_non_monotone_view_is_flagged():
    uf, us = grids()
    F, S = project(helix, uf, us)
    F_hook = np.c_[F[:, 0], F[:, 1] - 60 * np.sin(np.pi * uf) ** 8]   # z goes back up mid-curve
    p, info = reconstruct_frame(F_hook, S, n_points=100, expected_ratio=K_SIDE)
    assert info["status"] == "flagged" and "monotone" in info["reason"]
    assert np.isnan(p).all()


def skeleton_dict(curve_pts, frames, ok):
    """A skeleton.npz-like dict with one arm."""
    pts = np.stack(curve_pts)[:, None].astype(np.float32)
    return dict(points=pts, ok=np.asarray(ok)[:, None], frame=np.asarray(frames, np.int64),
                fps=np.float64(25.0))


def two_view_sequence():
    """Front frames 10..14 (12 flagged by skeletonize), side frames 11..15 (13 with a wild z)."""
    uf, us = grids()
    views = {}
    for f in range(10, 16):
        c = lambda u, f=f: helix(u) * [1, 1, 1 + 0.05 * (f - 10)]   # noqa: E731
        views[f] = project(c, uf, us)
    Ss = {f: v[1] for f, v in views.items()}
    Ss[13] = np.c_[Ss[13][:, 0], Ss[13][:, 1] * 3.0]
    ff, fs = range(10, 15), range(11, 16)
    front = skeleton_dict([views[f][0] for f in ff], list(ff), [f != 12 for f in ff])
    side = skeleton_dict([Ss[f] for f in fs], list(fs), [True] * 5)
    return front, side


def test_reconstruct_3d_frames_and_flags():
    front, side = two_view_sequence()
    res = reconstruct_3d(front, side, n_points=200)
    assert list(res["frame"]) == [11, 12, 13, 14]
    assert res["points"].shape == (4, 200, 3) and res["points"].dtype == np.float32
    assert list(res["ok"]) == [True, False, False, True]
    t = res["table"]
    assert list(t.columns) == ["frame", "status", "reason", "z_range_front", "z_range_side",
                               "cost"]
    assert "front view flagged" in t.reason[1] and "ratio" in t.reason[2]
    assert res["expected_ratio"] == pytest.approx(K_SIDE, rel=1e-3)
    assert np.isnan(res["points"][~res["ok"]]).all() and np.isfinite(res["points"][res["ok"]]).all()
    # the ok frames match the truth of their own frame
    c = lambda u: helix(u) * [1, 1, 1.05]                           # noqa: E731
    err = np.linalg.norm(res["points"][0] - truth_front_px(c, 200), axis=1)
    assert err.mean() < 0.05


def test_write_outputs_round_trip(tmp_path):
    front, side = two_view_sequence()
    res = reconstruct_3d(front, side, n_points=50)
    paths = write_outputs(res, tmp_path / "out")
    with np.load(paths["npz"]) as z:
        np.testing.assert_array_equal(z["points"], res["points"])
        np.testing.assert_array_equal(z["ok"], res["ok"])
        np.testing.assert_array_equal(z["frame"], res["frame"])
        assert float(z["fps"]) == 25.0 and z["points"].dtype == np.float32
    t = pd.read_csv(paths["csv"], keep_default_na=False, na_values=[""])
    assert list(t.frame) == list(res["frame"])
    assert list(t.status) == list(res["table"].status)


def test_run_from_directories(tmp_path):
    front, side = two_view_sequence()
    for name, d in (("front", front), ("side", side)):
        (tmp_path / name).mkdir()
        np.savez(tmp_path / name / "skeleton.npz", **d)
    res = run(tmp_path / "front", tmp_path / "side", tmp_path / "out", n_points=64)
    assert (tmp_path / "out" / "skeleton3d.npz").is_file()
    assert (tmp_path / "out" / "stereo.csv").is_file()
    assert res["points"].shape[1:] == (64, 3)
    with pytest.raises(ValueError, match="skeleton.npz"):
        run(tmp_path / "front", tmp_path / "nowhere", tmp_path / "out2")
