"""Helpers the workflow uses, kept in the library so they are tested and usable without Snakemake.

- :func:`check_config`: the checks a JSON schema cannot express (files exist, start points inside
  the frame, the skeletonizer accepts the parameters), as messages that name the key and the value.
- :func:`skeleton_params`: a synthetic case's suggested parameters (``meta.json``) merged with the
  config's overrides, mapped to :class:`sss.params.SkeletonParams`.
- :func:`log_to`: a rule's logging, warnings and output into its log file.

Reading skeleton.npz back lives in :mod:`sss.io.skeleton_file`.
"""
from __future__ import annotations

import contextlib
import logging
import sys
from pathlib import Path

from ..errors import InputError
from ..params import SkeletonParams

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
    from ..io.video import open_frames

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
            params = SkeletonParams.from_dict({"animals": 1, **(skel if "video" in source else
                                                                {**_synth_stub(source["synth"]), **skel})})
        except InputError as exc:
            errors.append(f"{key}.skeletonize: {exc}")
            continue
        if "memory" in case and "video" in source and "input" not in source:
            errors.append(f"{key}.memory needs source.input (CSV frame,u) for a video source")
        if not missing:
            n_frames = frame_count(source, search_dirs)
            errors += _case_rule_errors(key, case, params, n_frames)
            errors += corrections_errors(key, case, params, n_frames, search_dirs)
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


def frame_count(source: dict, search_dirs) -> int | None:
    """Frames of a case's source: a generator's n_frames (or its default length), else the count the
    video reports; None when unknown (a raw stream) or unreadable."""
    if "synth" in source:
        from importlib import import_module

        from ..synth import _MODULES

        module = import_module(f"sss.synth.{_MODULES[source['synth']]}")
        return int(source.get("n_frames") or (module.QUICK_FRAMES if source.get("quick") else module.N_FRAMES))
    from ..io.video import open_frames

    video = find_file(source["video"], search_dirs)
    try:
        frames = open_frames(video)
    except (InputError, OSError, ValueError, TypeError):
        return None
    return int(frames.n_frames) if frames.count_known else None


def case_animals(case: dict):
    """Animals of a config case: its ``skeletonize.animals``, else what its generator suggests, else 1."""
    given = (case.get("skeletonize") or {}).get("animals")
    if given is not None:
        return given
    return _synth_stub(case["source"]["synth"])["animals"] if "synth" in case["source"] else 1


def _synth_stub(synth: str) -> dict:
    """What a generator's suggested parameters fix before the overrides apply: its number of arms and
    of animals, and for the trout its annotated head track (written with the video)."""
    from importlib import import_module

    from ..synth import _MODULES

    module = import_module(f"sss.synth.{_MODULES[synth]}")
    stub = {"arms": int(getattr(module, "ARMS", 1)), "animals": int(getattr(module, "ANIMALS", 1))}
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
    if params is not None and (params.several_animals() or params.animals == "auto"):  # auto: maybe several
        for what, problem in (("agreement", case.get("agreement")), ("temp_skeleton", case.get("temp_skeleton")),
                              ("memory", "memory" in case), ("source.synth: stereo_arm", source.get("synth") == "stereo_arm")):
            if problem:
                out.append(f"{key}: {what} takes one body; this case has animals = {params.animals}"
                           + (" (counted when it runs: give 1 for one body)" if params.animals == "auto" else ""))
    if case.get("export") and source.get("synth") == "stereo_arm":
        out.append(f"{key}.export: a two-camera case has two skeletons; export each view with sss export")
    return out


def corrections_errors(key: str, case: dict, params: SkeletonParams, n_frames: int | None, search_dirs) -> list[str]:
    """The problem of a case's ``corrections:`` (a file or inline entries), if any: a file not found,
    an entry that does not parse, a frame beyond the case's frames, a restart's tips against its arms."""
    from ..track.corrections import load_corrections

    given = case.get("corrections")
    if given is None:
        return []
    if case["source"].get("synth") == "stereo_arm":
        return [f"{key}.corrections: a two-camera case has two skeletons; correct each view with sss skeletonize"]
    if isinstance(given, str):
        found = find_file(given, search_dirs)
        if found is None:
            return [f"{key}.corrections = {given!r}: file not found (looked in {', '.join(map(str, search_dirs))})"]
        given = found
    try:
        corrections = load_corrections(given, origin=f"{key}.corrections")
        start, stop = params.frames or (None, None)
        stop = n_frames if stop is None else (stop if n_frames is None else min(stop, n_frames))
        if params.animals != "auto":  # "auto": checked against the count when it runs (sss.run.corrected)
            corrections.check_animals(params.animals)
        for body in [corrections] + [c for _, c in corrections.animals]:
            body.check_run(params.arms, start or 0, stop)
    except InputError as exc:
        return [str(exc)]
    return []


def skeleton_params(suggested: dict | None, overrides: dict | None, data_dir=None,
                    search_dirs=(".",)) -> SkeletonParams:
    """SkeletonParams from a generator's suggestions (``meta.json["skeletonize"]``) and config overrides.

    Mapping of suggestion-only keys: ``basal_track`` is a file name inside ``data_dir``;
    ``basal_row`` (a foot row) means basal_mode "fixed-row" with the suggested ``basal`` point (or
    the point (0, basal_row) snapped onto the body). A user's ``basal_track`` is looked up in
    ``search_dirs``. Overrides win.
    """
    values = {"animals": 1, **(suggested or {})}  # a case is one body unless it says how many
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
    return SkeletonParams.from_dict(values)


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
            yield logging.getLogger("sss.cases")
        except Exception:
            logging.exception("rule failed")
            raise
        finally:
            root.removeHandler(handler)
            f.flush()
            sys.stdout.flush()
