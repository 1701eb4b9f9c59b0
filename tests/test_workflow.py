"""The whole workflow end to end on tests/data/config_tiny.yaml (quick synthetic cases + the real
worm video): every output exists and holds sane values; a second run does nothing; changing one
case's parameter reruns only that case."""
import re
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from conftest import snakemake

ROOT = Path(__file__).resolve().parents[1]
TINY = ROOT / "tests" / "data" / "config_tiny.yaml"

pytestmark = [pytest.mark.slow,
              pytest.mark.skipif(shutil.which("snakemake") is None, reason="snakemake not installed")]


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    work = tmp_path_factory.mktemp("tiny")
    out = snakemake(work, TINY, "-q")
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    return work, work / yaml.safe_load(TINY.read_text())["results"]


def test_every_figure_and_overlay(run):
    _, res = run
    config = yaml.safe_load(TINY.read_text())
    names = {"fig4": ["fig4a", "fig4b"]}
    for case, entry in config["cases"].items():
        assert (res / case / "overlay.mp4").stat().st_size > 1000
        for one in [f"{case}/animal{k}" for k in (1, 2, 3)] if case == "swimmers" else [case]:
            for fig in entry["figures"]:
                for name in names.get(fig, [fig]):
                    for ext in ("pdf", "png"):
                        assert (res / "figures" / f"{name}_{one}.{ext}").stat().st_size > 5000, (name, one)


def test_several_animals_each_a_case_of_its_own(run):
    """swimmers (3 animals): one skeleton with an animal axis and one DLC export for all; per animal a
    single-body skeleton cut from it, its frames.csv, review sheets and a summary row; the case's
    correction (a drop naming animal 3) applied to that animal alone."""
    _, res = run
    with np.load(res / "swimmers" / "skeleton" / "skeleton.npz") as d:
        points, ok = d["points"], d["ok"]
    assert points.shape[:3] == (40, 3, 1)
    whole = pd.read_csv(res / "swimmers" / "skeleton" / "frames.csv")
    for k in (1, 2, 3):
        with np.load(res / "swimmers" / f"animal{k}" / "skeleton" / "skeleton.npz") as d:
            np.testing.assert_array_equal(d["points"], points[:, k - 1])
            np.testing.assert_array_equal(d["ok"], ok[:, k - 1])
        rows = pd.read_csv(res / "swimmers" / f"animal{k}" / "skeleton" / "frames.csv")
        assert rows["status"].tolist() == whole[whole["animal"] == k]["status"].tolist()
        assert (res / "swimmers" / f"animal{k}" / "review" / "index.md").exists()
        assert (res / "swimmers" / f"animal{k}" / "review" / "index.html").exists()  # the review page
    assert not ok[5:7, 2].any() and ok[:5, 2].all() and ok[7:, 2].all()   # never touches; 5-6 dropped
    header = pd.read_csv(res / "swimmers" / "export" / "swimmers.csv", header=[0, 1, 2, 3], nrows=1).columns
    assert {c[1] for c in header[1:]} == {"animal1", "animal2", "animal3"}
    summary = pd.read_csv(res / "summary.csv").set_index("case")
    assert {"swimmers", "swimmers/animal1", "swimmers/animal3"} <= set(summary.index)
    assert summary.loc["swimmers/animal3", "fraction_ok"] == 38 / 40


def test_skeletons_are_sane(run):
    _, res = run
    for case in ("dead_trout", "hydra", "brittle_star", "soft_arm", "tierpsy_worm"):
        with np.load(res / case / "skeleton" / "skeleton.npz") as d:
            assert d["ok"].mean() > 0.8, case
            assert np.isfinite(d["points"][d["ok"]]).all()
    with np.load(res / "brittle_star" / "skeleton" / "skeleton.npz") as d:
        assert d["points"].shape[1] == 5
    with np.load(res / "soft_arm" / "skeleton" / "skeleton.npz") as d:
        assert d["points"].shape[2] == 50                      # the downsampled browse skeleton
    assert not (res / "soft_arm" / "skeleton" / "skeleton_full.npz").exists()   # temp() removed


def test_analysis_tables(run):
    _, res = run
    cap = pd.read_csv(res / "soft_arm" / "analysis" / "capacity.csv", dtype={"n_select": str})
    assert set(cap["n_select"]) == {"1", "5", "20", "sensors"}
    assert cap["capacity"].between(0, 5).all()                 # delays 0..4: at most 5 bits
    memory = pd.read_csv(res / "soft_arm" / "analysis" / "memory.csv")
    assert memory["mi_bits"].between(0, 1).all()
    with np.load(res / "soft_arm" / "analysis" / "features.npz") as d:
        assert d["states"].shape == (50, 2 * (210 - 10))        # 50 steps, k = 10 tangent vectors
    corr = pd.read_csv(res / "brittle_star" / "movement" / "arm_speed_correlation.csv", index_col=0)
    assert np.allclose(np.diag(corr), 1)
    err = pd.read_csv(res / "stereo_arm" / "stereo" / "error.csv")
    assert err["ok"].mean() > 0.8 and err["mean_error_px"].mean() < 3
    t1 = pd.read_csv(res / "figures" / "table1.csv")
    ours = t1[t1["method"].str.startswith("Soft")]
    assert (ours["mean_error_px"] < 1).all()
    claims = (res / "claims.md").read_text()
    assert claims.count("\n| ") >= 6 and "brittle star" in claims


def test_second_run_does_nothing_and_one_case_reruns_alone(run, tmp_path):
    work, _ = run
    again = snakemake(work, TINY, "-n")
    assert again.returncode == 0 and "Nothing to be done" in again.stdout + again.stderr
    config = yaml.safe_load(TINY.read_text())
    config["cases"]["hydra"]["skeletonize"] = {"smooth": 6}
    changed = tmp_path / "changed.yaml"
    changed.write_text(yaml.safe_dump(config))
    dry = snakemake(work, changed, "-n")
    cases = set(re.findall(r"case=(\w+)", dry.stdout))
    assert cases == {"hydra"}, dry.stdout[-2000:]


def test_open_points_and_downsample_round_trip(tmp_path):
    """The memory-mapped reader sees the same array; downsampling keeps both ends and even spacing."""
    from sss.io.skeleton_file import (
        downsample_skeleton,
        load_skeleton,
        open_points,
        save_skeleton,
    )

    t = np.linspace(0, 1, 101)
    points = np.stack([np.stack([t * 100 + f, np.sin(t) * 10], axis=-1)[None] for f in range(7)]).astype(np.float32)
    path = tmp_path / "skeleton.npz"
    np.savez(path, points=points, basal=points[:, 0, 0], tips=points[:, :, -1], ok=np.ones((7, 1), bool),
             frame=np.arange(7), fps=np.float64(30), params=np.array('{"n_points": 101}'))
    reader = open_points(path)
    assert reader.shape == points.shape and len(reader) == 7
    np.testing.assert_array_equal(reader[2:5], points[2:5])
    np.testing.assert_array_equal(reader[[0, 1, 4, 6], 0], points[[0, 1, 4, 6], 0])
    np.testing.assert_array_equal(reader[np.arange(1, 7, 2), 0, ::10], points[1:7:2, 0, ::10])
    np.testing.assert_array_equal(reader[3], points[3])
    downsample_skeleton(path, tmp_path / "small.npz", 11, chunk=3)
    small = load_skeleton(tmp_path / "small.npz")
    assert small["points"].shape == (7, 1, 11, 2)
    np.testing.assert_array_equal(small["points"], points[:, :, ::10])
    assert small["params"]["n_points"] == 11 and small["params"]["downsampled_from"] == 101
    save_skeleton(tmp_path / "again.npz", **{k: small[k] for k in ("points", "basal", "tips", "ok", "frame", "fps")},
                  params=small["params"])
    assert np.array_equal(open_points(tmp_path / "again.npz"), small["points"])   # compressed: loaded
