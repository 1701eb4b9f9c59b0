"""Synthetic animal case studies (issue 3) checked against their own ground truth, in quick mode."""

import json

import cv2
import numpy as np
import pytest

from sss import synth
from sss.synth.brittle_star import min_arm_gap
from sss.synth.files import read_video
from sss.synth.render import body_coverage, curve_from_angles, tube_area

ANIMALS = ("dead_trout", "brittle_star", "hydra")


@pytest.fixture(scope="module")
def cases(tmp_path_factory):
    out = {}
    for case in ANIMALS:
        d = tmp_path_factory.mktemp(case)
        meta = synth.generate(case, d, quick=True, seed=3)
        out[case] = (d, meta, dict(np.load(d / "truth.npz")))
    return out


def _arclength(c):
    return np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(c, axis=0).T))])


def _tubes(case, meta, truth, f):
    """Tubes of frame f as the generator draws them (the star's disc added)."""
    cls, rs = list(truth["centerlines"][f]), list(truth["radius"][f])
    if case == "brittle_star":
        cls.append(truth["basal"][f][None])
        rs.append(np.array([meta["disc_radius_px"]]))
    return cls, rs


def test_unknown_case_names_valid_ones():
    with pytest.raises(ValueError, match="brittle_star"):
        synth.generate("octopus", "/nonexistent")


@pytest.mark.parametrize("case", ANIMALS)
def test_same_seed_same_files(case, tmp_path):
    a = synth.generate(case, tmp_path / "a", n_frames=25, seed=7, quick=True)
    b = synth.generate(case, tmp_path / "b", n_frames=25, seed=7, quick=True)
    synth.generate(case, tmp_path / "c", n_frames=25, seed=8, quick=True)
    assert a == b
    assert (tmp_path / "a/truth.npz").read_bytes() == (tmp_path / "b/truth.npz").read_bytes()
    assert (tmp_path / "a/truth.npz").read_bytes() != (tmp_path / "c/truth.npz").read_bytes()
    va, vb = read_video(tmp_path / "a" / a["video"]), read_video(tmp_path / "b" / b["video"])
    assert va.shape[0] == 25 and np.array_equal(va, vb)


@pytest.mark.parametrize("case", ANIMALS)
def test_files_and_video(case, cases):
    d, meta, truth = cases[case]
    F, A, M, _ = truth["centerlines"].shape
    assert truth["centerlines"].dtype == np.float32 and M == 1000
    assert truth["radius"].shape == (F, A, M) and truth["basal"].shape == (F, 2)
    assert A == (5 if case == "brittle_star" else 1)
    assert json.loads((d / "meta.json").read_text()) == meta
    assert float(truth["fps"]) == meta["fps"] > 0
    assert {"arms", "basal_mode", "polarity", "threshold", "epsilon", "n_points"} <= set(meta["skeletonize"])
    cap = cv2.VideoCapture(str(d / meta["video"]))
    n = 0
    while True:
        ok, frame = cap.read()
        if not ok:
            break
        assert frame.shape[:2] == (meta["frame_size"][1], meta["frame_size"][0])
        n += 1
    assert n == F == meta["n_frames"]
    np.testing.assert_allclose(truth["basal"], truth["centerlines"][:, 0, 0], atol=1e-4)


@pytest.mark.parametrize("case", ANIMALS)
def test_centreline_inside_rendered_body(case, cases):
    d, meta, truth = cases[case]
    shape = meta["frame_size"][::-1]
    video = read_video(d / meta["video"])
    for f in range(0, len(video), 10):
        cls, rs = _tubes(case, meta, truth, f)
        cov = body_coverage(cls, rs, shape)
        thr = 0.5 * (np.median(video[f]) + np.percentile(video[f], 1))
        for c in truth["centerlines"][f]:
            s = _arclength(c)
            inner = c[(s > 1.0) & (s < s[-1] - 1.0)]
            x, y = np.rint(inner).astype(int).T
            assert cov[y, x].min() > 0.5
            assert video[f][y, x].max() < thr  # dark body under the centreline in the video too


def test_disc_and_capsule_area_analytic():
    r, R = 6.3, 17.2
    s = np.linspace(0, 200, 1000)
    pts = curve_from_angles(np.array([60.0, 120.0]), 0.6 * np.sin(s / 40), s[1])
    rad = 1.5 + (r - 1.5) * (1 - s / 200)
    assert body_coverage([pts], [rad], (300, 320)).sum() == pytest.approx(tube_area(rad, s), rel=0.005)
    assert body_coverage([np.array([[50.3, 40.6]])], [R], (100, 100)).sum() == pytest.approx(np.pi * R * R, rel=0.005)


@pytest.mark.parametrize("case", ANIMALS)
def test_mask_area_matches_radius_profile(case, cases):
    d, meta, truth = cases[case]
    shape = meta["frame_size"][::-1]
    for f in range(0, len(truth["basal"]), 15):
        cls, rs = _tubes(case, meta, truth, f)
        area = body_coverage(cls, rs, shape).sum()
        if case == "brittle_star":  # disc + arms beyond it + the lens between disc and straight root
            R = meta["disc_radius_px"]
            expect = np.pi * R * R
            for c, r in zip(cls[:5], rs[:5]):
                s = _arclength(c)
                out = s >= R
                rr = float(np.interp(R, s, r))
                lens = 2 * rr * R - (rr * np.sqrt(R * R - rr * rr) + R * R * np.arcsin(rr / R))
                expect += np.trapezoid(2 * r[out], s[out]) + 0.5 * np.pi * r[-1] ** 2 + lens
        else:
            expect = tube_area(rs[0], _arclength(cls[0]))
        assert area == pytest.approx(expect, rel=0.015)


def test_brittle_star_arms_never_touch_and_stay_in_frame(cases):
    d, meta, truth = cases["brittle_star"]
    gap = min_arm_gap(truth["centerlines"], truth["radius"], truth["basal"], meta["disc_radius_px"], every=5)
    assert gap.min() > 0
    W, H = meta["frame_size"]
    c, r = truth["centerlines"], truth["radius"][..., None]
    assert (c - r).min() >= 0 and (c[..., 0] + r[..., 0]).max() < W and (c[..., 1] + r[..., 0]).max() < H


def test_brittle_star_arm_order_and_leader_switch(cases):
    d, meta, truth = cases["brittle_star"]
    F = len(truth["basal"])
    lead = np.loadtxt(d / "leading_arm.csv", delimiter=",", skiprows=1, dtype=int)
    switch = meta["leading_arm"]["switch_frame"]
    assert abs(switch - round(F * 500 / 843)) <= 1
    assert (lead[:switch, 1] == 2).all() and (lead[switch:, 1] == 3).all()
    # arm 1 points up, numbering goes clockwise on screen (angle increases with y down)
    tips = truth["centerlines"][0, :, -1] - truth["basal"][0]
    ang = np.unwrap(np.arctan2(tips[:, 1], tips[:, 0]))
    assert tips[0, 1] < -0.8 * np.linalg.norm(tips[0]) and np.all(np.diff(ang) > 0)
    # the disc moves in the leading arm's direction
    for a, b, arm in ((0, switch - 20, 2), (switch + 20, F - 1, 3)):
        move = truth["basal"][b] - truth["basal"][a]
        arm_dir = truth["centerlines"][a, arm - 1, -1] - truth["basal"][a]
        assert np.dot(move, arm_dir) / (np.linalg.norm(move) * np.linalg.norm(arm_dir)) > 0.8


def test_brittle_star_arms_adjacent_to_leader_move_together(cases):
    d, meta, truth = cases["brittle_star"]
    switch = meta["leading_arm"]["switch_frame"]
    rel = truth["centerlines"][:, :, -1] - truth["basal"][:, None]  # tips relative to the disc
    speed = np.linalg.norm(np.diff(rel, axis=0), axis=-1)  # [F-1, 5]
    for seg, pair in ((slice(0, switch - 20), (0, 2)), (slice(switch + 20, None), (1, 3))):
        cc = np.corrcoef(speed[seg].T)
        others = [cc[i, j] for i in range(5) for j in range(i + 1, 5) if (i, j) != pair]
        assert cc[pair] > 0.8 and cc[pair] > max(others)


def test_trout_track_within_annotation_noise(cases):
    d, meta, truth = cases["dead_trout"]
    track = np.loadtxt(d / "basal_track.csv", delimiter=",", skiprows=1)
    assert np.array_equal(track[:, 0], np.arange(len(truth["basal"])))
    err = track[:, 1:] - truth["basal"]
    sigma = meta["params"]["annotation_sigma_px"]
    assert 0.7 * sigma < err.std() < 1.3 * sigma and np.abs(err).max() < 5 * sigma
    assert np.abs(err.mean(axis=0)).max() < 0.3 * sigma
    assert meta["skeletonize"]["basal_mode"] == "track"


@pytest.mark.parametrize("case", ANIMALS)
def test_bodies_inextensible_and_motion_trackable(case, cases):
    d, meta, truth = cases[case]
    c = truth["centerlines"].astype(np.float64)
    length = np.hypot(*np.diff(c, axis=2).transpose(3, 0, 1, 2)).sum(-1)  # [F, A]
    if case == "hydra":  # elongates and contracts by more than 1.5x, the foot stays on its row
        assert length.max() / length.min() > 1.5
        assert np.ptp(truth["basal"][:, 1]) < 1e-3
    else:
        assert np.ptp(length) / length.mean() < 1e-4
    step = np.linalg.norm(np.diff(c, axis=0), axis=-1).max()  # smooth motion: no point moves
    assert step < 0.8 * meta["skeletonize"]["epsilon"]  # farther than the tracking radius
