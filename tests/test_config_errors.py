"""A config error stops `snakemake -n` with a one-line message naming the key and the value."""
import shutil
import subprocess
from pathlib import Path

import pytest
import yaml

from sss.cases.config import check_config, schema_errors, skeleton_params

ROOT = Path(__file__).resolve().parents[1]
TINY = ROOT / "tests" / "data" / "config_tiny.yaml"
SCHEMA = ROOT / "config" / "schema.yaml"


def tiny():
    return yaml.safe_load(TINY.read_text())


def with_change(path, value):
    config = tiny()
    *head, last = path
    node = config
    for key in head:
        node = node.setdefault(key, {})
    node[last] = value
    return config


CASES = {
    "missing video": (("cases", "tierpsy_worm", "source", "video"), "data/nothere.avi",
                      ["cases.tierpsy_worm.source.video", "data/nothere.avi", "not found"]),
    "wrong type": (("cases", "hydra", "skeletonize", "alpha"), "abc",
                   ["cases.hydra.skeletonize.alpha", "'abc'", "number"]),
    "unknown key": (("cases", "hydra", "skeletonize", "tresh"), 3,
                    ["cases.hydra.skeletonize", "unknown key 'tresh'", "3"]),
    "start point outside the frame": (("cases", "tierpsy_worm", "skeletonize", "basal"), [500, 20],
                                      ["cases.tierpsy_worm.skeletonize.basal", "[500, 20]", "outside the frame",
                                       "128 x 96"]),
    "animals counted with two cameras": (("cases", "stereo_arm", "skeletonize", "animals"), "auto",
                                         ["cases.stereo_arm: source.synth: stereo_arm takes one body",
                                          "animals = auto", "counted when it runs"]),
    "several animals with two cameras": (("cases", "stereo_arm", "skeletonize", "animals"), 2,
                                         ["cases.stereo_arm: source.synth: stereo_arm takes one body",
                                          "animals = 2"]),
}


@pytest.mark.parametrize("name", CASES)
def test_library_checks_name_key_and_value(name):
    path, value, expected = CASES[name]
    config = with_change(path, value)
    problems = schema_errors(config, SCHEMA)
    if not problems:
        problems = check_config(config, [ROOT])
    assert len(problems) == 1
    for text in expected:
        assert text in problems[0]


def test_valid_tiny_config_has_no_problem():
    assert schema_errors(tiny(), SCHEMA) == []
    assert check_config(tiny(), [ROOT]) == []


def test_animals_auto_is_a_valid_case():
    """A case counts its animals when it runs (the workflow plans them after a checkpoint); what takes
    one body is refused for it as for a fixed number (above, two cameras)."""
    assert check_config(with_change(("cases", "tierpsy_worm", "skeletonize", "animals"), "auto"), [ROOT]) == []
    config = with_change(("cases", "soft_arm", "skeletonize", "animals"), "auto")
    assert check_config(config, [ROOT]) == [
        f"cases.soft_arm: {what} takes one body; this case has animals = auto (counted when it runs: give 1 for "
        "one body)" for what in ("temp_skeleton", "memory")]


def test_tips_count_and_track_mapping(tmp_path):
    config = with_change(("cases", "tierpsy_worm", "skeletonize", "tips"), [[10, 10], [20, 20]])
    (problem,) = check_config(config, [ROOT])
    assert "cases.tierpsy_worm.skeletonize" in problem and "tips" in problem
    # generator suggestions: basal_track is a file inside the case's data dir; basal_row -> fixed-row
    p = skeleton_params({"basal_mode": "track", "basal_track": "basal_track.csv"}, {}, tmp_path)
    assert p.basal_track == str(tmp_path / "basal_track.csv")
    p = skeleton_params({"basal_row": 12.0, "basal": [40.0, 12.0]}, {"smooth": 3})
    assert (p.basal_mode, p.basal, p.smooth) == ("fixed-row", (40.0, 12.0), 3)


@pytest.mark.skipif(shutil.which("snakemake") is None, reason="snakemake not installed")
@pytest.mark.parametrize("name", ["unknown key", "start point outside the frame"])
def test_dry_run_stops_with_the_message(name, tmp_path):
    path, value, expected = CASES[name]
    config = tmp_path / "config.yaml"
    config.write_text(yaml.safe_dump(with_change(path, value)))
    run = subprocess.run(["snakemake", "-n", "--snakefile", str(ROOT / "Snakefile"), "--configfile", str(config),
                          "--directory", str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert run.returncode != 0
    out = run.stdout + run.stderr
    assert "invalid config" in out
    for text in expected:
        assert text in out
