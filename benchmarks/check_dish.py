"""The three larvae of ../shared/realdata/zebrafish_dish with several animals (issue 19): ok fraction
per animal, identity on every frame, the reference frames (ends within 2x the reading's uncertainty,
length within 10 %), and a sheet of frames spread over the video with each animal's curve and number.

    PYTHONPATH=src python benchmarks/check_dish.py [--animals 3|auto] [--sheet /tmp/dish_sheet.png]
        [-- extra sss skeletonize options]

It runs with the defaults (``threshold: auto`` chooses the segmentation that holds the faint tails).
"""
from __future__ import annotations

import argparse
import ast
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np
import pandas as pd

from sss.io.skeleton_file import load_animals
from sss.io.video import open_frames
from sss.params import SkeletonParams
from sss.plots.animals import draw_animals, sheet
from sss.run import skeletonize_video
from sss.run.arena import find_run_arena

ROOT = Path(__file__).resolve().parents[1]
DISH = ROOT.parent / "shared" / "realdata" / "zebrafish_dish"


def references() -> pd.DataFrame:
    table = pd.read_csv(ROOT / "tests" / "data" / "real_references.csv")
    table = table[table.recording.str.startswith("zebrafish_dish/")].copy()
    table["larva"] = table.recording.str.extract(r"larva(\d)").astype(int)[0]
    return table


def evaluate(data: dict, table: pd.DataFrame) -> dict:
    """Per reference row: which animal is nearest (identity), ok, end errors and the length ratio."""
    rows = []
    points, ok, frame = data["points"], data["ok"], list(data["frame"])
    for r in table.itertuples():
        k = frame.index(int(r.frame))
        head, tail = np.array([r.head_x, r.head_y]), np.array([r.tail_x, r.tail_y])
        mid = (head + tail) / 2
        centres = np.nanmean(points[k, :, 0], axis=1)  # [animals, 2], NaN when flagged
        distance = np.hypot(*(centres - mid).T)
        nearest = int(np.nanargmin(distance)) + 1 if np.isfinite(distance).any() else 0
        curve = points[k, r.larva - 1, 0].astype(float)
        good = bool(ok[k, r.larva - 1].all())
        row = dict(larva=r.larva, frame=r.frame, ok=good, nearest=nearest, tolerance=2 * r.uncertainty_px)
        if np.isfinite(curve).all():
            row.update(head_px=float(np.hypot(*(curve[0] - head))), tail_px=float(np.hypot(*(curve[-1] - tail))),
                       length=float(np.hypot(*np.diff(curve, axis=0).T).sum() / r.length_px))
        rows.append(row)
    return pd.DataFrame(rows)


def identity_over_time(data: dict) -> int:
    """Frames on which an ok animal's centre lies closer to another animal's last ok centre than to its
    own (a swap): the frame rate is high against the larvae's speed, so a swap shows as a jump."""
    points, ok = data["points"], data["ok"]
    last = np.full((points.shape[1], 2), np.nan)
    swaps = 0
    for k in range(len(points)):
        centres = np.nanmean(points[k, :, 0], axis=1)
        for a in range(points.shape[1]):
            if not ok[k, a].all() or not np.isfinite(last[a]).all():
                continue
            d = np.hypot(*(last - centres[a]).T)
            if np.nanargmin(d) != a:
                swaps += 1
        for a in range(points.shape[1]):
            if ok[k, a].all():
                last[a] = centres[a]
    return swaps


def draw_sheet(data, arena, path, cells=9, crop=None):
    frames = np.linspace(0, len(data["frame"]) - 1, cells).round().astype(int)
    images = []
    for k in frames:
        index = int(data["frame"][k])
        gray = next(iter(open_frames(DISH, None, (index, index + 1))))[1]
        image = draw_animals(gray, arena, data["points"][k], data["ok"][k], label=f"frame {index}")
        if crop:
            x0, y0, x1, y1 = crop
            image = image[y0:y1, x0:x1]
        images.append(cv2.resize(image, (image.shape[1] // 2, image.shape[0] // 2), interpolation=cv2.INTER_AREA))
    cv2.imwrite(str(path), sheet(images, 3))


def draw_references(data, table, path, half=72, zoom=2):
    """A sheet of crops, one per reference row: the reference midline (green, its tail end a dot) and
    the run's curve of that larva (red when ok, yellow when flagged), on the frame itself."""
    frame = list(data["frame"])
    tiles = []
    for r in table.itertuples():
        k = frame.index(int(r.frame))
        gray = next(iter(open_frames(DISH, None, (int(r.frame), int(r.frame) + 1))))[1]
        cx, cy = int((r.head_x + r.tail_x) / 2), int((r.head_y + r.tail_y) / 2)
        x0, y0 = max(cx - half, 0), max(cy - half, 0)
        tile = cv2.cvtColor(gray[y0:y0 + 2 * half, x0:x0 + 2 * half], cv2.COLOR_GRAY2BGR)
        tile = cv2.resize(tile, None, fx=zoom, fy=zoom, interpolation=cv2.INTER_CUBIC)
        to_px = lambda pts: np.round((np.asarray(pts, float) - [x0, y0]) * zoom).astype(np.int32)  # noqa: E731
        ref = [tuple(map(float, p.split())) for p in r.midline.split(";")]
        cv2.polylines(tile, [to_px(ref)], False, (0, 200, 0), 1, cv2.LINE_AA)
        cv2.circle(tile, tuple(int(v) for v in to_px([[r.tail_x, r.tail_y]])[0]), 3, (0, 200, 0), -1)
        curve = data["points"][k, r.larva - 1, 0]
        if np.isfinite(curve).all():
            colour = (0, 0, 255) if data["ok"][k, r.larva - 1].all() else (0, 220, 255)
            cv2.polylines(tile, [to_px(curve)], False, colour, 1, cv2.LINE_AA)
        cv2.putText(tile, f"larva {r.larva} frame {r.frame}", (4, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 255), 1)
        tiles.append(tile)
    cv2.imwrite(str(path), sheet(tiles, 5))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--animals", default="3")
    ap.add_argument("--sheet", default="/tmp/dish_sheet.png")
    ap.add_argument("--out", default=None)
    ap.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE",
                    help="parameters other than the defaults (a Python literal each), e.g. background='median'")
    args = ap.parse_args()
    animals = args.animals if args.animals == "auto" else int(args.animals)
    params = SkeletonParams(animals=animals, **{k: ast.literal_eval(v) for k, v in (a.split("=", 1) for a in args.set)})
    out = Path(args.out or tempfile.mkdtemp(prefix="dish_"))
    tick = time.perf_counter()
    npz = skeletonize_video(DISH, out, params, progress=False)
    seconds = time.perf_counter() - tick
    data = load_animals(npz)
    n = data["points"].shape[1]
    ok = data["ok"].all(axis=2)
    print(f"animals: {n} ({args.animals}); {seconds:.1f} s for {len(ok)} frames")
    used = data.get("params") or {}
    if "segmentation" in used:
        print(f"  segmentation: {used['segmentation']['chosen']} (threshold {used.get('threshold')}, "
              f"background {used.get('background')}, presmooth {used.get('presmooth')})")
    for a in range(n):
        print(f"  animal {a + 1}: {ok[:, a].mean():.1%} ok")
    print(f"  all animal-frames: {ok.mean():.1%} ok; identity jumps between ok frames: {identity_over_time(data)}")
    table = evaluate(data, references())
    pd.set_option("display.width", 160)
    print(table.round(2).to_string(index=False))
    right = table[table.ok]
    within = (right.head_px <= right.tolerance) & (right.tail_px <= right.tolerance) & ((right.length - 1).abs() <= 0.1)
    print(f"reference frames: {len(table)}, ok {len(right)}, right {int(within.sum())}, "
          f"identity = reference larva on {int((table.nearest == table.larva).sum())}")
    arena = find_run_arena(params, DISH, open_frames(DISH))
    draw_sheet(data, arena, args.sheet)
    crops = Path(args.sheet).with_name(Path(args.sheet).stem + "_references.png")
    draw_references(data, references(), crops)
    print(f"wrote {args.sheet}, {crops} ({out})")


if __name__ == "__main__":
    main()
