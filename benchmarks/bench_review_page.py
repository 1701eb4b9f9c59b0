"""How fast the review page of a long run opens (issue 31's bar: a 100,000-frame run's page opens in
under 3 s, its frames loaded when shown).

1. Builds a run of ``--frames`` frames (default 100,000) directly, with the skeleton file writer
   (``sss.io.skeleton_file.save_skeleton``; a real skeletonize of that length is too slow): one arm of
   ``--points`` points (default 200), an S-shaped body swimming across a 640 x 480 frame, a flagged
   stretch of 4 frames every 1,000 (a few ``tip_jump``), frames.csv beside it.
2. Writes the review page as ``sss review`` does (``sss.review.find_stretches`` and
   ``sss.review_page.write_page``), its frame images drawn by a stand-in for the video (the body on a
   grey floor; a 100,000-frame video file would take longer to write than to review), and times it.
3. Opens ``review/index.html`` from disk (file://) in headless Chromium (Debian's ``chromium`` driven by
   Playwright), ``--repeat`` times, each in a fresh browser: the time from ``goto`` to the first frame
   drawn whole (curves and image; the page sets ``window.sssFirstDrawn``, ms since navigation start),
   and the time to show a frame far away (End: a chunk of curves and an image not loaded yet).

    python benchmarks/bench_review_page.py [--workdir /tmp/sss_bench_review_page] [--frames 100000]
        [--points 200] [--repeat 3] [--write-docs]

``--write-docs`` writes the figures into docs/benchmarks.md (section "review_page").
"""
from __future__ import annotations

import argparse
import csv
import shutil
import sys
import time
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from sss.io.output import CSV_COLUMNS  # noqa: E402
from sss.io.skeleton_file import save_skeleton  # noqa: E402
from sss.review import Run, find_stretches  # noqa: E402
from sss.review_page import write_page  # noqa: E402

W, H = 640, 480


def body(k: int, n_points: int) -> np.ndarray:
    """[n_points, 2]: the S-shaped midline of frame k, swimming across the frame and back."""
    s = np.linspace(0, 1, n_points)
    x0 = 120 + 200 * (0.5 - 0.5 * np.cos(2 * np.pi * k / 5000))
    return np.stack([x0 + 300 * s, 240 + 60 * np.sin(2 * np.pi * (1.5 * s - k / 50))], axis=1)


def build_run(folder: Path, frames: int, n_points: int) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    points = np.empty((frames, 1, n_points, 2), np.float32)
    for k in range(frames):
        points[k, 0] = body(k, n_points)
    flagged = {k: ("tip_jump" if (k // 1000) % 5 == 0 else "low_contrast")
               for start in range(500, frames, 1000) for k in range(start, min(start + 4, frames))}
    ok = np.array([[k not in flagged] for k in range(frames)])
    basal, tips = points[:, 0, 0], points[:, :, -1]
    params = {"arms": 1, "n_points": n_points, "source": None, "roi": None, "channel": "gray",
              "note": "synthetic run of benchmarks/bench_review_page.py"}
    save_skeleton(folder / "skeleton.npz", points, basal, tips, ok, np.arange(frames), 25.0, params)
    with open(folder / "frames.csv", "w", newline="") as f:
        table = csv.writer(f)
        table.writerow(CSV_COLUMNS)
        for k in range(frames):
            table.writerow([k, 1, "flagged" if k in flagged else "ok", flagged.get(k, ""), "330.0", 6000,
                            *np.round(basal[k], 2), *np.round(tips[k, 0], 2), "1.0"])


class DrawnFrames:
    """A stand-in for the video (``sss.plots.review_sheet.open_source``): the body drawn on a grey floor."""

    path = Path("synthetic")

    def __init__(self, n_points: int):
        self.n_points = n_points

    def stream(self, indices):
        for k in indices:
            gray = np.full((H, W), 190, np.uint8)
            cv2.polylines(gray, [np.round(body(k, self.n_points)).astype(np.int32)], False, 60, 14, cv2.LINE_AA)
            yield k, gray


def open_times(page_path: Path, repeat: int) -> list[dict]:
    from playwright.sync_api import sync_playwright

    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        raise SystemExit("no chromium on PATH (Debian: apt-get install chromium)")
    out = []
    with sync_playwright() as p:
        for _ in range(repeat):
            browser = p.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
            page = browser.new_page(viewport={"width": 1200, "height": 800})
            t0 = time.perf_counter()
            page.goto(page_path.as_uri())
            page.wait_for_function("window.sssFirstDrawn !== undefined", timeout=60_000)
            wall = time.perf_counter() - t0
            first = page.evaluate("window.sssFirstDrawn") / 1000
            last = page.evaluate("sssPage.frame()")
            t1 = time.perf_counter()
            page.keyboard.press("End")
            page.wait_for_function(f"window.sssShown !== {last} && window.sssShown === sssPage.frame()")
            far = time.perf_counter() - t1
            out.append({"goto_to_first_frame_s": wall, "first_frame_since_navigation_s": first, "far_frame_s": far})
            browser.close()
    return out


def size_mb(path: Path) -> float:
    return sum(f.stat().st_size for f in path.rglob("*") if f.is_file()) / 1e6 if path.is_dir() else path.stat().st_size / 1e6


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workdir", default="/tmp/sss_bench_review_page")
    ap.add_argument("--frames", type=int, default=100_000)
    ap.add_argument("--points", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--write-docs", action="store_true", help="write the figures into docs/benchmarks.md")
    args = ap.parse_args()
    run_dir = Path(args.workdir) / f"run_{args.frames}"
    t = time.perf_counter()
    if not (run_dir / "frames.csv").exists():
        build_run(run_dir, args.frames, args.points)
        print(f"built the run in {time.perf_counter() - t:.1f} s: {run_dir}")
    tick = time.perf_counter()
    run = Run.load(run_dir)
    stretches = find_stretches(run)
    page = write_page(run_dir / "review", run, stretches, DrawnFrames(args.points), run_dir)
    written = (f"review page written in {time.perf_counter() - tick:.1f} s ({len(stretches)} stretches): index.html "
               f"{size_mb(page):.2f} MB, curves/ {size_mb(page.parent / 'curves'):.1f} MB, frames/ "
               f"{len(list((page.parent / 'frames').glob('*.jpg')))} images {size_mb(page.parent / 'frames'):.1f} MB")
    print(written)
    times = open_times(page, args.repeat)
    for k, row in enumerate(times, 1):
        print(f"open {k}: goto -> first frame drawn {row['goto_to_first_frame_s']:.2f} s (since navigation start "
              f"{row['first_frame_since_navigation_s']:.2f} s); a far frame (End) drawn in {row['far_frame_s']:.2f} s")
    best = min(r["goto_to_first_frame_s"] for r in times)
    worst = max(r["goto_to_first_frame_s"] for r in times)
    summary = (f"{args.frames} frames: the review page opens (first frame drawn) in {best:.2f}-{worst:.2f} s "
               f"over {len(times)} opens in headless Chromium; a far frame (End) drawn in "
               f"{min(r['far_frame_s'] for r in times):.2f}-{max(r['far_frame_s'] for r in times):.2f} s")
    print(summary)
    if args.write_docs:
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        from bench_baseline import update_docs
        update_docs("review_page", f"Generated by `python benchmarks/bench_review_page.py` on {time.strftime('%Y-%m-%d')} "
                                   f"(issue 31's bar: under 3 s): {summary}. The {written}.")


if __name__ == "__main__":
    main()
