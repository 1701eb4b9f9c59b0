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


def source_video(video=None, meta=None) -> Path:
    """The video of a case: given directly, or the file named in a synthetic case's meta.json."""
    if video is not None:
        return Path(video)
    meta = Path(meta)
    return meta.parent / json.loads(meta.read_text())["video"]


def params_from_skeleton(npz) -> SkeletonParams:
    """The SkeletonParams a skeleton.npz was made with (its ``params`` JSON, start points included)."""
    with np.load(npz) as d:
        used = json.loads(str(d["params"]))
    known = SkeletonParams.__dataclass_fields__
    return SkeletonParams.from_dict(_tuples({k: v for k, v in used.items() if k in known}))


def open_points(npz) -> np.ndarray:
    """``points`` of a skeleton.npz as a read-only memory map (the file is stored uncompressed).

    Lets a rule stream a multi-GB skeleton (the soft arm at N_dim = 10,010) in bounded memory.
    Falls back to loading the array when the member is compressed.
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
        shape, fortran, dtype = np.lib.format._read_array_header(f, version)
        offset = f.tell()
    return np.memmap(npz, dtype=dtype, mode="r", shape=shape, offset=offset,
                     order="F" if fortran else "C")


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
