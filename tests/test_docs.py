"""The guide (docs/, mkdocs.yml): it builds with ``mkdocs build --strict`` (no broken link or anchor),
its reference pages are what docs/gen_reference.py writes from the code (a new option, config key or
flag fails here until the page is regenerated), and the README's quick start is what CI runs."""
from __future__ import annotations

import dataclasses
import importlib.util
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]


def _gen():
    spec = importlib.util.spec_from_file_location("gen_reference", ROOT / "docs" / "gen_reference.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.skipif(shutil.which("mkdocs") is None and importlib.util.find_spec("mkdocs") is None,
                    reason="mkdocs is not installed (pip install -r environment.txt installs mkdocs and mkdocs-material)")
def test_the_guide_builds_strict(tmp_path):
    env = dict(os.environ, NO_MKDOCS_2_WARNING="1")
    done = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-q", "-f", str(ROOT / "mkdocs.yml"),
                           "-d", str(tmp_path / "site")], capture_output=True, text=True, env=env, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    assert (tmp_path / "site" / "tutorial" / "index.html").is_file()
    assert (tmp_path / "site" / "reference" / "cli" / "index.html").is_file()


def test_the_reference_is_what_the_code_says(tmp_path):
    """docs/reference/*.md are docs/gen_reference.py's output: run `python docs/gen_reference.py`."""
    gen = _gen()
    written = gen.write(tmp_path)
    stale = [p.name for p in written if p.read_text() != (ROOT / "docs" / "reference" / p.name).read_text()]
    assert not stale, f"stale reference pages {stale}: run `python docs/gen_reference.py`"


def test_every_option_is_in_the_reference():
    """Every option of every sss command, read off the parser, has its row on the command-line page."""
    import argparse

    from sss.cli import _parser

    page = (ROOT / "docs" / "reference" / "cli.md").read_text()
    sub = next(a for a in _parser()._actions if isinstance(a, argparse._SubParsersAction))
    for name, command in sub.choices.items():
        section = page[page.index(f"## sss {name}\n"):]
        section = section[:section.find("\n## ", 1) if "\n## " in section[1:] else None]
        for action in command._actions:
            for option in action.option_strings:
                if option not in ("-h", "--help"):
                    assert f"`{option}`" in section, f"sss {name} {option} is missing from docs/reference/cli.md"


def _keys(spec: dict, schema: dict, seen=()) -> set[str]:
    """Every property name under a schema node, following each $ref (a JSON pointer into the schema)."""
    out = set()
    if "$ref" in spec:
        if spec["$ref"] in seen:
            return set()
        target = schema
        for part in spec["$ref"].lstrip("#/").split("/"):
            target = target[part]
        return _keys(target, schema, seen + (spec["$ref"],))
    for key, sub in spec.get("properties", {}).items():
        out.add(key)
        out |= _keys(sub, schema, seen)
    for alternative in spec.get("anyOf", []) + spec.get("oneOf", []):
        out |= _keys(alternative, schema, seen)
    if isinstance(spec.get("additionalProperties"), dict):
        out |= _keys(spec["additionalProperties"], schema, seen)
    return out


def test_every_config_key_is_in_the_reference():
    schema = yaml.safe_load((ROOT / "config" / "schema.yaml").read_text())
    page = (ROOT / "docs" / "reference" / "config.md").read_text()
    missing = sorted(k for k in _keys(schema, schema) if f"| `{k}` |" not in page)
    assert not missing, f"config keys missing from docs/reference/config.md: {missing}"


def test_every_setting_is_a_config_key():
    """Each SkeletonParams setting (not the run's own bookkeeping) is a key of the skeletonize: block."""
    from sss.params import SkeletonParams

    schema = yaml.safe_load((ROOT / "config" / "schema.yaml").read_text())
    keys = set(schema["$defs"]["skeletonize"]["properties"])
    internal = set(re.findall(r"^    (\w+) : not a setting", SkeletonParams.__doc__, re.M))
    settings = {f.name for f in dataclasses.fields(SkeletonParams)} - internal
    assert internal, "SkeletonParams' docstring no longer marks its bookkeeping fields 'not a setting'"
    assert settings - keys == set(), f"settings the workflow's schema does not accept: {sorted(settings - keys)}"


def test_flags_page_is_the_reasons_table():
    """The flags page's table is sss.track.flags.REASONS, rendered: a new flag is added there."""
    from sss.track.flags import REASONS, reasons_table

    page = (ROOT / "docs" / "reference" / "flags.md").read_text()
    start = page.index("| reason | meaning |")
    assert page[start:page.index("\n\n", start) if "\n\n" in page[start:] else None].rstrip() == reasons_table()
    assert all(f"`{reason}`" in page for reason in REASONS)


def test_readme_is_short_and_ci_runs_its_test_command():
    readme = (ROOT / "README.md").read_text()
    assert len(readme.splitlines()) < 150, "the README is one or two screens: move the rest into the guide"
    commands = re.findall(r"^(python3 -m venv .*)$", readme, re.M)
    assert len(commands) == 2, commands
    install, run = commands[1].rsplit(" && ", 1)
    assert commands[0] == f"{install} && snakemake --cores 2"
    ci = [line.strip() for line in (ROOT / ".ci" / "run").read_text().splitlines()
          if line.strip() and not line.lstrip().startswith("#")]
    assert ci[-1] == run == "python -m pytest", "the README's test command is what .ci/run runs last"
    assert "pip install --quiet -r environment.txt" in " ".join(ci)
    for link in re.findall(r"\]\((docs/[^)#]+)", readme):
        assert (ROOT / link).is_file(), f"README links {link}, which does not exist"
