"""Issue 10, items 10 (basal-track CSV), 11 and 17: hostile input to the track reader and the workflow
gets a one-line error (sss: error ... / `snakemake -n` stops naming the key), never a traceback."""
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import write_video

from sss.synth import shapes
from sss.cases.config import check_config, yaml_duplicate_keys

ROOT = Path(__file__).resolve().parents[1]
WORM = "data/tierpsy/test.avi"          # the vendored real video (next to the Snakefile)
needs_snakemake = pytest.mark.skipif(shutil.which("snakemake") is None, reason="snakemake not installed")


def dry_run(tmp_path, config_text):
    config = tmp_path / "config.yaml"
    config.write_text(config_text)
    run = subprocess.run(["snakemake", "-n", "--snakefile", str(ROOT / "Snakefile"), "--configfile", str(config),
                          "--directory", str(tmp_path)], capture_output=True, text=True, timeout=300)
    return run.returncode, run.stdout + run.stderr


# -- item 10: a basal-track CSV with a NaN, non-UTF-8 bytes, or frame 1e12 ------------------------

TRACKS = {
    "NaN": (b"frame,x,y\n0,60,50\n1,nan,50\n", "row 3: x = 'nan'"),
    "non-UTF-8 bytes": (b"frame,x,y\n0,60,50\n1,\xff\xfe,50\n", "is not UTF-8 text"),
    "frame 1e12": (b"frame,x,y\n0,60,50\n1e12,61,50\n", "frame 1000000000000 (entry 2) is not a frame number"),
}


@pytest.mark.parametrize("name", TRACKS)
def test_item10_bad_basal_track_is_one_line(name, tmp_path):
    rng = np.random.default_rng(0)
    video = write_video(tmp_path / "worm.mp4", [shapes.render(shapes.s_shape(0.1 * i), rng) for i in range(3)])
    content, expected = TRACKS[name]
    (tmp_path / "track.csv").write_bytes(content)
    run = subprocess.run([sys.executable, "-m", "sss.cli", "skeletonize", str(video), "-o", str(tmp_path / "out"),
                          "--basal-mode", "track", "--basal-track", str(tmp_path / "track.csv"), "--no-progress",
                          "--workers", "1"], capture_output=True, text=True, timeout=120)
    assert run.returncode == 2, run.stderr
    assert run.stderr.startswith("sss: error: basal track") and run.stderr.count("\n") == 1, run.stderr
    assert expected in run.stderr and "Traceback" not in run.stderr


# -- item 11: fig2b on a one-arm case and on a 3-frame brittle star ----------------------------------

FIG2B = """
results: res
cases:
  one_arm:
    source: {synth: hydra, quick: true, n_frames: 40}
    figures: [fig2b]
  tiny_star:
    source: {synth: brittle_star, quick: true, n_frames: 3}
    skeletonize: {arms: 5}
    figures: [fig2b]
"""


@needs_snakemake
def test_item11_fig2b_needs_arms_and_frames(tmp_path):
    code, out = dry_run(tmp_path, FIG2B)
    assert code != 0 and "Traceback" not in out
    assert "cases.one_arm.figures: fig2b compares arms" in out and "this case has 1" in out
    assert "cases.tiny_star.figures: fig2b correlates speeds over frames and needs at least 10; this case has 3" in out


# -- item 17: what `snakemake -n` used to miss -----------------------------------------------------

CONFIG_17 = {
    "two tips for one arm": ({"source": {"synth": "dead_trout", "quick": True},
                              "skeletonize": {"tips": [[10, 10], [20, 20]]}},
                             "cases.case.skeletonize: parameter tips=[(10, 10), (20, 20)]: must hold one point per arm (1)"),
    "frames beyond the video": ({"source": {"video": WORM}, "skeletonize": {"frames": [0, 100000]}},
                                "cases.case.skeletonize.frames = [0, 100000]: beyond the video's"),
    "frames beyond a generated video": ({"source": {"synth": "hydra", "quick": True, "n_frames": 30},
                                         "skeletonize": {"frames": [40, None]}},
                                        "frames = [40, None]: beyond the video's 30 frames"),
    "fig4 without source.input": ({"source": {"video": WORM}, "figures": ["fig4"]},
                                  "cases.case.figures: fig4 needs a memory: block (the short-term memory task) "
                                  "and source.input"),
}


@pytest.mark.parametrize("name", CONFIG_17)
def test_item17_check_config_catches(name):
    import yaml

    case, expected = CONFIG_17[name]
    config = {"cases": {"case": case}}
    from snakemake.utils import validate
    validate(config, str(ROOT / "config" / "schema.yaml"), set_default=True)
    config = yaml.safe_load(yaml.safe_dump(config))
    problems = check_config(config, [ROOT])
    assert len(problems) == 1 and expected in problems[0], problems


DUPLICATE = """
results: res
cases:
  worm:
    source: {video: data/tierpsy/test.avi}
  worm:
    source: {video: data/tierpsy/test.avi}
    skeletonize: {threshold: triangle}
"""


@needs_snakemake
def test_item17_duplicated_case_name_stops_the_dry_run(tmp_path):
    (tmp_path / "c.yaml").write_text(DUPLICATE)
    (problem,) = yaml_duplicate_keys(tmp_path / "c.yaml")
    assert "line 6: key 'worm' appears twice (first on line 4)" in problem
    code, out = dry_run(tmp_path, DUPLICATE)
    assert code != 0 and "key 'worm' appears twice" in out and "Traceback" not in out
