"""The tutorial (docs/tutorial.md) as a new user follows it: every ```bash block after the install, in
order, in a fresh folder laid out like a checkout beside ../shared/realdata. Its first block is the
install, which is the README's own (CI runs it); the rest must run as written and leave what the
page says they leave."""
from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TUTORIAL = ROOT / "docs" / "tutorial.md"
SHARED = ROOT.parent / "shared"
SHARED = SHARED if (SHARED / "realdata").is_dir() else Path("/work/shared")


def bash_blocks(text: str) -> list[str]:
    return re.findall(r"^```bash\n(.*?)^```", text, re.M | re.S)


def test_the_tutorial_starts_with_the_readmes_install():
    install = bash_blocks(TUTORIAL.read_text())[0].strip()
    readme = (ROOT / "README.md").read_text()
    assert install.endswith("pip install -r environment.txt") and f"\n{install} && " in readme


def test_the_readmes_example_is_the_tutorials():
    """Each sss command of the README's example is a command of the tutorial, which the test below runs."""
    readme = (ROOT / "README.md").read_text()
    example = readme[readme.index("## An example"):readme.index("## Where the results land")]
    commands = [line.split("#")[0].strip() for block in bash_blocks(example) for line in block.splitlines()]
    tutorial = {line.strip() for block in bash_blocks(TUTORIAL.read_text()) for line in block.splitlines()}
    assert commands and all(c in tutorial for c in commands if c), [c for c in commands if c not in tutorial]


@pytest.mark.slow
@pytest.mark.skipif(not (SHARED / "realdata" / "zebrafish_larva").is_dir(),
                    reason="the shared recordings (../shared/realdata/zebrafish_larva) are not beside the checkout")
def test_the_tutorial_runs_as_written(tmp_path):
    """About 40 s: the larva skeletonized, reviewed, exported, then its case through the workflow."""
    repo = tmp_path / "repo"
    repo.mkdir()
    (tmp_path / "shared").symlink_to(SHARED)
    for name in ("Snakefile", "workflow", "config", "profiles", "data"):
        (repo / name).symlink_to(ROOT / name)
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src") + os.pathsep + os.environ.get("PYTHONPATH", ""))
    for block in bash_blocks(TUTORIAL.read_text())[1:]:
        done = subprocess.run(["bash", "-euo", "pipefail", "-c", block], cwd=repo, env=env,
                              capture_output=True, text=True, timeout=600)
        assert done.returncode == 0, f"the tutorial's block\n{block}\nfailed:\n{done.stdout[-3000:]}{done.stderr[-3000:]}"
    out = repo / "out" / "larva"
    for name in ("skeleton.npz", "frames.csv", "preview.png", "floor.png", "review/index.md", "review/index.html",
                 "review/corrections.yaml", "larva.nc", "larva.csv", "larva.h5"):
        assert (out / name).is_file(), f"the tutorial says it writes out/larva/{name}"
    for name in ("figures/generic_larva.png", "larva/overlay.mp4", "larva/export/larva.nc", "summary.csv",
                 "larva/review/index.md"):
        assert (repo / "results" / name).is_file(), f"the tutorial says the workflow writes results/{name}"
    text = TUTORIAL.read_text()
    frames = (out / "frames.csv").read_text()
    for reason in re.findall(r"\(`(\w+)`\)", text[text.index("## 3."):text.index("## 4.")]):
        assert reason in frames, f"the tutorial names {reason} as a flag of this recording; frames.csv has none"
