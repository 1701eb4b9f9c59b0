"""An earlier release's code, to run it back to back with this checkout in one benchmark run.

This machine's speed changes from day to day, so a comparison that counts runs both releases in the
same run. ``release_src(ref)`` extracts ``src/`` of a git commit into a cache folder (once per
commit); ``sss_command(src)`` runs the ``sss`` command line of that code with the current
environment's packages.

    from release import PREVIOUS, release_src, sss_command
    argv, env = sss_command(release_src(PREVIOUS))
    subprocess.run(argv + ["skeletonize", video, "-o", out], env=env, check=True)
"""
from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

#: the release before this one (update when a release lands)
PREVIOUS = "a0ced1c309c30691ca9720abd5084cd017056a94"


def release_src(ref: str = PREVIOUS, cache: Path | None = None) -> Path:
    """The ``src/`` folder of commit ``ref``, extracted with ``git archive`` (reused when present)."""
    sha = subprocess.run(["git", "-C", str(REPO), "rev-parse", ref], check=True, capture_output=True,
                         text=True).stdout.strip()
    folder = (cache or Path(tempfile.gettempdir()) / "sss_releases") / sha[:12]
    if not (folder / "src" / "sss").is_dir():
        folder.mkdir(parents=True, exist_ok=True)
        archive = subprocess.run(["git", "-C", str(REPO), "archive", sha, "src"], check=True,
                                 capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(folder)], input=archive, check=True)
    return folder / "src"


def sss_command(src: Path | None = None) -> tuple[list[str], dict]:
    """(argv prefix, environment) that run ``sss`` from ``src`` (None: this checkout's installed code)."""
    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = os.pathsep.join([str(src)] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
    return [sys.executable, "-m", "sss.cli"], env
