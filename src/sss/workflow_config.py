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
        try:
            params = SkeletonParams.from_dict(_tuples(skel)) if "video" in source else None
        except InputError as exc:
            errors.append(f"{key}.skeletonize: {exc}")
            continue
        if "memory" in case and "video" in source and "input" not in source:
            errors.append(f"{key}.memory needs source.input (CSV frame,u) for a video source")
        if params is None or missing:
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
