"""Contact sheets of EVERY ok frame of a run, for a person to judge each curve by eye (issue 17's
"<= 1 % of ok frames short of the whole body or with the head end off the midline", measured over all
frames rather than the reference frames alone).

Each tile is the frame less its floor (the run's floor.png, or the temporal floor made here), the body
white, around one animal, with the curve (red), its head end (green) and tail end (yellow); the tile's
label is ``frame`` (one body) or ``a<k> f<frame>``. The verdicts read off the sheets are kept in
benchmarks/data/larva_audit.csv (``recording, animal, frame, head_x, head_y, tail_x, tail_y, verdict,
note``; verdict ``whole``, ``short``, ``head_off`` or ``tail_off``) with the ends of the curve judged;
``--score`` counts them against a run's ok curves, and a curve whose ends moved more than MOVED px
since is "not audited" (look at it again), so a verdict never outlives the curve it was given to.
``--write RECORDING`` adds the run's ok curves to the audit as ``whole`` (then correct the others by
hand from the sheets).

    PYTHONPATH=src python benchmarks/audit_sheets.py RUN_DIR VIDEO [-o /tmp/audit] [--per-sheet 24]
    PYTHONPATH=src python benchmarks/audit_sheets.py RUN_DIR VIDEO --score RECORDING
    PYTHONPATH=src python benchmarks/audit_sheets.py RUN_DIR VIDEO --write RECORDING
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import cv2
import numpy as np
import pandas as pd

from sss.io.video import open_frames
from sss.params import SkeletonParams
from sss.run.temporal import FLOOR_FILE, temporal_background

AUDIT = Path(__file__).resolve().parent / "data" / "larva_audit.csv"
MOVED = 2.0  # px: an end farther than this from the audited one is a new curve
TILE, SCALE, STRETCH = 150, 2, 3.0  # crop px around the body, zoom, contrast gain of the subtracted frame


def ok_curves(run: Path):
    """(animal, frame, curve [N, 2]) of every ok curve of the run in ``run`` (skeleton.npz)."""
    data = np.load(run / "skeleton.npz")
    points, ok, frames = data["points"], data["ok"], data["frame"]
    if points.ndim == 4:  # one body: [frames, arms, N, 2]
        points, ok = points[:, None], ok[:, None]
    for i, frame in enumerate(frames):
        for k in range(points.shape[1]):
            if ok[i, k].all():
                yield k + 1, int(frame), points[i, k, 0]


def floor_of(run: Path, video) -> np.ndarray:
    path = run / FLOOR_FILE
    if path.exists():
        return cv2.imread(str(path), cv2.IMREAD_GRAYSCALE).astype(np.float32)
    return temporal_background(SkeletonParams(), video).raw.astype(np.float32)


def tile(gray, floor, curve, label, polarity: str) -> np.ndarray:
    contrast = cv2.GaussianBlur(floor, (0, 0), 1.5) - cv2.GaussianBlur(gray.astype(np.float32), (0, 0), 1.5)
    contrast = -contrast if polarity == "bright" else contrast
    cx, cy = np.nanmean(curve, axis=0).astype(int)
    h, w = gray.shape
    x0, y0 = min(max(cx - TILE // 2, 0), max(w - TILE, 0)), min(max(cy - TILE // 2, 0), max(h - TILE, 0))
    crop = contrast[y0:y0 + TILE, x0:x0 + TILE]
    crop = np.clip((crop - np.median(crop)) * STRETCH + 40, 0, 255).astype(np.uint8)
    crop = cv2.copyMakeBorder(crop, 0, TILE - crop.shape[0], 0, TILE - crop.shape[1], cv2.BORDER_CONSTANT)
    image = cv2.cvtColor(cv2.resize(crop, None, fx=SCALE, fy=SCALE, interpolation=cv2.INTER_NEAREST),
                         cv2.COLOR_GRAY2BGR)
    at = (curve - [x0, y0]) * SCALE + SCALE / 2
    cv2.polylines(image, [np.round(at).astype(np.int32)], False, (0, 0, 255), 1, cv2.LINE_AA)
    cv2.circle(image, tuple(np.round(at[0]).astype(int)), 3, (0, 255, 0), -1)
    cv2.circle(image, tuple(np.round(at[-1]).astype(int)), 3, (0, 255, 255), -1)
    cv2.putText(image, label, (4, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 200, 255), 1, cv2.LINE_AA)
    return image


def sheets(run: Path, video, out: Path, per_sheet: int = 24, columns: int = 6) -> list[Path]:
    frames = dict(iter(open_frames(video, None, None, "gray")))
    floor = floor_of(run, video)
    with np.load(run / "skeleton.npz") as data:
        several, polarity = data["points"].ndim == 5, json.loads(str(data["params"])).get("polarity", "dark")
    tiles = [tile(frames[f], floor, c, f"a{k} f{f}" if several else f"{f}", polarity) for k, f, c in ok_curves(run)]
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for s in range(0, len(tiles), per_sheet):
        group = tiles[s:s + per_sheet]
        group += [np.zeros_like(group[0])] * (-len(group) % columns)
        rows = [np.hstack(group[r:r + columns]) for r in range(0, len(group), columns)]
        path = out / f"sheet_{s // per_sheet:02d}.png"
        cv2.imwrite(str(path), np.vstack(rows))
        written.append(path)
    return written


def score(run: Path, recording: str, animal: int | None = None) -> dict:
    """The verdicts of AUDIT for the ok curves of ``run`` (a recording's rows; ``animal``: a one-body
    run of that animal, e.g. one larva of a dish inside its include rectangle)."""
    audit = pd.read_csv(AUDIT, keep_default_na=False)
    audit = audit[audit.recording == recording].set_index(["animal", "frame"])
    verdicts = []
    for k, f, curve in ok_curves(run):
        k = animal or k
        row = audit.loc[(k, f)] if (k, f) in audit.index else None
        same = row is not None and max(np.hypot(*(curve[0] - [row.head_x, row.head_y])),
                                       np.hypot(*(curve[-1] - [row.tail_x, row.tail_y]))) <= MOVED
        verdicts.append(row.verdict if same else "not audited")
    counts = pd.Series(verdicts).value_counts().to_dict()
    n = len(verdicts)
    return {"ok curves": n, **counts,
            "short or head off": f"{(counts.get('short', 0) + counts.get('head_off', 0)) / max(n, 1):.1%}"}


def write(run: Path, recording: str) -> None:
    """Add the ok curves of ``run`` to AUDIT as ``whole`` (replacing the recording's rows)."""
    rows = [dict(recording=recording, animal=k, frame=f, head_x=round(float(c[0, 0]), 1),
                 head_y=round(float(c[0, 1]), 1), tail_x=round(float(c[-1, 0]), 1), tail_y=round(float(c[-1, 1]), 1),
                 verdict="whole", note="") for k, f, c in ok_curves(run)]
    old = pd.read_csv(AUDIT, keep_default_na=False) if AUDIT.exists() else pd.DataFrame(columns=list(rows[0]))
    pd.concat([old[old.recording != recording], pd.DataFrame(rows)]).to_csv(AUDIT, index=False)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path, help="a run's output folder (skeleton.npz, floor.png)")
    ap.add_argument("video", help="the video or image folder the run read")
    ap.add_argument("-o", "--out", type=Path, default=Path("/tmp/audit"))
    ap.add_argument("--per-sheet", type=int, default=24)
    ap.add_argument("--score", metavar="RECORDING", help="count the audit's verdicts for this recording instead")
    ap.add_argument("--animal", type=int, help="--score: the run is this animal's alone (its include rectangle)")
    ap.add_argument("--write", metavar="RECORDING", help="add the run's ok curves to the audit as whole")
    args = ap.parse_args()
    if args.score:
        print(score(args.run, args.score, args.animal))
        return
    if args.write:
        write(args.run, args.write)
        return
    for path in sheets(args.run, args.video, args.out, args.per_sheet):
        print(path)


if __name__ == "__main__":
    main()
