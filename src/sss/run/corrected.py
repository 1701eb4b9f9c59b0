"""A run with the user's corrections (:mod:`sss.track.corrections`): each restart splits the video
into stretches, each tracked by :func:`sss.run.driver.skeletonize_video` with a new tracker from
its start points; the stretches are then written as one run, with the flips and drops applied,
into ``outdir`` (skeleton.npz, frames.csv, preview.png, as an ordinary run) and the corrections
copied into ``params`` (``corrections: [...]``)."""
from __future__ import annotations

import csv
import json
import shutil
import tempfile
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..io.output import SkeletonWriter
from ..io.skeleton_file import load_skeleton, open_points
from ..io.video import open_frames
from ..params import SkeletonParams
from ..track import FrameResult
from ..track.corrections import Corrections
from .driver import skeletonize_video


def skeletonize_corrected(source, outdir, params: SkeletonParams | None, corrections: Corrections,
                          progress: bool = True, preview: bool = True, workers: int = 1) -> Path:
    """:func:`sss.run.skeletonize_video` with ``corrections`` applied; returns the npz path.

    A stretch stopped by Ctrl-C or an error still leaves skeleton.npz with every frame computed
    (``complete: false``), then the exception is raised again, as in an uncorrected run.
    """
    params = params or SkeletonParams()
    if params.animals == "auto" and (params.one_body_given() or not corrections.animals):
        params = replace(params, animals=1)  # entries that name no animal are one body's
    if params.several_animals() or params.animals == "auto":
        return _skeletonize_animals_corrected(source, outdir, params, corrections, progress, preview)
    corrections.check_animals(1)
    frames = open_frames(source, params.roi, params.frames, params.channel)
    stop = frames.start + len(frames) if frames.count_known else None
    corrections.check_run(params.arms, frames.start, stop, (frames.shape[1], frames.shape[0]))
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix="stretches-", dir=outdir))
    last_stop = params.frames[1] if params.frames is not None else None
    parts, failure = [], None
    try:
        stretches = corrections.stretches(frames.start, stop if stop is not None else frames.stop)
        for k, (a, b, restart) in enumerate(stretches):
            values = {**asdict(params), "frames": (a, b if k < len(stretches) - 1 else last_stop)}
            if restart is not None:
                values.update(restart.points())
            folder = work / f"stretch{k}"
            try:
                skeletonize_video(source, folder, SkeletonParams.from_dict(values), progress=progress,
                                  preview=preview and k == 0, workers=workers)
            except BaseException as exc:  # what the stretch wrote is kept, then the run stops
                failure = exc
                if restart is not None and isinstance(exc, InputError):
                    failure = InputError(f"{corrections.origin}: restart at frame {restart.frame}: {exc}")
            if (folder / "skeleton.npz").exists():
                parts.append(folder)
            if failure is not None:
                break
        path = write_corrected(parts, outdir, corrections, complete=failure is None)
        if preview and (work / "stretch0" / "preview.png").exists():
            shutil.move(work / "stretch0" / "preview.png", outdir / "preview.png")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    if failure is not None:
        raise failure
    return path


def _skeletonize_animals_corrected(source, outdir, params, corrections: Corrections, progress, preview) -> Path:
    """A run of several animals, then each animal's flips and drops applied (they name their animal;
    a restart cannot, the animals being tracked together). If the run stops part-way or the entries do
    not fit the animals it counted (``auto``), what it computed is kept in ``outdir``, uncorrected."""
    if isinstance(params.animals, int):
        corrections.check_animals(params.animals)
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix="animals-", dir=outdir))
    try:
        try:
            skeletonize_video(source, work, params, progress=progress, preview=preview)
            path = write_animals_corrected(work, outdir, corrections)
        except BaseException:
            for name in ("skeleton.npz", "frames.csv"):
                if (work / name).exists():
                    shutil.move(work / name, outdir / name)
            raise
        finally:
            if (work / "preview.png").exists():
                shutil.move(work / "preview.png", outdir / "preview.png")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return path


def write_animals_corrected(run, outdir, corrections: Corrections, chunk: int = 256) -> Path:
    """Write the several-animal run in folder ``run`` into ``outdir`` with each animal's flips and
    drops (``corrections.of_animal(k)``) applied; the curves are streamed ``chunk`` frames at a time."""
    from ..io.animal_output import AnimalWriter

    run, outdir = Path(run), Path(outdir)
    points = open_points(run / "skeleton.npz")
    with np.load(run / "skeleton.npz") as d:
        basal, tips, frame, fps = d["basal"], d["tips"], d["frame"], float(d["fps"])
        used = json.loads(str(d["params"]))
    animals, arms, n_points = points.shape[1], points.shape[2], points.shape[3]
    corrections.check_animals(animals)
    if len(frame):
        for k in range(1, animals + 1):
            corrections.of_animal(k).check_run(arms, int(frame[0]), int(frame[-1]) + 1)
    staging = Path(tempfile.mkdtemp(prefix="corrected-", dir=outdir))
    try:
        writer = AnimalWriter(staging, animals, arms, n_points)
        rows = _csv_rows(run / "frames.csv", arms, animals)
        for start in range(0, len(frame), chunk):
            for i, curves in enumerate(np.asarray(points[start:start + chunk]), start):
                index = int(frame[i])
                results = [corrections.of_animal(k + 1).apply(index, FrameResult(
                    curves[k], basal[i, k], tips[i, k], reasons, lengths, area, ms))
                    for k, (reasons, lengths, area, ms) in enumerate(next(rows))]
                writer.add(index, results)
        used["corrections"] = corrections.entries()
        writer.close(fps, used)
        for name in ("skeleton.npz", "frames.csv"):
            (staging / name).replace(outdir / name)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return outdir / "skeleton.npz"


def write_corrected(parts, outdir, corrections: Corrections, complete: bool = True, chunk: int = 256) -> Path:
    """Write the runs in the folders ``parts`` (consecutive frame ranges, each with skeleton.npz
    and frames.csv) as one run into ``outdir``, with the flips and drops of ``corrections``.

    Also applies flips and drops to a finished run: ``write_corrected([run], run, corrections)``
    (the files are replaced once the new ones are written)."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    loaded = [(Path(p), load_skeleton(Path(p) / "skeleton.npz")) for p in parts]
    if not loaded:
        raise ValueError("no stretch was tracked")
    used = dict(loaded[0][1]["params"])
    arms, n_points = int(used["arms"]), int(used["n_points"])
    staging = Path(tempfile.mkdtemp(prefix="corrected-", dir=outdir))
    try:
        writer = SkeletonWriter(staging, arms, n_points)
        for folder, data in loaded:
            points = open_points(folder / "skeleton.npz")
            rows = _csv_rows(folder / "frames.csv", arms)
            for start in range(0, len(data["frame"]), chunk):
                curves = np.asarray(points[start:start + chunk])
                for i, curve in enumerate(curves, start):
                    index = int(data["frame"][i])
                    reasons, lengths, area, ms = next(rows)
                    result = FrameResult(curve, data["basal"][i], data["tips"][i], reasons, lengths, area, ms)
                    writer.add(index, corrections.apply(index, result))
        every = [d["params"] for _, d in loaded]
        first, last = (used.get("frames") or [None, None]), (every[-1].get("frames") or [None, None])
        used.update(frames=[first[0], last[1]], complete=complete and all(p.get("complete", True) for p in every),
                    frames_decoded=sum(p.get("frames_decoded", 0) for p in every),
                    frames_damaged=sum(p.get("frames_damaged", 0) for p in every),
                    corrections=corrections.entries())
        if any(p.get("retracked_chunks") for p in every):
            used["retracked_chunks"] = [p.get("retracked_chunks", []) for p in every]
        writer.close(float(loaded[0][1]["fps"]), used)
        for name in ("skeleton.npz", "frames.csv"):
            (staging / name).replace(outdir / name)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return outdir / "skeleton.npz"


def _csv_rows(path: Path, arms: int, animals: int | None = None):
    """(reasons per arm, lengths [arms], mask area, ms) of each frame of a frames.csv, in order; with
    ``animals``, a list of those, one per animal (frames.csv of several animals)."""
    per_frame = arms * (animals or 1)
    with open(path, newline="") as f:
        table = csv.DictReader(f)
        while True:
            rows = [row for _, row in zip(range(per_frame), table)]
            if len(rows) < per_frame:
                return
            bodies = [(  # rows of one body
                [[r for r in row["reason"].split(";") if r] for row in body],
                np.array([float(row["length_px"]) for row in body]), int(body[0]["mask_area_px"]),
                float(body[0]["ms"])) for body in (rows[a:a + arms] for a in range(0, per_frame, arms))]
            yield bodies if animals else bodies[0]
