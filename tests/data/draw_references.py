"""Check sheets for the by-eye reference frames (real_references.csv and new_real_references.csv): each
referenced frame cropped around the body, zoomed, with the midline polyline (green), the head (red) and
the tail (blue).

    python tests/data/draw_references.py [--out DIR] [--zoom 4] [RECORDING_PREFIX ...]

e.g. ``python tests/data/draw_references.py zebrafish_dish zebrafish_larva`` writes
DIR/zebrafish_dish.png and DIR/zebrafish_larva.png (default DIR: /tmp/sss_reference_sheets; the sheets
are a few MB, too big for the repository). A recording ``zebrafish_dish/larva1`` reads its frames from
``../shared/realdata/zebrafish_dish``; ``planaria_dish/worm1`` from ``planaria_dish/flatworms_example.mp4``.
The grey is stretched around the frame's median (display only; over a narrower range for the faint
planarians).
"""
from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import numpy as np
import pandas as pd

HERE = Path(__file__).resolve().parent
REAL = HERE.parents[2] / "shared" / "realdata"
FOLDERS = ("zebrafish_dish", "zebrafish_larva", "headfixed_larva", "drosophila_chambers")  # frame i is NNN.png
#: recordings named by their folder whose frames are in one video file in it (one animal: folder/animalK)
VIDEOS = {"planaria_dish": "planaria_dish/flatworms_example.mp4"}
#: display stretch (grey below the crop's median, range) per recording folder; default (110, 135)
STRETCH = {"planaria_dish": (30, 38)}
TABLES = ("real_references.csv", "new_real_references.csv")


def read_frame(recording: str, frame: int) -> np.ndarray:
    folder = recording.split("/")[0]
    if folder in FOLDERS:
        return cv2.imread(str(REAL / folder / f"{frame:03d}.png"), cv2.IMREAD_GRAYSCALE)
    cap = cv2.VideoCapture(str(REAL / VIDEOS.get(folder, recording)))
    cap.set(cv2.CAP_PROP_POS_FRAMES, frame)
    ok, image = cap.read()
    if not ok:
        raise RuntimeError(f"{recording}: frame {frame} not read")
    return cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)


def panel(row, zoom: int, margin: int = 15) -> np.ndarray:
    image = read_frame(row.recording, int(row.frame)).astype(np.float32)
    points = np.array([[float(v) for v in p.split()] for p in row.midline.split(";")])
    x0, y0 = np.maximum(np.floor(points.min(0) - margin).astype(int), 0)
    x1, y1 = np.minimum(np.ceil(points.max(0) + margin).astype(int), [image.shape[1] - 1, image.shape[0] - 1])
    crop = cv2.GaussianBlur(image, (0, 0), 1.0)[y0:y1 + 1, x0:x1 + 1]
    median = float(np.median(crop))
    below, span = STRETCH.get(row.recording.split("/")[0], (110, 135))
    crop = np.clip((crop - (median - below)) / span * 255, 0, 255).astype(np.uint8)
    big = cv2.cvtColor(cv2.resize(crop, None, fx=zoom, fy=zoom, interpolation=cv2.INTER_NEAREST), cv2.COLOR_GRAY2BGR)

    def px(p):  # pixel centres at integers
        return int(round((p[0] - x0 + 0.5) * zoom)), int(round((p[1] - y0 + 0.5) * zoom))
    for a, b in zip(points[:-1], points[1:]):
        cv2.line(big, px(a), px(b), (0, 190, 0), 1, cv2.LINE_AA)
    for p in points[1:-1]:
        cv2.circle(big, px(p), 2, (0, 190, 0), -1)
    cv2.circle(big, px(points[0]), 4, (0, 0, 255), 1)   # head: red
    cv2.circle(big, px(points[-1]), 4, (255, 0, 0), 1)  # tail: blue
    label = f"{row.recording} f{int(row.frame)}  L={row.length_px:g}  +-{row.uncertainty_px:g}"
    cv2.rectangle(big, (0, 0), (big.shape[1], 14), (255, 255, 255), -1)
    cv2.putText(big, label, (2, 11), cv2.FONT_HERSHEY_PLAIN, 0.8, (0, 0, 0), 1)
    cv2.putText(big, f"x {x0}..{x1}  y {y0}..{y1}", (2, big.shape[0] - 4), cv2.FONT_HERSHEY_PLAIN, 0.8, (0, 0, 200), 1)
    return big


def sheet(rows: pd.DataFrame, zoom: int, columns: int = 5) -> np.ndarray:
    panels = [panel(r, zoom) for r in rows.itertuples()]
    h = max(p.shape[0] for p in panels)
    w = max(p.shape[1] for p in panels)
    cells = [cv2.copyMakeBorder(p, 0, h - p.shape[0] + 4, 0, w - p.shape[1] + 4, cv2.BORDER_CONSTANT, value=(80, 80, 80))
             for p in panels]
    cells += [np.full_like(cells[0], 80)] * (-len(cells) % columns)
    return np.vstack([np.hstack(cells[i:i + columns]) for i in range(0, len(cells), columns)])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("prefixes", nargs="*", default=["zebrafish_dish", "zebrafish_larva"])
    parser.add_argument("--out", type=Path, default=Path("/tmp/sss_reference_sheets"))
    parser.add_argument("--zoom", type=int, default=4)
    args = parser.parse_args(argv)
    table = pd.concat([pd.read_csv(HERE / name) for name in TABLES if (HERE / name).exists()], ignore_index=True)
    args.out.mkdir(parents=True, exist_ok=True)
    for prefix in args.prefixes:
        rows = table[(table.recording == prefix) | table.recording.str.startswith(prefix + "/")]
        if rows.empty:
            raise SystemExit(f"no reference rows for {prefix}")
        path = args.out / (prefix.replace("/", "_") + ".png")
        cv2.imwrite(str(path), sheet(rows.sort_values(["recording", "frame"]), args.zoom))
        print(path, f"{len(rows)} frames")


if __name__ == "__main__":
    main()
