"""Exports (sss.io.export) read back with each format's documented layout, and basal tracks in
(sss.io.tracks) from DeepLabCut and SLEAP files: the values are the skeleton's own points, flagged
frames NaN with confidence 0, and a DeepLabCut head track drives the dead trout."""
import json
import subprocess
import sys

import h5py
import numpy as np
import pandas as pd
import pytest
from conftest import write_video

from sss.errors import InputError
from sss.io.export import export
from sss.io.skeleton_file import load_skeleton, save_skeleton
from sss.io.tracks import read_track
from sss.params import SkeletonParams
from sss.run import skeletonize_video
from sss.synth import shapes
from sss.cases.config import skeleton_params

K = 7  # keypoints per curve in the exports
FLAGGED = (3, 1)  # (row, arm) planted as flagged in the multi-arm skeleton


def _skeleton(tmp, arms, n_frames, start):
    """skeleton.npz of `sss skeletonize` on a small moving tube (arms=1) or star, frames start.."""
    rng = np.random.default_rng(0)
    shape = (lambda p: shapes.star(p, arms=arms)) if arms > 1 else shapes.s_shape
    video = write_video(tmp / "video.mp4", [shapes.render(shape(0.05 * i), rng) for i in range(n_frames)])
    return skeletonize_video(video, tmp / "out", SkeletonParams(arms=arms, n_points=50, frames=(start, n_frames)),
                             progress=False, preview=False)


@pytest.fixture(scope="module")
def star(tmp_path_factory):
    """A 3-arm skeleton of frames 2..11 with arm 2 of its 4th frame planted as flagged."""
    tmp = tmp_path_factory.mktemp("star")
    npz = _skeleton(tmp, 3, 12, 2)
    d = load_skeleton(npz)
    assert d["ok"].all()  # the planted flag is the only one
    d["ok"][FLAGGED] = False
    save_skeleton(npz, d["points"], d["basal"], d["tips"], d["ok"], d["frame"], d["fps"], d["params"])
    return npz, load_skeleton(npz)


@pytest.fixture(scope="module")
def worm(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("worm")
    npz = _skeleton(tmp, 1, 6, 0)
    return npz, load_skeleton(npz)


def expected(d, k=K):
    """[frames, arms, k, 2]: every (N-1)/(k-1)-th point, NaN where not ok."""
    idx = np.round(np.linspace(0, d["points"].shape[2] - 1, k)).astype(int)
    return np.where(d["ok"][:, :, None, None], d["points"][:, :, idx], np.nan)


def test_dlc_multi_arm_roundtrip(star, tmp_path):
    npz, d = star
    csv_path, h5_path = export(npz, "dlc", tmp_path / "star", points=K)
    assert [line.split(",")[0] for line in csv_path.read_text().splitlines()[:4]] == \
        ["scorer", "individuals", "bodyparts", "coords"]
    for table in (pd.read_csv(csv_path, header=[0, 1, 2, 3], index_col=0),
                  pd.read_hdf(h5_path, key="df_with_missing")):
        assert list(table.index) == list(d["frame"])
        want = expected(d)
        for a in range(3):
            for p in range(K):
                cols = table["sss"][f"arm{a + 1}"][f"p{p:03d}"]
                np.testing.assert_allclose(cols[["x", "y"]].to_numpy(), want[:, a, p], rtol=1e-6)
                np.testing.assert_array_equal(cols["likelihood"].to_numpy(), d["ok"][:, a].astype(float))
        assert np.isnan(table["sss"]["arm2"]["p000"]["x"].iloc[FLAGGED[0]])


def test_dlc_one_arm_has_no_individuals(worm, tmp_path):
    npz, d = worm
    csv_path, _ = export(npz, "dlc", tmp_path / "worm.csv")          # all 50 points
    table = pd.read_csv(csv_path, header=[0, 1, 2], index_col=0)
    assert table.columns.names == ["scorer", "bodyparts", "coords"]
    np.testing.assert_allclose(table["sss"]["p049"][["x", "y"]].to_numpy(), d["points"][:, 0, -1], rtol=1e-6)
    np.testing.assert_allclose(table["sss"]["p000"][["x", "y"]].to_numpy(), d["basal"], atol=1e-3)


def test_sleap_roundtrip(star, tmp_path):
    npz, d = star
    (path,) = export(npz, "sleap", tmp_path / "star", points=K)
    assert path.name == "star.analysis.h5"
    with h5py.File(path, "r") as f:
        tracks = f["tracks"][()].T                     # SLEAP's documented reading: [frames, nodes, 2, tracks]
        scores = f["point_scores"][()].T              # [frames, nodes, tracks]
        occupancy = f["track_occupancy"][()]          # [frames, tracks]
        names = [n.decode() for n in f["node_names"][()]], [n.decode() for n in f["track_names"][()]]
    assert names == ([f"p{p:03d}" for p in range(K)], ["arm1", "arm2", "arm3"])
    assert tracks.shape == (12, K, 2, 3)                # row = video frame: frames 0, 1 are empty
    assert np.isnan(tracks[:2]).all() and (occupancy[:2] == 0).all()
    np.testing.assert_allclose(tracks[2:].transpose(0, 3, 1, 2), expected(d), rtol=1e-6)
    np.testing.assert_array_equal(occupancy[2:], d["ok"])
    np.testing.assert_array_equal(scores[2:], np.repeat(d["ok"][:, None, :], K, 1))


def test_nwb_roundtrip(star, tmp_path):
    from pynwb import NWBHDF5IO

    npz, d = star
    (path,) = export(npz, "nwb", tmp_path / "star", points=K)
    with NWBHDF5IO(str(path), "r") as io:
        pose = io.read().processing["behavior"]["PoseEstimation"]
        series = pose.pose_estimation_series
        assert len(series) == 3 * K and list(pose.skeleton.nodes[:2]) == ["arm1_p000", "arm1_p001"]
        want = expected(d)
        for a in range(3):
            for p in range(K):
                s = series[f"arm{a + 1}_p{p:03d}"]
                np.testing.assert_allclose(s.data[:], want[:, a, p], rtol=1e-6)
                np.testing.assert_array_equal(s.confidence[:], d["ok"][:, a])
        s = series["arm1_p000"]
        assert (s.rate, s.starting_time) == (pytest.approx(float(d["fps"])), pytest.approx(2 / float(d["fps"])))


def test_movement_netcdf_roundtrip(star, tmp_path):
    import xarray as xr

    npz, d = star
    (path,) = export(npz, "movement", tmp_path / "star.nc", points=K)
    with xr.open_dataset(path) as ds:
        assert ds.position.dims == ("time", "space", "keypoints", "individuals")
        assert ds.confidence.dims == ("time", "keypoints", "individuals")
        assert ds.attrs["ds_type"] == "poses" and ds.attrs["fps"] == pytest.approx(float(d["fps"]))
        assert list(ds.individuals.values) == ["arm1", "arm2", "arm3"] and list(ds.space.values) == ["x", "y"]
        np.testing.assert_allclose(ds.time.values, d["frame"] / d["fps"])
        np.testing.assert_allclose(ds.position.values.transpose(0, 3, 2, 1), expected(d), rtol=1e-6)
        np.testing.assert_array_equal(ds.confidence.values, np.repeat(d["ok"][:, None, :], K, 1))


def test_cli_export_and_bad_points(star, tmp_path):
    npz, _ = star
    run = lambda *a: subprocess.run([sys.executable, "-m", "sss.cli", "export", str(npz), *a],  # noqa: E731
                                    capture_output=True, text=True)
    ok = run("--to", "movement", "-o", str(tmp_path / "x"), "--points", "4")
    assert ok.returncode == 0 and (tmp_path / "x.nc").exists(), ok.stderr
    bad = run("--to", "dlc", "-o", str(tmp_path / "y"), "--points", "5000")
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "--points 5000" in bad.stderr


# -- tracks in --------------------------------------------------------------------------------

def test_sleap_and_dlc_h5_tracks_read_back_a_keypoint(star, tmp_path):
    npz, d = star
    (sleap,) = export(npz, "sleap", tmp_path / "s", points=K)
    _, dlc_h5 = export(npz, "dlc", tmp_path / "d", points=K)
    for path in (sleap, dlc_h5):
        track = read_track(path, "arm3/p006")
        frames = d["frame"]
        assert min(track) == frames[0] and max(track) == frames[-1]
        np.testing.assert_allclose([track[int(f)] for f in frames], d["points"][:, 2, -1], rtol=1e-6)
        # arm 2's flagged frame (confidence 0) is missing, so interpolated between its neighbours
        track = read_track(path, "arm2/p000")
        row = FLAGGED[0]
        np.testing.assert_allclose(track[int(frames[row])], d["points"][[row - 1, row + 1], 1, 0].mean(0), rtol=1e-5)
        with pytest.raises(InputError, match="names several keypoints"):
            read_track(path, "p000")
        with pytest.raises(InputError, match="'snout' is not in the file"):
            read_track(path, "snout")


def _dlc_head_track(src, dst, low_confidence_rows):
    """A DeepLabCut analysis CSV (bodyparts head and tail) from the trout's frame,x,y head track;
    the given rows get a wrong head position with likelihood 0.1."""
    plain = pd.read_csv(src)
    n = len(plain)
    columns = pd.MultiIndex.from_product([["DLC_resnet50_troutJan1shuffle1_1000"], ["head", "tail"],
                                          ["x", "y", "likelihood"]], names=["scorer", "bodyparts", "coords"])
    table = pd.DataFrame(np.zeros((n, 6)), index=plain["frame"].to_numpy(), columns=columns)
    scorer = columns[0][0]
    table[(scorer, "head", "x")], table[(scorer, "head", "y")] = plain["x"].to_numpy(), plain["y"].to_numpy()
    table[(scorer, "head", "likelihood")] = 0.99
    table.loc[low_confidence_rows, [(scorer, "head", "x"), (scorer, "head", "y")]] = 1.0   # the corner
    table.loc[low_confidence_rows, (scorer, "head", "likelihood")] = 0.1
    table[(scorer, "tail", "x")], table[(scorer, "tail", "likelihood")] = 300.0, 0.9
    table.to_csv(dst)
    return dst


def test_dlc_head_track_drives_the_trout(tmp_path):
    data = tmp_path / "trout"
    subprocess.run([sys.executable, "-m", "sss.cli", "synth", "dead_trout", "--quick", "--frames", "16",
                    "-o", str(data)], check=True, capture_output=True)
    dlc = _dlc_head_track(data / "basal_track.csv", tmp_path / "headDLC_resnet50.csv", [5, 6, 7])
    suggested = json.loads((data / "meta.json").read_text())["skeletonize"]
    params = skeleton_params(suggested, {"basal_track": str(dlc), "track_point": "head"}, data)
    assert params.basal_mode == "track"
    d = load_skeleton(skeletonize_video(data / "video.mp4", tmp_path / "dlc", params, progress=False,
                                        preview=False))
    plain = load_skeleton(skeletonize_video(data / "video.mp4", tmp_path / "plain",
                                            skeleton_params(suggested, {}, data), progress=False, preview=False))
    with np.load(data / "truth.npz") as truth:
        true_head = truth["basal"][d["frame"]]
    np.testing.assert_array_equal(d["ok"], plain["ok"])   # the head track is as good as the annotated CSV
    assert d["ok"].mean() > 0.8
    error = np.hypot(*(d["basal"] - true_head).T)
    assert error.max() < 3.0, error                  # the corner entries (likelihood 0.1) were not used
    with pytest.raises(InputError, match="track_point 'snout' is not in the file; the file has head, tail"):
        read_track(dlc, "snout")
    with pytest.raises(InputError, match="confidence >= 0.999"):
        read_track(dlc, "head", min_confidence=0.999)
