"""Many videos in one configuration: a sample sheet (``samples:``, one row per video) or a glob
(``videos:``), turned into cases with the ``defaults:`` block, each row checked against
workflow/schemas/samples.schema.yaml with its sheet, row and column named in every message."""
from __future__ import annotations

import glob
from pathlib import Path

import yaml

from ..errors import InputError
from ..params import SkeletonParams
from .config import find_file, schema_errors

#: case keys a sample-sheet row may set besides the skeletonize keys (and basal_x, basal_y)
SHEET_CASE_KEYS = ("export", "figures")


def sheet_cases(config: dict, search_dirs, schema_dir) -> tuple[dict, list[str]]:
    """The cases of ``config["samples"]`` (a TSV sample sheet) and ``config["videos"]`` (a glob).

    Each row or matched file becomes an ordinary case entry: ``config["defaults"]`` (figures, export,
    skeletonize, ...) overlaid with the row's own columns (any skeletonize key; basal_x, basal_y ->
    basal; export; figures). Returns (cases, problems): a row with a problem is left out, and each
    problem names the sheet, the row and the column. ``schema_dir`` holds samples.schema.yaml and
    config/schema.yaml's directory is ``schema_dir/../../config``.
    """
    defaults = config.get("defaults") or {}
    cases, problems = {}, []
    if config.get("samples"):
        rows, problems = _read_sheet(config["samples"], search_dirs, Path(schema_dir))
        for where, row in rows:
            case = _row_case(row, defaults)
            errors = _case_errors(case, row["name"], where, Path(schema_dir))
            if errors:
                problems += errors
            elif row["name"] in cases:
                problems.append(f"{where}: name {row['name']!r} is used twice in the sheet; names must be unique")
            else:
                cases[row["name"]] = case
    if config.get("videos"):
        found, errors = _glob_videos(config["videos"], search_dirs)
        problems += errors
        for name, video in found:
            where = f"videos: {config['videos']!r} -> {video}"
            if name in cases:
                problems.append(f"{where}: case name {name!r} (the file name) is also a sample-sheet name or "
                                "another matched file's name; rename one")
                continue
            case = _row_case({"name": name, "video": video}, defaults)
            errors = _case_errors(case, name, where, Path(schema_dir))
            problems += errors
            if not errors:
                cases[name] = case
    return cases, problems


def merge_sheet_cases(config: dict, search_dirs, schema_dir) -> list[str]:
    """Add :func:`sheet_cases` to ``config["cases"]``; problems (incl. a name also in ``cases:``)."""
    extra, problems = sheet_cases(config, search_dirs, schema_dir)
    cases = config.setdefault("cases", {})
    for name, case in extra.items():
        if name in cases:
            problems.append(f"case name {name!r} is both in cases: of the config and in the sample sheet / "
                            "videos glob; rename one")
        else:
            cases[name] = case
    if not cases:
        problems.append("no case: give cases:, a samples: sheet or a videos: glob in the config")
    return problems


def _read_sheet(sheet, search_dirs, schema_dir: Path):
    """([(where, row dict)], problems) of a TSV sheet; cells other than name and video are parsed as
    YAML scalars or flow lists (``5``, ``otsu``, ``[0, 60]``); empty cells are left out."""
    import csv

    import jsonschema

    path = find_file(sheet, search_dirs)
    if path is None:
        return [], [f"samples = {sheet!r}: file not found (looked in {', '.join(map(str, search_dirs))})"]
    try:
        lines = path.read_text(encoding="utf-8-sig").splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        return [], [f"samples = {sheet!r}: cannot be read as UTF-8 text ({exc})"]
    numbered = [(i + 1, line) for i, line in enumerate(lines) if line.strip() and not line.lstrip().startswith("#")]
    if not numbered:
        return [], []
    header = [c.strip() for c in next(csv.reader([numbered[0][1]], delimiter="\t"))]
    schema = yaml.safe_load((schema_dir / "samples.schema.yaml").read_text())
    skeleton_keys = set(yaml.safe_load((schema_dir.parent.parent / "config" / "schema.yaml").read_text())
                        ["$defs"]["skeletonize"]["properties"])
    allowed = set(schema["properties"]) | skeleton_keys
    problems = [f"{sheet}: unknown column {c!r}; allowed: name, video, basal_x, basal_y, export, figures "
                "or a skeletonize key of config/schema.yaml" for c in header if c not in allowed]
    problems += [f"{sheet}: no column {c!r} (the header line has: {', '.join(header)}; separate columns "
                 "with tabs)" for c in schema["required"] if c not in header]
    problems += [f"{sheet}: column {c!r} appears twice" for c in sorted(set(header)) if header.count(c) > 1]
    if problems:
        return [], problems
    validator = jsonschema.validators.validator_for(schema)(schema)
    rows = []
    for k, (line, text) in enumerate(numbered[1:], start=1):
        cells = next(csv.reader([text], delimiter="\t"))
        where = f"{sheet}, row {k} (line {line})"
        if len(cells) > len(header):
            problems.append(f"{where}: {len(cells)} cells but {len(header)} columns")
            continue
        row = {c: _cell(c, v) for c, v in zip(header, cells) if v.strip()}
        errors = sorted(validator.iter_errors(row), key=lambda e: list(map(str, e.absolute_path)))
        for e in errors:
            column = ".".join(map(str, e.absolute_path)) or ", ".join(
                c for c in schema["required"] + ["basal_x", "basal_y"] if c in e.message) or "(row)"
            problems.append(f"{where}, column {column}: {e.message}")
        if errors:
            continue
        video = find_file(row["video"], search_dirs)
        if video is None:
            problems.append(f"{where}, column video = {row['video']!r}: file not found (looked in "
                            f"{', '.join(map(str, search_dirs))})")
            continue
        rows.append((f"{where}, name {row['name']!r}", row))
    return rows, problems


def _cell(column: str, text: str):

    text = text.strip()
    if column in ("name", "video"):
        return text
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


def _row_case(row: dict, defaults: dict) -> dict:
    """A case entry from the defaults block overlaid with one sheet row."""
    import copy

    case = copy.deepcopy({k: v for k, v in defaults.items() if k != "skeletonize"})
    skel = dict(copy.deepcopy(defaults.get("skeletonize") or {}))
    skel.update({k: v for k, v in row.items()
                 if k not in ("name", "video", "basal_x", "basal_y") and k not in SHEET_CASE_KEYS})
    if "basal_x" in row:
        skel["basal"] = [row["basal_x"], row["basal_y"]]
    case.update({k: row[k] for k in SHEET_CASE_KEYS if k in row})
    case.update(source={"video": str(row["video"])}, skeletonize=skel)
    return case


def _case_errors(case: dict, name: str, where: str, schema_dir: Path) -> list[str]:
    """Schema and SkeletonParams problems of one sheet case, named by the sheet's row and column."""
    errors = schema_errors({"cases": {name: case}}, schema_dir.parent.parent / "config" / "schema.yaml")
    out = []
    for e in errors:
        text = e.replace(f"cases.{name}.skeletonize.basal ", "cases.basal_x, basal_y ")
        for prefix in (f"cases.{name}.skeletonize.", f"cases.{name}.", "cases."):
            if text.startswith(prefix):
                text = text[len(prefix):]
                break
        out.append(f"{where}, column {text}")
    if not out:
        try:
            SkeletonParams.from_dict(case["skeletonize"])
        except InputError as exc:
            out.append(f"{where}: {exc}")
    return out


def _glob_videos(pattern: str, search_dirs) -> tuple[list[tuple[str, str]], list[str]]:
    """[(case name, path)] of the files ``pattern`` matches (in the first search dir where it matches
    any); the name is the file name without its suffix, other characters than A-Z a-z 0-9 _ -> _."""
    import re

    for base in ([Path()] if Path(pattern).is_absolute() else [Path(d) for d in search_dirs]):
        files = sorted(Path(p) for p in glob.glob(str(base / pattern)) if Path(p).is_file() or Path(p).is_dir())
        if files:
            return [(re.sub(r"[^A-Za-z0-9_]", "_", f.stem) or "video", str(f)) for f in files], []
    return [], [f"videos = {pattern!r}: matches no file (looked in {', '.join(map(str, search_dirs))})"]
