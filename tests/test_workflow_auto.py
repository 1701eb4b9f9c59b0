"""`animals: auto` in the workflow, end to end on a copy of tests/data/config_tiny.yaml: the case is
skeletonized once by the checkpoint skeletonize_animals, and the jobs of each animal it counted (cut
skeleton, figures, review sheets, summary row) are planned after it; a count of one makes the case a
one-body case with its own figures."""
import shutil
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from conftest import snakemake

from sss.io.skeleton_file import counted_animals, has_animal_axis

ROOT = Path(__file__).resolve().parents[1]
TINY = ROOT / "tests" / "data" / "config_tiny.yaml"

pytestmark = [pytest.mark.slow,
              pytest.mark.skipif(shutil.which("snakemake") is None, reason="snakemake not installed")]


def auto_config(path) -> dict:
    """The tiny config's swimmers (three animals, the generator's truth) and real worm video (one; also
    with arena: find), all with animals: auto; few frames, small curves, PNG figures only."""
    tiny = yaml.safe_load(TINY.read_text())
    swimmers, worm = tiny["cases"]["swimmers"], tiny["cases"]["tierpsy_worm"]
    config = {"results": "results_auto", "figure_formats": ["png"], "table1_cases": [], "cases": {
        "swimmers": {**swimmers, "source": {**swimmers["source"], "n_frames": 12},
                     "skeletonize": {"animals": "auto", "n_points": 200}, "snapshots": 2,
                     "overlay": {"max_frames": 6}},
        "tierpsy_worm": {**worm, "skeletonize": {**worm["skeletonize"], "animals": "auto", "frames": [0, 20]},
                         "snapshots": 2, "overlay": {"max_frames": 6}},
        "worm_in_arena": {**worm, "skeletonize": {**worm["skeletonize"], "animals": "auto", "arena": "find",
                                                  "frames": [0, 10]}, "snapshots": 2, "overlay": {"max_frames": 6}}}}
    path.write_text(yaml.safe_dump(config))
    return config


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    work = tmp_path_factory.mktemp("auto")
    config = work / "config.yaml"
    auto_config(config)
    dry = snakemake(work, config, "-n")
    tick = time.perf_counter()
    out = snakemake(work, config, "-q")
    seconds = time.perf_counter() - tick
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    print(f"animals auto workflow: {seconds:.1f} s")
    return work, config, work / "results_auto", dry


def test_dry_run_plans_the_count_first(run):
    """Before anything runs, `snakemake -n` plans both skeletons as the checkpoint and no animal's job."""
    _, _, _, dry = run
    assert dry.returncode == 0, dry.stdout[-3000:] + dry.stderr[-3000:]
    out = dry.stdout + dry.stderr
    assert "checkpoint skeletonize_animals:" in out and "case=swimmers" in out
    assert "animal_skeleton" not in out and "generic_swimmers" not in out and "checkpoint jobs" in out


def test_each_counted_animal_gets_its_jobs(run):
    """swimmers: as many animals as the generator made, each with the jobs of a fixed number's animal;
    the case's correction (a drop naming animal 3) applied to that animal alone."""
    _, _, res, _ = run
    truth = yaml.safe_load((res / "swimmers" / "data" / "meta.json").read_text())["animals"]
    assert truth == 3
    whole = res / "swimmers" / "skeleton" / "skeleton.npz"
    assert counted_animals(whole) == truth
    with np.load(whole) as d:
        points, ok = d["points"], d["ok"]
    assert points.shape[:2] == (12, truth)
    for k in range(1, truth + 1):
        with np.load(res / "swimmers" / f"animal{k}" / "skeleton" / "skeleton.npz") as d:
            np.testing.assert_array_equal(d["points"], points[:, k - 1])
        assert (res / "swimmers" / f"animal{k}" / "skeleton" / "frames.csv").exists()
        assert (res / "swimmers" / f"animal{k}" / "review" / "index.md").exists()
        assert (res / "swimmers" / f"animal{k}" / "review" / "index.html").exists()  # the review page
        assert (res / "figures" / "generic_swimmers" / f"animal{k}.png").stat().st_size > 5000
    assert not (res / "swimmers" / f"animal{truth + 1}").exists()
    assert not (res / "figures" / "generic_swimmers.png").exists()   # figures per animal, not of the whole
    assert (res / "swimmers" / "overlay.mp4").stat().st_size > 1000
    assert not ok[5:7, 2].any()
    header = pd.read_csv(res / "swimmers" / "export" / "swimmers.csv", header=[0, 1, 2, 3], nrows=1).columns
    assert {c[1] for c in header[1:]} == {f"animal{k}" for k in range(1, truth + 1)}
    summary = pd.read_csv(res / "summary.csv").set_index("case")
    assert set(summary.index) == {"swimmers", "tierpsy_worm", "worm_in_arena", "worm_in_arena/animal1"} | \
        {f"swimmers/animal{k}" for k in range(1, truth + 1)}
    assert summary.loc["swimmers/animal2", "video"] == "synth:swimmers"


def test_a_count_of_one_is_a_one_body_case(run):
    """The worm counted as one: its own figures and review sheets, no animal cases."""
    _, _, res, _ = run
    npz = res / "tierpsy_worm" / "skeleton" / "skeleton.npz"
    assert counted_animals(npz) == 1
    assert not has_animal_axis(npz)                                   # the single body's format
    assert (res / "figures" / "generic_tierpsy_worm.png").stat().st_size > 5000
    assert (res / "tierpsy_worm" / "review" / "index.md").exists()
    assert (res / "tierpsy_worm" / "review" / "index.html").exists()  # the review page
    assert not list((res / "tierpsy_worm").glob("animal*"))


def test_second_run_does_nothing(run):
    work, config, _, _ = run
    again = snakemake(work, config, "-n")
    assert again.returncode == 0 and "Nothing to be done" in again.stdout + again.stderr


def test_one_animal_with_an_animal_axis_is_an_animal_case(run):
    """arena: find writes an animal axis also for one animal counted: that animal is then a case of its
    own (the one-body rules read the single body's format only)."""
    _, _, res, _ = run
    npz = res / "worm_in_arena" / "skeleton" / "skeleton.npz"
    assert counted_animals(npz) == 1 and has_animal_axis(npz)
    assert (res / "figures" / "generic_worm_in_arena" / "animal1.png").stat().st_size > 5000
    assert (res / "worm_in_arena" / "animal1" / "review" / "index.md").exists()
    assert (res / "worm_in_arena" / "animal1" / "review" / "index.html").exists()  # the review page
    assert not (res / "figures" / "generic_worm_in_arena.png").exists()
