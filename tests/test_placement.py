"""Sensor placement (sss.analysis.placement) on a planted system whose best positions are known."""
import numpy as np
import pytest
from scipy.special import ndtr

from sss.analysis import memory_function
from sss.analysis._blocked_cv import split_parts
from sss.analysis.placement import (
    candidate_positions,
    gaussian_channel_bits,
    greedy_placement,
    memory_scorer,
    parse_positions,
    placement_table,
    position_features,
    sensors_matched,
    surrogate_rank_correlation,
    swap_refine,
    tangent_index,
)
from sss.errors import InputError
from sss.cases.claims import placement_claims

N_POS, SIGMA = 30, 0.5
PLANTED = {4: (0, 1), 17: (2, 3), 25: (4, 5)}        # position -> the delays its two components carry
WASHOUT, N_TRAIN, N_EVAL = 10, 600, 600
DELAYS = range(8)


def h2(p):
    return -(p * np.log2(p) + (1 - p) * np.log2(1 - p))


#: each planted component is (2 u(t - d) - 1) + SIGMA noise: a thresholded read-out errs with
#: probability Phi(-1 / SIGMA), so the known capacity is 6 (1 - H2(Phi(-1 / SIGMA))) bits
KNOWN_CAPACITY = 6 * (1 - h2(ndtr(-1 / SIGMA)))


def planted_system(seed=0):
    """(features [samples, N_POS, 2], u [samples]): delayed copies of u at PLANTED among noise.

    The other positions are slow noise (random walks, unrelated to u) and three decoys that mix all
    six delays weakly, so a position that looks informative alone is not the right one to pick."""
    rng = np.random.default_rng(seed)
    n = WASHOUT + N_TRAIN + N_EVAL
    u = rng.integers(0, 2, n)
    bits = lambda d: 2.0 * np.roll(u, d) - 1.0                                  # noqa: E731
    walk = np.cumsum(rng.normal(size=(n, N_POS, 2)), axis=0) / 10
    features = walk + rng.normal(size=(n, N_POS, 2))
    for pos, ds in PLANTED.items():
        features[:, pos] = np.stack([bits(d) for d in ds], axis=1) + SIGMA * rng.normal(size=(n, 2))
    for pos in (9, 12, 28):                                                    # decoys
        features[:, pos, 0] = 0.6 * (bits(0) + bits(2) + bits(4)) + rng.normal(size=n)
        features[:, pos, 1] = 0.6 * (bits(1) + bits(3) + bits(5)) + rng.normal(size=n)
    return features, u


def as_tangent_states(features):
    """Features [samples, p, 2] as tangent states whose vector i sits at candidate i (k = 1)."""
    return features.reshape(len(features), -1)


@pytest.fixture(scope="module")
def system():
    return planted_system()


@pytest.fixture(scope="module")
def table(system):
    features, u = system
    return placement_table(as_tangent_states(features), u, k=1, k_max=3, trials=3, n_candidates=N_POS,
                           delays=DELAYS, n_train=N_TRAIN, n_eval=N_EVAL, washout=WASHOUT, n_jobs=1)


def test_gaussian_channel_bits_matches_the_binary_channel():
    # r2 = 0.8 <=> signal / noise = 2: error probability Phi(-2) = 0.02275
    assert gaussian_channel_bits(0.8) == pytest.approx(1 - h2(ndtr(-2.0)), abs=1e-9)
    assert gaussian_channel_bits([0.0, 1.0]) == pytest.approx([0.0, 1.0], abs=1e-6)


def test_surrogate_of_one_planted_position_is_its_two_delays(system):
    features, u = system
    train, _ = split_parts(len(u), WASHOUT, N_TRAIN, N_EVAL)
    score = memory_scorer(features, u, DELAYS, train)
    # r2 of a copy with noise SIGMA is 1 / (1 + SIGMA^2): two delays of that channel each
    assert score([4]) == pytest.approx(2 * gaussian_channel_bits(1 / (1 + SIGMA ** 2)), abs=0.1)
    assert score([0]) < 0.05


def test_scorer_never_sees_the_evaluation_part(system):
    features, u = system
    train, evaluate = split_parts(len(u), WASHOUT, N_TRAIN, N_EVAL)
    leaked = features.copy()
    leaked[evaluate, 0] = 2.0 * np.stack([np.roll(u, 6), np.roll(u, 7)], axis=1)[evaluate] - 1.0
    a, b = memory_scorer(features, u, DELAYS, train), memory_scorer(leaked, u, DELAYS, train)
    assert a([0, 4]) == b([0, 4])


def test_greedy_recovers_the_planted_positions(system):
    features, u = system
    train, _ = split_parts(len(u), WASHOUT, N_TRAIN, N_EVAL)
    path = greedy_placement(memory_scorer(features, u, DELAYS, train), N_POS, k_max=4)
    assert set(path[2][0]) == set(PLANTED)
    assert set(PLANTED) <= set(path[3][0])


def test_swap_refinement_escapes_a_greedy_trap():
    # position 0 is best alone, but 1 and 2 together beat every pair that holds 0
    table = {(0,): 3.0, (1,): 2.0, (2,): 2.0, (0, 1): 3.5, (0, 2): 3.5, (1, 2): 5.0}
    scorer = lambda s: table[tuple(sorted(s))]                                 # noqa: E731
    assert greedy_placement(scorer, 3, 2, swap=False)[1] == ((0, 1), 3.5)
    assert greedy_placement(scorer, 3, 2)[1] == ((1, 2), 5.0)
    assert swap_refine(scorer, (0, 1), 3) == ((1, 2), 5.0)


def test_table_greedy_reaches_the_known_capacity(table):
    greedy = table[table["method"] == "greedy"].set_index("k")
    planted = np.sort(candidate_positions(N_POS)[list(PLANTED)])
    assert parse_positions(greedy.loc[3, "positions"]) == pytest.approx(planted, abs=1e-3)
    assert greedy.loc[3, "capacity_corrected"] == pytest.approx(KNOWN_CAPACITY, abs=0.3)
    random3 = table[(table["method"] == "random") & (table["k"] == 3)]
    assert greedy.loc[3, "capacity"] > random3["capacity"].max() + 1.0
    assert len(table[table["method"] == "even"]) == 3 and len(random3) == 3


def test_table_capacity_is_the_exact_task_on_the_chosen_features(system, table):
    features, u = system
    row = table[(table["method"] == "greedy") & (table["k"] == 2)].iloc[0]
    idx = tangent_index(parse_positions(row["positions"]), N_POS, 1)
    exact = memory_function(features[:, idx].reshape(len(u), -1), u, DELAYS, N_TRAIN, N_EVAL, WASHOUT)
    assert row["capacity"] == pytest.approx(exact["mi_bits"].sum(), abs=1e-9)


def test_sensor_baseline_and_match_count(system, tmp_path):
    features, u = system
    sensors = features[:, list(PLANTED), 0]                     # three "sensors" carry delays 0, 2, 4
    t = placement_table(as_tangent_states(features), u, k=1, sensors=sensors, sensor_positions=[0.1, 0.5, 0.9],
                        k_max=2, trials=1, n_candidates=N_POS, delays=DELAYS, n_train=N_TRAIN, n_eval=N_EVAL,
                        washout=WASHOUT, n_jobs=1)
    base = t[t["method"] == "sensors"].iloc[0]
    assert base["k"] == 3 and np.isnan(base["nmse"])
    assert base["capacity_corrected"] == pytest.approx(3 * (1 - h2(ndtr(-1 / SIGMA))), abs=0.2)
    assert t.loc[t["method"] == "greedy", "nmse"].notna().all()
    match = sensors_matched(t)
    assert match["greedy"] == 2                                 # two planted positions carry four delays
    t.to_csv(tmp_path / "placement.csv", index=False)
    (claim,) = placement_claims(tmp_path / "placement.csv")
    assert claim["holds"] and "reached by 2 greedy-placed" in claim["run"]


def test_surrogate_ranks_like_the_exact_task(table):
    rho = surrogate_rank_correlation(table)
    assert rho["pooled"] > 0.7


@pytest.mark.parametrize("span", [0.0, 0.1, 0.4])
def test_curvature_of_a_circle(span):
    # a circle of radius 50 px sampled at N = 201 points over a quarter turn: curvature 1/50 everywhere
    t = np.linspace(0, np.pi / 2, 201)
    pts = np.stack([50 * np.cos(t), 50 * np.sin(t)], axis=-1)[None]
    states = (pts[:, 5:] - pts[:, :-5]).reshape(1, -1)
    kappa = position_features(states, [0.3, 0.5, 0.7], k=5, kind="curvature", span=span)
    assert kappa.shape == (1, 3, 1)
    assert np.abs(kappa).ravel() == pytest.approx(1 / 50, rel=0.01)


def test_bad_input_is_named():
    with pytest.raises(InputError, match="kind"):
        position_features(np.zeros((5, 8)), [0.5], k=1, kind="angle")
    with pytest.raises(InputError, match="arc-length"):
        tangent_index([1.5], 10, 1)
    with pytest.raises(InputError, match="n_candidates"):
        placement_table(np.zeros((50, 8)), np.zeros(50), k=1, n_candidates=5)
