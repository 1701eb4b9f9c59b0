"""sss.analysis against systems with known answers (delay line, noise, exact linear maps,
synthetic bodies with built-in arm synchrony and leading-arm switches)."""

import numpy as np
import pandas as pd
import pytest
from scipy.ndimage import gaussian_filter1d
from sklearn.linear_model import LogisticRegression

from sss.analysis import (
    arm_speed_correlation,
    effective_rank,
    leading_arm,
    logistic_path,
    memory_capacity,
    memory_function,
    mutual_information,
    nmse,
    point_correlation_blocks,
    random_subsets,
    reconstruction_nmse,
    relative_coordinates,
    sample_every,
    speed,
    sweep,
    tangent_features,
)

SPLIT = dict(n_train=1250, n_eval=1250, washout=100)
T = 100 + 1250 + 1250


@pytest.fixture(autouse=True, scope="module")
def _one_blas_thread():
    from threadpoolctl import threadpool_limits
    with threadpool_limits(1):
        yield


def binary_input(seed=0, n=T):
    return np.random.default_rng(seed).integers(0, 2, n)


def delay_line(u, depth):
    """States [T, depth]: x_j(t) = u(t - j), zeros before the start."""
    return np.stack([np.r_[np.zeros(j), u[:len(u) - j]] for j in range(depth)], axis=1)


# ----------------------------------------------------------------------------- features

def test_tangent_features_and_sampling():
    pts = np.random.default_rng(1).normal(size=(7, 30, 2))
    x = tangent_features(pts, k=10)
    assert x.shape == (7, 40)
    np.testing.assert_allclose(x[3, 2 * 5:2 * 5 + 2], pts[3, 15] - pts[3, 5])
    assert tangent_features(np.zeros((2, 10010, 2))).shape == (2, 20000)
    np.testing.assert_array_equal(sample_every(np.arange(30), 11, offset=10), [10, 21])
    with pytest.raises(ValueError):
        tangent_features(pts, k=30)


def test_random_subsets_seeded_and_unique():
    subs = random_subsets(20000, [1, 5, 1000], trials=3, seed=4)
    assert [(n, t) for n, t, _ in subs] == [(n, t) for n in (1, 5, 1000) for t in range(3)]
    assert all(len(np.unique(i)) == n and i.max() < 20000 for n, _, i in subs)
    again = random_subsets(20000, [1000], trials=3, seed=4)
    np.testing.assert_array_equal(subs[-1][2], again[-1][2])
    assert not np.array_equal(subs[-1][2], subs[-2][2])


def test_effective_rank_of_white_and_low_rank_states():
    rng = np.random.default_rng(2)
    white = rng.normal(size=(100000, 5))
    assert effective_rank(white) == pytest.approx(5, abs=0.01)
    assert effective_rank(white, "participation") == pytest.approx(5, abs=0.02)
    low = rng.normal(size=(500, 6)) @ rng.normal(size=(6, 40))              # rank 6 in 40 nodes
    assert 1 < effective_rank(low) <= 6 + 1e-9
    assert effective_rank(np.ones((10, 3))) == 0.0


# ----------------------------------------------------------------------------- memory task

def test_mutual_information_known_values():
    a = np.tile([0, 1], 500)
    assert mutual_information(a, a) == pytest.approx(1.0)
    assert mutual_information(a, 1 - a) == pytest.approx(1.0)
    assert mutual_information(a, np.ones_like(a)) == 0.0
    b = np.tile([0, 0, 1, 1], 250)         # independent of a, exactly uniform joint
    assert mutual_information(a, b) == pytest.approx(0.0, abs=1e-12)
    # binary symmetric channel with flip probability 0.1: 1 - H(0.1)
    flip = np.zeros(1000, int)
    flip[0::20] = flip[11::20] = 1                 # 10 % flips, half on each value of a
    h = -(0.1 * np.log2(0.1) + 0.9 * np.log2(0.9))
    assert mutual_information(a, a ^ flip) == pytest.approx(1 - h, abs=1e-3)
    np.testing.assert_allclose(mutual_information(np.c_[a, a], np.c_[a, b]), [1, 0], atol=1e-12)


def test_logistic_path_matches_scikit_learn():
    rng = np.random.default_rng(5)
    x = rng.normal(size=(400, 15)) @ rng.normal(size=(15, 15))      # correlated features
    y = (x @ rng.normal(size=(15, 3)) + rng.normal(size=(400, 3)) > 0).astype(float)
    dec, _ = logistic_path(x[:300], y[:300], x[300:], [0.01, 1.0], tol=1e-10, return_decision=True)
    mu, sd = x[:300].mean(0), x[:300].std(0)
    for i, c in enumerate([0.01, 1.0]):
        for j in range(3):
            ref = LogisticRegression(C=c, tol=1e-10, max_iter=10000).fit((x[:300] - mu) / sd, y[:300, j])
            np.testing.assert_allclose(dec[i, :, j], ref.decision_function((x[300:] - mu) / sd),
                                       atol=1e-3)


def test_delay_line_capacity_equals_depth():
    depth = 8
    u = binary_input(0)
    df = memory_function(delay_line(u, depth), u, delays=range(31), seed=0, **SPLIT)
    assert list(df.columns) == ["delay", "mi_bits", "mi_bits_corrected"]
    assert (df["mi_bits"][:depth] > 0.95).all()
    assert (df["mi_bits"][depth:] < 0.02).all()
    cap, cap_corr = memory_capacity(df)
    assert abs(cap - depth) < 0.1 * depth and abs(cap_corr - depth) < 0.1 * depth
    assert df.attrs["regularisation"] in df.attrs["Cs"]


def test_c_grid_extends_past_its_top_edge():
    """A grid whose top C is still the CV optimum is extended until the CV capacity stops rising."""
    from sss.analysis.memory import MIN_GAIN
    u = binary_input(3)
    x = delay_line(u, 8) + 0.3 * np.random.default_rng(11).normal(size=(T, 8))
    fixed = memory_function(x, u, delays=range(12), seed=0, Cs=(1e-4, 1e-3), max_C=1e-3, **SPLIT)
    assert fixed.attrs["Cs"] == [1e-4, 1e-3] and fixed.attrs["regularisation"] == 1e-3   # at the edge
    df = memory_function(x, u, delays=range(12), seed=0, Cs=(1e-4, 1e-3), max_C=1e4, **SPLIT)
    cs, cv = df.attrs["Cs"], np.array(df.attrs["cv_capacity"])
    assert len(cs) > 2 and cs == sorted(cs) and max(cs) <= 1e4 and len(cv) == len(cs)
    best = cs.index(df.attrs["regularisation"])
    assert best < len(cs) - 1 or cv[-1] - cv[-2] <= MIN_GAIN      # interior optimum or a plateau
    assert cv[best] > cv[1] and memory_capacity(df)[0] > memory_capacity(fixed)[0]


@pytest.mark.parametrize("n_nodes, n_train", [(40, 1250), (400, 500)])   # 2nd: separable data
def test_noise_states_have_zero_corrected_capacity(n_nodes, n_train):
    u = binary_input(1)
    noise = np.random.default_rng(6).normal(size=(T, n_nodes))
    df = memory_function(noise, u, delays=range(31), n_train=n_train, n_eval=1250, washout=100,
                         seed=1)
    cap, cap_corr = memory_capacity(df)
    assert abs(cap_corr) < 0.1
    assert cap_corr <= cap                      # the plug-in bias is positive


def test_memory_function_rejects_bad_input():
    u = binary_input(0)
    with pytest.raises(ValueError, match="washout"):
        memory_function(delay_line(u, 2), u, delays=range(31), n_train=1250, n_eval=1250, washout=10)
    with pytest.raises(ValueError, match="samples"):
        memory_function(delay_line(u, 2)[:2000], u[:2000], delays=range(5), **SPLIT)
    with pytest.raises(ValueError, match="binary"):
        memory_function(delay_line(u, 2), u + np.arange(T) % 3, delays=range(5), **SPLIT)


# ----------------------------------------------------------------------------- reconstruction

def test_nmse_exact_linear_target_and_mean_prediction():
    rng = np.random.default_rng(7)
    x = rng.normal(size=(T, 20))
    z = x @ rng.normal(size=(20, 3)) + 2.0
    df = reconstruction_nmse(x, pd.DataFrame(z, columns=["s0", "s1", "s2"]), **SPLIT)
    assert list(df["target"]) == ["s0", "s1", "s2"]
    assert (df["nmse"] < 1e-3).all()
    assert nmse(np.full(500, z[:500, 0].mean()), z[:500, 0]) == pytest.approx(1.0)
    # states unrelated to the target: no better than the mean
    far = reconstruction_nmse(rng.normal(size=(T, 5)), z[:, :1], **SPLIT)
    assert far["nmse"][0] == pytest.approx(1.0, abs=0.05)


# ----------------------------------------------------------------------------- sweep

def test_sweep_tables_round_trip(tmp_path):
    u = binary_input(2)
    rng = np.random.default_rng(8)
    nodes = np.c_[delay_line(u, 6), rng.normal(size=(T, 24))]
    sensors = delay_line(u, 3) + 0.1 * rng.normal(size=(T, 3))
    mem, cap, rec = sweep(nodes, u, sensors, sizes=[1, 4], trials=2, delays=range(8), seed=0,
                          n_jobs=1, **SPLIT)
    assert list(mem.columns) == ["n_select", "trial", "delay", "mi_bits", "mi_bits_corrected"]
    assert list(cap.columns) == ["n_select", "trial", "capacity", "capacity_corrected", "rank",
                                 "regularisation"]
    assert list(rec.columns) == ["n_select", "trial", "sensor", "nmse"]
    assert list(cap["n_select"]) == ["1", "1", "4", "4", "sensors"]
    assert len(mem) == 5 * 8 and len(rec) == 4 * 3
    base = cap.set_index("n_select").loc["sensors"]
    assert base["capacity_corrected"] == pytest.approx(3, abs=0.3)
    for name, df in {"memory": mem, "capacity": cap, "nmse": rec}.items():
        df.to_csv(tmp_path / f"{name}.csv", index=False)
        back = pd.read_csv(tmp_path / f"{name}.csv", dtype={"n_select": str})
        pd.testing.assert_frame_equal(back, df, check_dtype=False)


# ----------------------------------------------------------------------------- movement

def star(frames, arms, n_points, bend, basal, length=60.0):
    """Arms as circular arcs from the basal point: arm n at angle 2 pi n / arms, curvature bend[t, n]."""
    s = np.linspace(0, 1, n_points)
    phi = 2 * np.pi * np.arange(arms) / arms
    ang = phi[None, :, None] + bend[:, :, None] * s[None, None, :]        # tangent angle
    step = np.stack([np.cos(ang), np.sin(ang)], axis=-1) * (length / (n_points - 1))
    pts = np.cumsum(step, axis=2) - step[:, :, :1]
    return pts + basal[:, None, None, :]


def test_arm_speed_correlation_recovers_synchronised_pairs():
    rng = np.random.default_rng(9)
    frames = 800
    drive = gaussian_filter1d(rng.normal(size=(frames, 2)), 4, axis=0) * 8    # one drive per pair
    bend = drive[:, [0, 1, 0, 1]] + 0.02 * rng.normal(size=(frames, 4))       # arms 1/3 and 2/4
    walk = np.cumsum(rng.normal(size=(frames, 2)), axis=0) + 200              # common translation
    pts = star(frames, 4, 50, bend, walk)
    np.testing.assert_allclose(relative_coordinates(pts, walk)[:, :, 0], 0, atol=1e-9)
    assert speed(pts).shape == (frames - 1, 4, 50)
    c = arm_speed_correlation(pts, walk)
    assert c.shape == (4, 4)
    off = c - 2 * np.eye(4)
    np.testing.assert_array_equal(off.argmax(axis=1), [2, 3, 0, 1])
    assert min(c[0, 2], c[1, 3]) > 0.8 and np.abs(c[[0, 0, 2, 2], [1, 3, 1, 3]]).max() < 0.3
    blocks = point_correlation_blocks(pts, walk, n_points=10)
    assert blocks.shape == (40, 40)
    mean = np.nanmean(blocks.reshape(4, 10, 4, 10), axis=(1, 3))
    assert mean[0, 2] > 0.7 and mean[0, 1] < 0.3


def test_leading_arm_follows_a_switch():
    rng = np.random.default_rng(10)
    arms, frames = 5, 600
    phi = 2 * np.pi * np.arange(arms) / arms
    heading = np.r_[np.full(250, phi[1]), np.full(250, phi[3])]
    vel = np.c_[np.cos(heading), np.sin(heading)]
    vel = np.r_[vel, np.zeros((100, 2))]                                      # then at rest
    basal = np.cumsum(vel, axis=0) + 0.01 * rng.normal(size=(frames, 2))
    bend = 0.3 * np.sin(np.arange(frames)[:, None] / 7.0 + np.arange(arms))
    pts = star(frames, arms, 40, bend, basal)
    pts[300, 2] = np.nan                                                       # a missing arm
    lead = leading_arm(pts, basal, window=15, min_speed=0.2)
    assert lead.shape == (frames,) and lead.dtype.kind == "i"
    assert (lead[20:230] == 1).mean() > 0.95
    assert (lead[270:480] == 3).mean() > 0.95
    assert (lead[520:] == -1).all()
