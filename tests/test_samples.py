"""Many videos: a sample sheet (config `samples:`) or a `videos:` glob becomes ordinary cases; a bad
sheet stops `snakemake -n` naming the row and the column; results/summary.csv has one row per video."""
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from conftest import snakemake, write_video

from sss.synth import shapes
from sss.cases.samples import merge_sheet_cases, sheet_cases

ROOT = Path(__file__).resolve().parents[1]
SCHEMAS = ROOT / "workflow" / "schemas"
needs_snakemake = pytest.mark.skipif(shutil.which("snakemake") is None, reason="snakemake not installed")


BLANK = (8, 9)  # frames of worm_a with no body (flagged empty_mask)


def videos(folder, n_frames=20):
    """Three short videos: two moving tubes (worm_a blank on frames BLANK) and a three-armed star."""
    folder.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(0)
    out = {}
    for name, shape in (("worm_a", shapes.s_shape), ("worm_b", lambda p: shapes.s_shape(p + 1.0)),
                        ("star", lambda p: shapes.star(p, arms=3))):
        frames = [shapes.render(shape(0.05 * i), rng) for i in range(n_frames)]
        for i in [i for i in BLANK if i < n_frames] if name == "worm_a" else ():
            frames[i] = np.full_like(frames[i], np.median(frames[i]))
        out[name] = write_video(folder / f"{name}.mp4", frames)
    return out


def sheet(path, rows, header=("name", "video", "arms", "frames", "export")):
    path.write_text("# a comment line\n" + "\n".join("\t".join(map(str, r)) for r in [header, *rows]) + "\n")
    return path


def config_file(tmp, **top):
    path = tmp / "config.yaml"
    path.write_text(yaml.safe_dump({"results": "res", "cases": {}, **top}))
    return path


@pytest.fixture(scope="module")
def batch(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("batch")
    v = videos(tmp / "raw")
    samples = sheet(tmp / "samples.tsv", [
        ("worm_a", v["worm_a"], "", "", ""),
        ("worm_b", v["worm_b"], "", "[0, 12]", "[sleap, movement]"),
        ("star", v["star"], 3, "", ""),
    ])
    config = config_file(tmp, samples=str(samples),
                         defaults={"figures": [], "export": ["dlc"], "export_points": 5,
                                   "skeletonize": {"n_points": 40}})
    run = snakemake(tmp, config, "-q")
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    return tmp / "res"


@needs_snakemake
def test_three_video_sheet_end_to_end(batch):
    res = batch
    summary = pd.read_csv(res / "summary.csv").set_index("case")
    assert sorted(summary.index) == ["star", "worm_a", "worm_b"]
    assert summary.loc[["worm_a", "worm_b", "star"], "frames"].tolist() == [20, 12, 20]   # frames: [0, 12]
    assert summary.loc[["worm_a", "worm_b", "star"], "arms"].tolist() == [1, 1, 3]        # arms: 3
    for case in summary.index:
        with np.load(res / case / "skeleton" / "skeleton.npz") as d:
            assert summary.loc[case, "fraction_ok"] == pytest.approx(d["ok"].mean())
            assert d["points"].shape[2] == 40                                             # defaults
        frames = pd.read_csv(res / case / "skeleton" / "frames.csv")
        flagged = frames["reason"].dropna().astype(str).str.split(";").explode()
        for reason, n in flagged.value_counts().items():
            assert summary.loc[case, f"flag_{reason.split(' (')[0]}"] >= n
        assert (res / "logs" / "skeletonize" / f"{case}.log").exists()                   # one job per video
        assert (res / case / "overlay.mp4").exists()
    assert summary.loc["worm_a", "flag_empty_mask"] == len(BLANK)
    assert summary.loc[["worm_b", "star"], "flag_empty_mask"].tolist() == [0, 0]
    assert summary["fraction_ok"].min() > 0.8
    assert (res / "figures" / "summary.png").stat().st_size > 5000
    # exports: defaults for worm_a and star, the row's own list for worm_b
    table = pd.read_csv(res / "star" / "export" / "star.csv", header=[0, 1, 2, 3], index_col=0)
    assert sorted(set(table.columns.get_level_values(1))) == ["arm1", "arm2", "arm3"]
    assert sorted(set(table.columns.get_level_values(2))) == [f"p00{k}" for k in range(5)]
    assert sorted(p.name for p in (res / "worm_a" / "export").iterdir()) == ["worm_a.csv", "worm_a.h5"]
    assert sorted(p.name for p in (res / "worm_b" / "export").iterdir()) == ["worm_b.analysis.h5", "worm_b.nc"]


def test_videos_glob_names_cases_after_files(tmp_path):
    videos(tmp_path / "raw", n_frames=3)
    config = {"cases": {}, "videos": "raw/*.mp4", "defaults": {"skeletonize": {"threshold": "triangle"}}}
    assert merge_sheet_cases(config, [tmp_path], SCHEMAS) == []
    assert sorted(config["cases"]) == ["star", "worm_a", "worm_b"]
    assert config["cases"]["star"]["source"]["video"] == str(tmp_path / "raw" / "star.mp4")
    assert config["cases"]["star"]["skeletonize"] == {"threshold": "triangle"}
    assert "matches no file" in merge_sheet_cases({"cases": {}, "videos": "raw/*.avi"}, [tmp_path], SCHEMAS)[0]


BAD_SHEETS = {
    "missing column": ([("worm_a", "otsu")], ("name", "threshold"),
                       ["samples.tsv: no column 'video'", "name, threshold"]),
    "missing file": ([("worm_a", "raw/worm_a.mp4"), ("worm_x", "raw/nothere.mp4")], ("name", "video"),
                     ["row 2 (line 4), column video = 'raw/nothere.mp4': file not found"]),
    "duplicated name": ([("worm_a", "raw/worm_a.mp4"), ("worm_a", "raw/worm_b.mp4")], ("name", "video"),
                        ["row 2 (line 4), name 'worm_a': name 'worm_a' is used twice"]),
    "bad value": ([("worm_a", "raw/worm_a.mp4", "many")], ("name", "video", "arms"),
                  ["row 1 (line 3), name 'worm_a', column arms = 'many'", "integer"]),
    "basal_x alone": ([("worm_a", "raw/worm_a.mp4", "12")], ("name", "video", "basal_x"),
                      ["row 1 (line 3), column basal_x", "basal_y"]),
}


@pytest.mark.parametrize("name", BAD_SHEETS)
def test_bad_sheet_names_row_and_column(name, tmp_path):
    videos(tmp_path / "raw", n_frames=3)
    rows, header, expected = BAD_SHEETS[name]
    samples = sheet(tmp_path / "samples.tsv", rows, header)
    cases, problems = sheet_cases({"samples": str(samples)}, [tmp_path], SCHEMAS)
    assert len(problems) == 1, problems
    for text in expected:
        assert text in problems[0], problems[0]


def test_sheet_name_also_in_cases(tmp_path):
    videos(tmp_path / "raw", n_frames=3)
    samples = sheet(tmp_path / "samples.tsv", [("worm_a", "raw/worm_a.mp4")], ("name", "video"))
    config = {"samples": str(samples), "cases": {"worm_a": {"source": {"video": "raw/worm_b.mp4"}}}}
    (problem,) = merge_sheet_cases(config, [tmp_path], SCHEMAS)
    assert "'worm_a' is both in cases:" in problem


@needs_snakemake
def test_dry_run_stops_on_a_bad_row(tmp_path):
    videos(tmp_path / "raw", n_frames=3)
    samples = sheet(tmp_path / "samples.tsv", [("worm_a", "raw/worm_a.mp4", "2"), ("worm_b", "raw/worm_b.mp4", "0")],
                    ("name", "video", "arms"))
    run = snakemake(tmp_path, config_file(tmp_path, samples=str(samples)), "-n")
    assert run.returncode != 0
    out = run.stdout + run.stderr
    assert "row 2 (line 4), name 'worm_b', column arms = 0" in out and "Traceback" not in out
