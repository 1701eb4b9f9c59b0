"""Soft octopus arm and two-camera arm generators: physics and ground truth (issue 3)."""

import json

import numpy as np
import pandas as pd
import pytest

from sss.params import SkeletonParams
from sss.synth import soft_arm, stereo_arm
from sss.synth.arm_physics import ArmParams, axis_rotation, planar_curvature, simulate
from sss.synth.files import read_video

N_STEPS = 60  # input steps of the quick soft-arm run (660 frames)


@pytest.fixture(scope="module")
def arm(tmp_path_factory):
    out = tmp_path_factory.mktemp("soft_arm")
    meta = soft_arm.generate(out, n_frames=N_STEPS * soft_arm.TAU_STATE, seed=3, quick=True)
    truth = dict(np.load(out / "truth.npz"))
    return out, meta, truth


def resample(cl, n):
    """[F, M, 2] curves -> [F, n, 2] equally spaced in arc length."""
    s = np.concatenate([np.zeros((len(cl), 1)), np.cumsum(np.linalg.norm(np.diff(cl, axis=1), axis=2), 1)], 1)
    v = np.linspace(0, 1, n)
    return np.stack([np.stack([np.interp(v * si[-1], si, c[:, d]) for d in range(2)], 1) for si, c in zip(s, cl)])


def test_axis_rotation_is_rodrigues():
    r = axis_rotation(np.array([0.0, -1.0, 0.0]), 0.3)
    assert np.allclose(r @ r.T, np.eye(3))
    assert np.allclose(r @ [0, 0, -1.0], [np.sin(0.3), 0, -np.cos(0.3)])  # swings the arm toward +x


def test_arm_comes_to_rest_when_input_stops():
    u = np.r_[soft_arm.binary_input(10, np.random.default_rng(0)), np.zeros(50, np.int8)]
    nodes = simulate(ArmParams(), soft_arm.planar_pose(u), len(u) * soft_arm.TAU_STATE, soft_arm.FPS)
    speed = np.linalg.norm(np.diff(nodes[:, -1], axis=0), axis=1) * soft_arm.FPS  # tip speed, m/s
    assert speed[: 10 * soft_arm.TAU_STATE].max() > 0.2      # it moved
    assert speed[-30:].max() < 2e-3                            # and came to rest (< 2 mm/s)


def test_curvature_bounded_no_fold(arm):
    _, meta, truth = arm
    cl = resample(truth["centerlines"][:, 0].astype(float), 51)
    seg = np.linalg.norm(np.diff(cl, axis=1), axis=2).mean()
    kappa = np.abs(planar_curvature(cl, seg))                    # 1/px at the 49 interior nodes
    r = truth["radius"][0, 0][np.linspace(0, 999, 51).astype(int)][1:-1]
    assert (kappa * r).max() < 0.5                                # bend radius > 2 half-widths
    assert kappa.max() * meta["px_per_m"] < 40.0                  # < 40 1/m anywhere


def test_arm_inside_frame_and_basal_fixed(arm):
    _, meta, truth = arm
    w, h = meta["frame_size"]
    c, r = truth["centerlines"][:, 0], truth["radius"][:, 0]
    assert (c[..., 0] - r).min() > 0 and (c[..., 0] + r).max() < w - 1
    assert (c[..., 1] - r).min() > 0 and (c[..., 1] + r).max() < h - 1
    assert np.allclose(c[:, 0], truth["basal"]) and np.ptp(truth["basal"], axis=0).max() < 1e-3
    assert np.allclose(truth["basal"][0], meta["skeletonize"]["basal"])


def test_sensors_follow_curvature(arm):
    out, meta, truth = arm
    pos = np.array(json.loads((out / "sensor_positions.json").read_text())["arc_length_fraction"])
    sensors = pd.read_csv(out / "sensors.csv")
    assert list(sensors.columns) == ["frame"] + [f"s{i}" for i in range(10)] and len(pos) == 10
    cl = resample(truth["centerlines"][:, 0].astype(float), 51)
    kappa = planar_curvature(cl, 1.0)
    s_nodes = np.arange(1, 50) / 50
    true = np.stack([np.interp(pos, s_nodes, k) for k in kappa])  # [F, 10]
    for i in range(10):
        r = np.corrcoef(sensors[f"s{i}"].to_numpy()[20:], true[20:, i])[0, 1]
        assert abs(r) > 0.8, (i, r)


def test_input_and_meta(arm):
    out, meta, _ = arm
    u = pd.read_csv(out / "input.csv")
    tau = meta["tau_state"]
    assert tau == 11 and len(u) == N_STEPS * tau and set(u.u) <= {0, 1}
    switches = np.flatnonzero(np.diff(u.u.to_numpy())) + 1
    assert np.all(switches % tau == 0)
    assert SkeletonParams.from_dict(meta["skeletonize"]).basal_mode == "fixed-row"


def test_centerline_inside_rendered_body(arm):
    out, meta, truth = arm
    video = read_video(out / meta["video"])
    assert len(video) == len(truth["centerlines"])
    level = 0.5 * (meta["style"]["background"] + meta["style"]["body"])
    for f in range(0, len(video), 37):
        c = np.rint(truth["centerlines"][f, 0, ::5]).astype(int)
        assert (video[f][c[:, 1], c[:, 0]] < level).mean() > 0.99


def test_same_seed_same_truth(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    for d in (a, b):
        soft_arm.generate(d, n_frames=44, seed=7, quick=True)
    ta, tb = np.load(a / "truth.npz"), np.load(b / "truth.npz")
    for k in ("centerlines", "radius", "basal"):
        assert np.array_equal(ta[k], tb[k])
    for name in ("sensors.csv", "input.csv", "meta.json"):
        assert (a / name).read_bytes() == (b / name).read_bytes()


def test_stereo_projections_match_views(tmp_path):
    meta = stereo_arm.generate(tmp_path, n_frames=60, seed=1, quick=True)
    pts = np.load(tmp_path / "truth3d.npz")["points"]
    assert pts.dtype == np.float32 and pts.shape == (60, 1000, 3)
    assert np.ptp(pts[..., 1]) > 10 and np.ptp(pts[..., 0]) > 10   # really out of plane
    for view in ("front", "side"):
        cl = np.load(tmp_path / view / "truth.npz")["centerlines"][:, 0]
        assert np.allclose(stereo_arm.project(pts, meta["views"][view]), cl, atol=1e-3)
        assert (tmp_path / view / "video.mp4").exists()
    assert meta["views"]["side"]["scale"] == pytest.approx(stereo_arm.SIDE_SCALE)
    z_f = np.ptp(np.load(tmp_path / "front/truth.npz")["centerlines"][..., 1], axis=-1)
    z_s = np.ptp(np.load(tmp_path / "side/truth.npz")["centerlines"][..., 1], axis=-1)
    assert np.allclose(z_s / z_f, stereo_arm.SIDE_SCALE, rtol=1e-4)
