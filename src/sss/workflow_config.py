"""Helpers the workflow uses, kept in the library so they are tested and usable without Snakemake.

- :func:`check_config`: the checks a JSON schema cannot express (files exist, start points inside
  the frame, the skeletonizer accepts the parameters), as messages that name the key and the value.
- :func:`skeleton_params`: a synthetic case's suggested parameters (``meta.json``) merged with the
  config's overrides, mapped to :class:`sss.skeletonize.SkeletonParams`.
- :func:`source_video`, :func:`open_points`, :func:`load_skeleton`, :func:`log_to`: small I/O helpers.
"""
from __future__ import annotations

import contextlib
import json
import logging
import sys
import zipfile
from pathlib import Path

import numpy as np

from .errors import InputError
from .skeletonize import SkeletonParams

#: keys a generator may suggest that are not SkeletonParams fields (mapped by :func:`skeleton_params`)
SUGGESTION_ONLY = ("basal_row",)


def find_file(path, search_dirs) -> Path | None:
    """``path`` if absolute and present, else the first ``search_dir / path`` that exists, else None."""
    path = Path(path)
    for candidate in ([path] if path.is_absolute() else [Path(d) / path for d in search_dirs]):
        if candidate.exists():
            return candidate
    return None


def _frame_size(video: Path) -> tuple[int, int] | None:
    """(W, H) of the first frame of a video, image folder or image; None if it cannot be read."""
    from .video import open_frames

    try:
        for _, gray in open_frames(video, frames=(0, 1)):
            return gray.shape[1], gray.shape[0]
    except (InputError, OSError, ValueError):
        return None
    return None


def check_config(config: dict, search_dirs) -> list[str]:
    """Problems of a schema-valid config, one message per problem naming the key and the value.

    Checks every case with a video source: the video (and the input/sensor CSVs) exist and can be
    read, the skeletonize parameters are accepted by SkeletonParams, the first-frame points lie
    inside the frame (or the ROI). Synthetic cases are checked for parameters the library rejects.
    Every case: a frame range within the video, figures it can make (:func:`_case_rule_errors`).
    """
    errors = []
    for name, case in config["cases"].items():
        key = f"cases.{name}"
        source, skel = case["source"], dict(case.get("skeletonize") or {})
        missing = False
        if "video" in source:
            for field in ("video", "input", "sensors"):
                if field in source and find_file(source[field], search_dirs) is None:
                    errors.append(f"{key}.source.{field} = {source[field]!r}: file not found "
                                  f"(looked in {', '.join(str(d) for d in search_dirs)})")
                    missing = missing or field == "video"
            if skel.get("basal_track") and find_file(skel["basal_track"], search_dirs) is None:
                errors.append(f"{key}.skeletonize.basal_track = {skel['basal_track']!r}: file not found")
                skel.pop("basal_track")
        elif any(field in source for field in ("input", "sensors")):
            errors.append(f"{key}.source: 'input'/'sensors' belong to a video source; a synthetic "
                          f"case ({source['synth']}) brings its own")
        try:  # a synthetic case: the overrides on top of what its generator fixes (e.g. arms)
            params = SkeletonParams.from_dict(_tuples(skel if "video" in source else
                                                      {**_synth_stub(source["synth"]), **skel}))
        except InputError as exc:
            errors.append(f"{key}.skeletonize: {exc}")
            continue
        if "memory" in case and "video" in source and "input" not in source:
            errors.append(f"{key}.memory needs source.input (CSV frame,u) for a video source")
        if not missing:
            errors += _case_rule_errors(key, case, params, frame_count(source, search_dirs))
        if "video" not in source or missing:
            continue
        size = _frame_size(find_file(source["video"], search_dirs))
        if size is None:
            errors.append(f"{key}.source.video = {source['video']!r}: no frame could be read "
                          "(not a video, image folder or TIFF OpenCV decodes)")
            continue
        w, h = size if params.roi is None else params.roi[2:]
        points = ([("basal", params.basal)] if params.basal is not None else []) + \
            [(f"tips[{i}]", t) for i, t in enumerate(params.tips or [])]
        for label, (x, y) in points:
            if not (0 <= x <= w - 1 and 0 <= y <= h - 1):
                errors.append(f"{key}.skeletonize.{label} = [{x}, {y}] lies outside the frame "
                              f"({w} x {h} px{' ROI' if params.roi else ''}) of {source['video']}")
    return errors


def schema_errors(config: dict, schema_path) -> list[str]:
    """One line per JSON-schema violation, naming the key path and the value (before Snakemake's
    own validate, whose message dumps the schema)."""
    import jsonschema
    import yaml

    schema = yaml.safe_load(Path(schema_path).read_text())
    validator = jsonschema.validators.validator_for(schema)(schema)
    out = []
    for e in sorted(validator.iter_errors(config), key=lambda e: list(map(str, e.absolute_path))):
        key = ".".join(map(str, e.absolute_path)) or "(top level)"
        if e.validator == "additionalProperties":
            allowed = sorted(e.schema.get("properties", {}))
            extra = sorted(set(e.instance) - set(allowed))
            out += [f"{key}: unknown key {k!r} (= {e.instance[k]!r}); allowed keys: {', '.join(allowed)}"
                    for k in extra]
        elif e.validator in ("oneOf", "anyOf") and isinstance(e.instance, dict) and key.endswith("source"):
            out.append(f"{key} = {e.instance!r}: give exactly one of 'synth' (a generator) or 'video' (a file)")
        else:
            out.append(f"{key} = {e.instance!r}: {e.message}")
    return out


#: case keys a sample-sheet row may set besides the skeletonize keys (and basal_x, basal_y)
SHEET_CASE_KEYS = ("export", "figures")
#: fewest frames a fig2b (speed correlations between arms) is computed from
MIN_FIG2B_FRAMES = 10
#: fewest arms fig2b compares (the paper's arm pairs #1/#3 and #2/#4)
MIN_FIG2B_ARMS = 4


def yaml_duplicate_keys(path) -> list[str]:
    """One message per key that appears twice in one mapping of the YAML file ``path``.

    YAML loaders (and so Snakemake's --configfile) silently keep the last of two equal keys, so two
    cases with one name would make one case vanish; this reads the file again to catch that.
    """
    import yaml

    problems = []

    def mapping(loader, node, deep=False):
        seen = {}
        for key_node, _ in node.value:
            key, line = loader.construct_object(key_node, deep=True), key_node.start_mark.line + 1
            if key in seen:
                problems.append(f"{path}, line {line}: key {key!r} appears twice (first on line {seen[key]}); "
                                "YAML keeps only the last one, so rename one of them")
            seen.setdefault(key, line)
        return yaml.SafeLoader.construct_mapping(loader, node, deep=deep)

    class Strict(yaml.SafeLoader):
        pass

    Strict.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, mapping)
    try:
        yaml.load(Path(path).read_text(), Loader=Strict)
    except (yaml.YAMLError, OSError, UnicodeDecodeError) as exc:
        return [f"{path}: cannot be read as YAML ({str(exc).splitlines()[0]})"]
    return problems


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
    import yaml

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
    import yaml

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
            SkeletonParams.from_dict(_tuples(case["skeletonize"]))
        except InputError as exc:
            out.append(f"{where}: {exc}")
    return out


def _glob_videos(pattern: str, search_dirs) -> tuple[list[tuple[str, str]], list[str]]:
    """[(case name, path)] of the files ``pattern`` matches (in the first search dir where it matches
    any); the name is the file name without its suffix, other characters than A-Z a-z 0-9 _ -> _."""
    import glob
    import re

    for base in ([Path()] if Path(pattern).is_absolute() else [Path(d) for d in search_dirs]):
        files = sorted(Path(p) for p in glob.glob(str(base / pattern)) if Path(p).is_file() or Path(p).is_dir())
        if files:
            return [(re.sub(r"[^A-Za-z0-9_]", "_", f.stem) or "video", str(f)) for f in files], []
    return [], [f"videos = {pattern!r}: matches no file (looked in {', '.join(map(str, search_dirs))})"]


def frame_count(source: dict, search_dirs) -> int | None:
    """Frames of a case's source: a generator's n_frames (or its default length), else the count the
    video reports; None when unknown (a raw stream) or unreadable."""
    if "synth" in source:
        from importlib import import_module

        from .synth import _MODULES

        module = import_module(f"sss.synth.{_MODULES[source['synth']]}")
        return int(source.get("n_frames") or (module.QUICK_FRAMES if source.get("quick") else module.N_FRAMES))
    from .video import open_frames

    video = find_file(source["video"], search_dirs)
    try:
        frames = open_frames(video)
    except (InputError, OSError, ValueError, TypeError):
        return None
    return int(frames.n_frames) if frames.count_known else None


def _synth_stub(synth: str) -> dict:
    """What a generator's suggested parameters fix before the overrides apply: its number of arms,
    and for the trout its annotated head track (written with the video)."""
    from importlib import import_module

    from .synth import _MODULES

    stub = {"arms": int(getattr(import_module(f"sss.synth.{_MODULES[synth]}"), "ARMS", 1))}
    if synth == "dead_trout":
        stub.update(basal_mode="track", basal_track="basal_track.csv")
    return stub


def _case_rule_errors(key: str, case: dict, params: SkeletonParams | None, n_frames: int | None) -> list[str]:
    """Problems of a case that only show when its jobs run: frames beyond the video, figures the
    case cannot make, exports of a two-camera case."""
    out, figures, source = [], case.get("figures") or [], case["source"]
    start, stop = (params.frames or (None, None)) if params is not None else (None, None)
    start = start or 0
    if n_frames is not None and params is not None and params.frames is not None:
        if start >= n_frames or (stop is not None and stop > n_frames):
            out.append(f"{key}.skeletonize.frames = {list(params.frames)}: beyond the video's {n_frames} frames "
                       f"(0 .. {n_frames - 1}); use null as the stop for 'to the end'")
    used = None if n_frames is None else max(0, min(stop or n_frames, n_frames) - start)
    for fig in ("fig3", "fig4"):
        if fig in figures and "memory" not in case:
            out.append(f"{key}.figures: {fig} needs a memory: block (the short-term memory task)"
                       + (" and source.input (CSV frame,u)" if "video" in source and "input" not in source else ""))
    if "3d" in figures and source.get("synth") != "stereo_arm":
        out.append(f"{key}.figures: 3d needs a two-camera case (source.synth: stereo_arm)")
    if "fig2b" in figures and params is not None and params.arms < MIN_FIG2B_ARMS:
        out.append(f"{key}.figures: fig2b compares arms (pairs #1/#3 and #2/#4) and needs arms >= "
                   f"{MIN_FIG2B_ARMS}; this case has {params.arms} (use generic or fig2a for one body)")
    if "fig2b" in figures and used is not None and used < MIN_FIG2B_FRAMES:
        out.append(f"{key}.figures: fig2b correlates speeds over frames and needs at least {MIN_FIG2B_FRAMES}; "
                   f"this case has {used}")
    if case.get("export") and source.get("synth") == "stereo_arm":
        out.append(f"{key}.export: a two-camera case has two skeletons; export each view with sss export")
    return out


def _tuples(d: dict) -> dict:
    """Config lists -> the tuples SkeletonParams expects (basal, tips, frames, roi)."""
    out = dict(d)
    for k in ("basal", "frames", "roi"):
        if out.get(k) is not None:
            out[k] = tuple(out[k])
    if out.get("tips") is not None:
        out["tips"] = [tuple(t) for t in out["tips"]]
    return out


def skeleton_params(suggested: dict | None, overrides: dict | None, data_dir=None,
                    search_dirs=(".",)) -> SkeletonParams:
    """SkeletonParams from a generator's suggestions (``meta.json["skeletonize"]``) and config overrides.

    Mapping of suggestion-only keys: ``basal_track`` is a file name inside ``data_dir``;
    ``basal_row`` (a foot row) means basal_mode "fixed-row" with the suggested ``basal`` point (or
    the point (0, basal_row) snapped onto the body). A user's ``basal_track`` is looked up in
    ``search_dirs``. Overrides win.
    """
    values = dict(suggested or {})
    if values.get("basal_track") and data_dir is not None:
        values["basal_track"] = str(Path(data_dir) / values["basal_track"])
    row = values.pop("basal_row", None)
    if row is not None:
        values.setdefault("basal_mode", "fixed-row")
        values.setdefault("basal", [0.0, float(row)])
    over = dict(overrides or {})
    if over.get("basal_track"):
        over["basal_track"] = str(find_file(over["basal_track"], search_dirs) or over["basal_track"])
    values.update(over)
    return SkeletonParams.from_dict(_tuples(values))


def source_video(path) -> Path:
    """The video of a case: ``path`` itself, or the file a synthetic case's meta.json names."""
    path = Path(path)
    if path.name == "meta.json":
        return path.parent / json.loads(path.read_text())["video"]
    return path


def params_from_skeleton(npz) -> SkeletonParams:
    """The SkeletonParams a skeleton.npz was made with (its ``params`` JSON, start points included)."""
    with np.load(npz) as d:
        used = json.loads(str(d["params"]))
    known = SkeletonParams.__dataclass_fields__
    return SkeletonParams.from_dict(_tuples({k: v for k, v in used.items() if k in known}))


class PointsFile:
    """``points`` of an uncompressed skeleton.npz, read from disk on indexing (rows first).

    ``reader[rows]`` or ``reader[rows, ...]`` reads only those frames with plain file reads (no
    memory map, so a rule's resident memory stays the size of what it asked for).
    """

    def __init__(self, path, offset: int, shape: tuple, dtype):
        self.path, self.offset, self.shape, self.dtype = str(path), offset, tuple(shape), np.dtype(dtype)
        self.row_bytes = int(np.prod(self.shape[1:])) * self.dtype.itemsize

    def __len__(self):
        return self.shape[0]

    def __getitem__(self, key):
        rows, rest = (key[0], key[1:]) if isinstance(key, tuple) else (key, ())
        rows = np.arange(self.shape[0])[rows]
        scalar = rows.ndim == 0
        rows = np.atleast_1d(rows)
        out = np.empty((len(rows),) + self.shape[1:], self.dtype)
        with open(self.path, "rb") as f:
            breaks = np.flatnonzero(np.diff(rows) != 1) + 1      # read runs of consecutive rows at once
            for run, start in zip(np.split(rows, breaks), np.split(np.arange(len(rows)), breaks)):
                if len(run):
                    f.seek(self.offset + int(run[0]) * self.row_bytes)
                    f.readinto(memoryview(out[start[0]:start[0] + len(run)]).cast("B"))
        out = out[0] if scalar else out
        return out[(slice(None),) + rest] if rest and not scalar else (out[rest] if rest else out)


def open_points(npz):
    """``points`` of a skeleton.npz, to index without loading the whole array.

    Returns a :class:`PointsFile` for an uncompressed member (what ``skeletonize_video`` writes, so a
    rule can stream a multi-GB skeleton such as the soft arm at N_dim = 10,010), else the loaded array.
    """
    npz = str(npz)
    with zipfile.ZipFile(npz) as zf:
        info = zf.getinfo("points.npy")
        if info.compress_type != zipfile.ZIP_STORED:
            return np.load(npz)["points"]
    with open(npz, "rb") as f:
        f.seek(info.header_offset)
        local = f.read(30)
        start = info.header_offset + 30 + int.from_bytes(local[26:28], "little") + \
            int.from_bytes(local[28:30], "little")
        f.seek(start)
        version = np.lib.format.read_magic(f)
        read = np.lib.format.read_array_header_1_0 if version == (1, 0) else np.lib.format.read_array_header_2_0
        shape, fortran, dtype = read(f)
        offset = f.tell()
    if fortran:
        return np.load(npz)["points"]
    return PointsFile(npz, offset, shape, dtype)


def load_skeleton(npz) -> dict:
    """All arrays of a skeleton.npz as a dict (``params`` decoded from JSON)."""
    with np.load(npz) as d:
        out = {k: d[k] for k in d.files}
    out["params"] = json.loads(str(out["params"]))
    return out


def save_skeleton(path, points, basal, tips, ok, frame, fps, params: dict) -> None:
    """Write a skeleton.npz in the format of docs/formats.md (compressed)."""
    np.savez_compressed(path, points=np.asarray(points, np.float32), basal=np.asarray(basal, np.float32),
                        tips=np.asarray(tips, np.float32), ok=np.asarray(ok, bool),
                        frame=np.asarray(frame, np.int64), fps=np.float64(fps),
                        params=np.array(json.dumps(params)))


def downsample_skeleton(src, dst, n_points: int, chunk: int = 512) -> None:
    """Write ``dst``, a copy of skeleton.npz ``src`` with every curve resampled to ``n_points``.

    The curves are equally spaced by arc length, so picking evenly spaced indices (ends kept) is a
    resampling; ``src`` is streamed ``chunk`` frames at a time.
    """
    points = open_points(src)
    idx = np.round(np.linspace(0, points.shape[2] - 1, n_points)).astype(int)
    small = np.concatenate([np.asarray(points[i:i + chunk][:, :, idx]) for i in range(0, len(points), chunk)]) \
        if len(points) else np.zeros((0, points.shape[1], n_points, 2), np.float32)
    with np.load(src) as d:
        rest = {k: d[k] for k in d.files if k != "points"}
    used = json.loads(str(rest.pop("params")))
    used.update(n_points=int(n_points), downsampled_from=int(points.shape[2]))
    save_skeleton(dst, small, rest["basal"], rest["tips"], rest["ok"], rest["frame"], rest["fps"], used)


@contextlib.contextmanager
def log_to(path):
    """Send logging, warnings, stdout and stderr to ``path`` for the duration of a rule's script."""
    with open(path, "w") as f, contextlib.redirect_stdout(f), contextlib.redirect_stderr(f):
        handler = logging.StreamHandler(f)
        handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(message)s"))
        root = logging.getLogger()
        root.addHandler(handler)
        root.setLevel(logging.INFO)
        logging.captureWarnings(True)
        try:
            yield logging.getLogger("sss.workflow")
        except Exception:
            logging.exception("rule failed")
            raise
        finally:
            root.removeHandler(handler)
            f.flush()
            sys.stdout.flush()
