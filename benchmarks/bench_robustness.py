"""The robustness grid (issue 27): generated recordings with ground truth, crossed with the ways real
recordings differ, each run with the defaults and scored.

Usage: python benchmarks/bench_robustness.py [--quick] [--only PATTERN] [--thresholds auto,hysteresis,otsu,adaptive]
                                             [--jobs 2] [--frames 60] [--out DIR]

Every cell of :func:`sss.synth.variations.grid` is written to a temp folder as a user would have it
(an image folder or a video), run through ``sss.run.skeletonize_video`` with ``SkeletonParams()`` (only
``threshold`` changes, once per method asked for) and scored against its truth
(:func:`sss.synth.variations.score_run`). A line per cell is printed as it finishes. The full run (no
``--quick`` and no ``--only``) writes docs/robustness.md (how the grid is built, the table, the cells
that break issue 27's "Done when"), docs/img/robustness_worst.png (a frame of each of the worst cells
with the truth and the run's curve) and benchmarks/data/robustness.csv (one row per cell and
threshold), and its headline and table into docs/benchmarks.md (the "robustness" section); a partial
run writes the first three files into ``--out`` (default: a new temp folder).
``--quick``: 30 frames per cell.
"""
from __future__ import annotations

import argparse
import csv
import math
import os
import re
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np

from sss.synth import variations as grid_module

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_baseline import update_docs  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
THRESHOLDS = ("auto", "hysteresis", "otsu", "adaptive")
#: cells drawn on the sheet of the worst
WORST = 16
CSV_FIELDS = ["cell", "base", "axis", "value", "threshold", "frames", "frames_in_view", "faint_sigmas",
              "grey_sigmas", "asked_sigmas", "noise", "fraction_ok", "mean_error_px", "ok_but_wrong",
              "wrong_reasons", "swaps", "error", "flags", "breaks", "seconds"]


def _init_worker() -> None:
    """One thread per process: the grid's processes share the cores between them."""
    import cv2

    cv2.setNumThreads(1)


def run_one(cell, workdir: str, thresholds: tuple) -> dict:
    """Generate, run and score one cell in a worker process; the result without the bulky truth arrays
    the main process can rebuild (:func:`sss.synth.variations.truth` is deterministic)."""
    result = grid_module.run_cell(cell, workdir, thresholds)
    noise = result["contrast"]["noise"][result["truth"]["in_view"]]
    result["noise"] = float(np.nanmedian(noise)) if np.isfinite(noise).any() else float("nan")
    del result["truth"], result["contrast"], result["source"]
    return result


def summary_line(result: dict) -> str:
    """One line per cell: its name, the faint part in sigmas, then per threshold ok %, ok-but-wrong,
    swaps and an error mark."""
    parts = [f"{result['cell'].name:<42} {result['faint_sigmas']:6.1f} sd"]
    for threshold, run in result["runs"].items():
        mark = " ERROR" if run["error"] else ""
        parts.append(f"{threshold[:4]} {100 * run['fraction_ok']:5.1f}% w{run['ok_but_wrong']:<3d} "
                     f"s{run['swaps']:<3d}{mark}")
    return " | ".join(parts)


def breaks(result: dict, threshold: str) -> list[str]:
    return grid_module.meets_criteria(result["faint_sigmas"], result["runs"][threshold])


def top_flags(flags: dict, count: int = 3) -> str:
    return ", ".join(f"{why} {n}" for why, n in list(flags.items())[:count])


def rows_of(results: list[dict]) -> list[dict]:
    """The CSV rows: one per cell and threshold."""
    rows = []
    for result in results:
        cell = result["cell"]
        for threshold, run in result["runs"].items():
            rows.append({"cell": cell.name, "base": cell.base, "axis": cell.axis, "value": cell.value,
                         "threshold": threshold, "frames": cell.recording.clip_frames,
                         "frames_in_view": run["frames_in_view"], "faint_sigmas": f"{result['faint_sigmas']:.2f}",
                         "grey_sigmas": f"{result['grey_sigmas']:.2f}",
                         "asked_sigmas": f"{grid_module.asked_sigmas(cell.recording):.2f}",
                         "noise": f"{result['noise']:.2f}", "fraction_ok": f"{run['fraction_ok']:.4f}",
                         "mean_error_px": f"{run['mean_error']:.3f}", "ok_but_wrong": run["ok_but_wrong"],
                         "wrong_reasons": ";".join(f"{k}:{v}" for k, v in run["wrong_reasons"].items()),
                         "swaps": run["swaps"], "error": run["error"],
                         "flags": ";".join(f"{k}:{v}" for k, v in run["flags"].items()),
                         "breaks": "; ".join(breaks(result, threshold)), "seconds": f"{run['seconds']:.2f}"})
    return rows


def write_csv(path: Path, results: list[dict]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, CSV_FIELDS)
        writer.writeheader()
        writer.writerows(rows_of(results))


def _percent(value: float) -> str:
    return "-" if not np.isfinite(value) else f"{100 * value:.0f}"


def _px(value: float) -> str:
    return "-" if not np.isfinite(value) else f"{value:.2f}"


def table_lines(results: list[dict], thresholds: tuple) -> list[str]:
    """The markdown table: a row per cell; the first threshold in full, the others as ok % / ok-but-wrong."""
    first, others = thresholds[0], thresholds[1:]
    head = ["cell", "base", "axis", "value", "faint part, sd", f"{first}: ok %", "mean error px", "ok-but-wrong",
            "swaps"] + [f"{t}: ok % / wrong" for t in others] + ["error"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for result in results:
        cell, run = result["cell"], result["runs"][first]
        sigma = result["faint_sigmas"]
        mark = "" if sigma >= 3 else " (below 3)"
        if cell.recording.colour:
            mark += f" (grey {result['grey_sigmas']:.1f})"
        errors = "; ".join(f"{t}: {r['error']}" for t, r in result["runs"].items() if r["error"])
        cells = [cell.name, cell.base, cell.axis, cell.value or "-", f"{sigma:.1f}{mark}",
                 _percent(run["fraction_ok"]), _px(run["mean_error"]), str(run["ok_but_wrong"]), str(run["swaps"])]
        cells += [f"{_percent(result['runs'][t]['fraction_ok'])} / {result['runs'][t]['ok_but_wrong']}" for t in others]
        cells.append(errors.replace("|", "/") or "-")
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def headline(results: list[dict], thresholds: tuple) -> list[str]:
    """The numbers in a few lines: per threshold, cells that meet the criteria, ok-but-wrong frames and
    cells, swaps, errors."""
    strong = [r for r in results if r["faint_sigmas"] >= 3]
    lines = [f"{len(results)} cells ({sum(r['cell'].recording.clip_frames for r in results)} frames per threshold "
             f"method), {len(strong)} with the faint part >= 3 noise sigmas above the background.", ""]
    for t in thresholds:
        runs = [r["runs"][t] for r in results]
        met = sum(not breaks(r, t) for r in results)
        good = sum(r["runs"][t]["fraction_ok"] >= 0.95 for r in strong)
        lines.append(f"- `{t}`: {met} of {len(results)} cells meet the criteria; {good} of {len(strong)} strong cells "
                     f">= 95 % ok; {sum(x['ok_but_wrong'] for x in runs)} ok-but-wrong frames in "
                     f"{sum(x['ok_but_wrong'] > 0 for x in runs)} cells; {sum(x['swaps'] for x in runs)} swapped "
                     f"frames in {sum(x['swaps'] > 0 for x in runs)} cells; {sum(bool(x['error']) for x in runs)} "
                     "runs stopped with an error.")
    return lines


def breaking_lines(results: list[dict], thresholds: tuple) -> list[str]:
    """A line per cell and threshold that breaks issue 27's "Done when", with the run's top flags and
    what the wrong frames got wrong."""
    lines = []
    for result in results:
        for t in thresholds:
            broken = breaks(result, t)
            if not broken:
                continue
            run = result["runs"][t]
            wrong = ", ".join(f"{k} {v}" for k, v in run["wrong_reasons"].items())
            detail = f"; wrong: {wrong}" if wrong else ""
            flags = top_flags(run["flags"]) or "none"
            lines.append(f"- `{result['cell'].name}` / `{t}` ({result['faint_sigmas']:.1f} sd): {', '.join(broken)}; "
                         f"flags: {flags}{detail}")
    return lines or ["- none"]


def shown_path(path: Path) -> str:
    """A path as the markdown names it: relative to the repository when inside it."""
    try:
        return str(path.resolve().relative_to(REPO))
    except ValueError:
        return str(path)


def write_markdown(path: Path, results: list[dict], thresholds: tuple, scope: str, seconds: float,
                   sheet: Path | None, table: Path) -> None:
    swaps = [f"`{r['cell'].name}` / `{t}` {r['runs'][t]['swaps']}" for r in results for t in thresholds
             if r["runs"][t]["swaps"]]
    text = [
        "# Robustness grid (issue 27)",
        "",
        f"Generated by `python benchmarks/bench_robustness.py` ({scope}; {seconds / 60:.1f} min). Machine-readable: "
        f"`{shown_path(table)}` (one row per cell and threshold method).",
        "",
        "## How the grid is built",
        "",
        "`sss.synth.variations` draws four base bodies, each with a true centreline per frame (head, or the arm's "
        "fixed end, first) and a half-width profile: a **larva** (a head with two dark eyes, a trunk, a tail whose "
        "contrast fades from the head's to `faint` of it over 0.35-0.7 of the length; default half the head's), a "
        "**worm** (uniform width, round ends alike, crawling in its own wavy track), an **eel** (long, slightly "
        "tapered, a travelling wave) and a tapered **arm** whose thick end stays put while it sways and bends. "
        "Free bodies follow their head along a closed path in the frame. Each base's default cell (a clean clip: "
        "noise 3 grey levels, blur 0.8 px, a 10 % light gradient, a plain floor, PNG frames, 60 frames) is "
        "changed one factor at a time (axis, value), plus a few combinations. The silhouettes come from "
        "`sss.synth.render.body_coverage`; the contrast varies along the body and the body is darker on its "
        "midline than at its edges.",
        "",
        "Each cell is written as a user would have it (an image folder of PNG or JPEG, or an MPEG-4 (`mp4v`) / "
        "MJPEG video; this OpenCV build has no H.264 encoder), run with "
        "`skeletonize_video(path, out, SkeletonParams(threshold=T), workers=1)` (nothing else "
        "given: the automatic start, also for the arm) and scored on every frame:",
        "",
        "- **faint part, sd**: the tail's last stretch (0.75-0.95 of the length): its mean contrast against the "
        "floor on the noiseless frame, over the standard deviation of (written frame - noiseless frame) on the "
        "floor, i.e. the camera's noise plus what the encoder, the dither or the interlacing leaves; the median "
        "over the frames with the body in view; for colour the channel where it is largest (the grey level's, "
        "which the run sees, in brackets).",
        "- **ok %**: the frames with the whole body in view that the run reports ok.",
        "- **mean error**: on ok frames that are right, the mean distance of the curve's points to the true "
        "centreline, leaving out two half-widths from each end's extreme point (the round cap, which a skeleton "
        "cannot reach).",
        "- **ok-but-wrong**: ok frames whose curve has a point more than 3 px off the centreline, is shorter than "
        "90 % of the true length, or has an end more than 3 px + the local half-width from the true end; or ok "
        "frames without the whole body in view.",
        "- **swaps**: ok frames whose first (basal) point is nearer the true tail than the true head; for the worm "
        "(ends alike) relative to the run's first ok frame.",
        "- **error**: the run stopped with an exception (its message).",
        "",
        "Issue 27's \"Done when\": every cell whose faint part stands >= 3 noise sigmas out has >= 95 % ok and 0 "
        "ok-but-wrong; no cell stops with an error; cells below 3 sigmas (marked) may be flagged but never "
        "ok-but-wrong; and every `--threshold` choice has 0 ok-but-wrong.",
        "",
        "## Headline",
        "",
        *headline(results, thresholds),
        "",
        "## Table",
        "",
        *table_lines(results, thresholds),
        "",
        "## Cells that break the \"Done when\"",
        "",
        *breaking_lines(results, thresholds),
        "",
        "Head-tail swaps (not a criterion of the issue, but wrong): " + (", ".join(swaps) or "none") + ".",
        "",
    ]
    if sheet is not None:
        text += ["## The worst cells", "",
                 f"![a frame of each of the worst cells]({os.path.relpath(sheet, path.parent)})", "",
                 "One frame per cell: the cells of the default threshold with the most ok-but-wrong frames, then "
                 "the other thresholds', then the default's cells that stand out (>= 3 sd) with the fewest frames "
                 "ok; an ok-but-wrong frame where there is one, else a flagged one. The truth in green (its head "
                 "end a dot), the run's curve in red where the frame is ok, dashed orange where it is flagged (its "
                 "basal end a dot), the frame's flag reasons below.",
                 ""]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(text))


def benchmarks_section(markdown: str) -> str:
    """The section of docs/benchmarks.md a full run writes: the headline and the table of the grid's
    ``markdown`` (docs/robustness.md, which also holds how the grid is built and its worst cells)."""
    lines = markdown.splitlines()
    generated = next(line for line in lines if line.startswith("Generated by"))
    head, table = lines.index("## Headline"), lines.index("## Table")
    end = lines.index('## Cells that break the "Done when"')
    return "\n".join([generated.split(" Machine-readable")[0] + " How the grid is built, the cells that break "
                      "issue 27's \"Done when\" and a sheet of the worst: [robustness.md](robustness.md).", "",
                      *lines[head + 2:table], *lines[table + 2:end]]).rstrip()


def worst_pairs(results: list[dict], thresholds: tuple) -> list[tuple[dict, str]]:
    """The (cell result, threshold) pairs the sheet shows, each cell once: the default threshold's cells
    with the most ok-but-wrong frames (4), the other thresholds' (4), then the default's strong cells
    (faint part >= 3 sd) with the fewest frames ok (8)."""
    default = thresholds[0]
    shown: list = []

    def take(pairs, key, count):
        names = {r["cell"].name for r, _ in shown}
        for result, t in sorted(pairs, key=key, reverse=True):
            if count == 0:
                break
            if result["cell"].name not in names:
                shown.append((result, t))
                names.add(result["cell"].name)
                count -= 1

    wrong = [(r, t) for r in results for t in thresholds if r["runs"][t]["ok_but_wrong"]]
    take([p for p in wrong if p[1] == default], lambda p: p[0]["runs"][p[1]]["ok_but_wrong"], WORST // 4)
    take([p for p in wrong if p[1] != default], lambda p: p[0]["runs"][p[1]]["ok_but_wrong"], WORST // 4)
    short = [(r, default) for r in results if r["faint_sigmas"] >= 3 and r["runs"][default]["fraction_ok"] < 0.95]
    take(short, lambda p: 1 - p[0]["runs"][p[1]]["fraction_ok"], WORST - len(shown))
    return shown


def worst_frame(result: dict, threshold: str, true: dict) -> int:
    """The frame to show: the worst ok-but-wrong frame, else the first flagged frame with the body in
    view, else the middle one."""
    run = result["runs"][threshold]
    if run["wrong_frames"]:
        return int(run["wrong_frames"][len(run["wrong_frames"]) // 2])
    flagged = np.flatnonzero(true["in_view"] & ~run["ok"])
    if len(flagged):
        return int(flagged[len(flagged) // 2])
    return int(np.flatnonzero(true["in_view"])[len(np.flatnonzero(true["in_view"])) // 2])


def draw_sheet(path: Path, results: list[dict], thresholds: tuple) -> Path | None:
    """A sheet of the worst (cell, threshold) pairs (:func:`worst_pairs`): one frame each, cropped to the
    body, the truth and the run's curve drawn. Returns the path, or None when nothing breaks."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    chosen = worst_pairs(results, thresholds)
    if not chosen:
        return None
    cols = 4
    rows = math.ceil(len(chosen) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 4.1 * rows), squeeze=False)
    for ax in axes.flat:
        ax.axis("off")
    for ax, (result, t) in zip(axes.flat, chosen):
        rec = result["cell"].recording
        true = grid_module.truth(rec)
        k = worst_frame(result, t, true)
        image = grid_module.recorded_frame(rec, grid_module.clean_frame(rec, k), k)
        run = result["runs"][t]
        centre = true["centrelines"][k]
        visible = centre if np.isfinite(centre).all() else run["curves"][k]
        H, W = image.shape[:2]
        if np.isfinite(visible).all():
            lo = np.maximum(visible.min(axis=0) - 25, 0).astype(int)
            hi = np.minimum(visible.max(axis=0) + 25, [W - 1, H - 1]).astype(int)
        else:
            lo, hi = np.array([0, 0]), np.array([W - 1, H - 1])
        crop = image[lo[1]:hi[1] + 1, lo[0]:hi[0] + 1]
        ax.imshow(crop[..., ::-1] if crop.ndim == 3 else crop, cmap="gray", vmin=0, vmax=255,
                  extent=(lo[0] - 0.5, hi[0] + 0.5, hi[1] + 0.5, lo[1] - 0.5))
        if np.isfinite(centre).all():
            ax.plot(centre[:, 0], centre[:, 1], "-", color="lime", lw=1.0)
            ax.plot(*centre[0], "o", color="lime", ms=4)
        curve = run["curves"][k]
        if np.isfinite(curve).all():
            colour = "red" if run["ok"][k] else "orange"
            ax.plot(curve[:, 0], curve[:, 1], "--" if not run["ok"][k] else "-", color=colour, lw=1.0)
            ax.plot(*curve[0], "o", color=colour, ms=3)
        status = "ok" if run["ok"][k] else (run["reasons"][k] or "no curve")
        ax.set_title(f"{result['cell'].name} / {t}\nframe {k}, {result['faint_sigmas']:.1f} sd: "
                     f"{', '.join(breaks(result, t))}", fontsize=7)
        ax.text(0.01, -0.02, status[:60], transform=ax.transAxes, fontsize=6, va="top")
        ax.set_xlim(lo[0] - 0.5, hi[0] + 0.5)
        ax.set_ylim(hi[1] + 0.5, lo[1] - 0.5)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def expected_cost(cell) -> float:
    """Relative run time of a cell: its frames times its frame's area (the largest first)."""
    (H, W), _ = grid_module.frame_layout(cell.recording)
    return cell.recording.clip_frames * H * W


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="30 frames per cell")
    ap.add_argument("--only", metavar="PATTERN", help="cells whose name matches this regular expression")
    ap.add_argument("--thresholds", default=",".join(THRESHOLDS), help="comma-separated threshold methods")
    ap.add_argument("--jobs", type=int, default=2, help="parallel processes (default 2)")
    ap.add_argument("--frames", type=int, default=None, help="frames with the body per cell (default 60, quick 30)")
    ap.add_argument("--out", type=Path, default=None,
                    help="where a partial run writes its files (default: a new temp folder)")
    args = ap.parse_args()
    thresholds = tuple(t.strip() for t in args.thresholds.split(",") if t.strip())
    unknown = set(thresholds) - set(THRESHOLDS)
    if unknown:
        sys.exit(f"unknown threshold method(s): {', '.join(sorted(unknown))}; choose from {', '.join(THRESHOLDS)}")
    frames = args.frames or (30 if args.quick else 60)
    cells = grid_module.grid(frames)
    if args.only:
        cells = [c for c in cells if re.search(args.only, c.name)]
        if not cells:
            sys.exit(f"no cell matches {args.only!r}")
    full = not (args.quick or args.only or args.frames) and thresholds == THRESHOLDS
    if full and args.out is None:
        md, sheet, table = REPO / "docs" / "robustness.md", REPO / "docs" / "img" / "robustness_worst.png", \
            REPO / "benchmarks" / "data" / "robustness.csv"
    else:
        out = args.out or Path(tempfile.mkdtemp(prefix="bench_robustness_"))
        md, sheet, table = out / "robustness.md", out / "robustness_worst.png", out / "robustness.csv"
    scope = "the full grid" if full else ", ".join(filter(None, [
        "quick" if args.quick else "", f"only {args.only!r}" if args.only else "", f"{frames} frames"]))
    scope += f", thresholds {', '.join(thresholds)}"
    print(f"{len(cells)} cells, thresholds {', '.join(thresholds)}, {args.jobs} processes", flush=True)
    tick = time.perf_counter()
    results = {}
    with tempfile.TemporaryDirectory(prefix="sss_grid_") as work, \
            ProcessPoolExecutor(max_workers=args.jobs, initializer=_init_worker) as pool:
        futures = {pool.submit(run_one, cell, work, thresholds): cell
                   for cell in sorted(cells, key=expected_cost, reverse=True)}
        for future in as_completed(futures):
            result = future.result()
            results[result["cell"].name] = result
            print(f"[{len(results):3d}/{len(cells)} {time.perf_counter() - tick:6.0f} s] {summary_line(result)}",
                  flush=True)
    ordered = [results[c.name] for c in cells]
    seconds = time.perf_counter() - tick
    write_csv(table, ordered)
    drawn = draw_sheet(sheet, ordered, thresholds)
    write_markdown(md, ordered, thresholds, scope, seconds, drawn, table)
    if full and args.out is None:
        update_docs("robustness", benchmarks_section(md.read_text()))
    print()
    print("\n".join(headline(ordered, thresholds)))
    print(f"\n{seconds:.0f} s; wrote {md}, {table}" + (f", {drawn}" if drawn else ""))


if __name__ == "__main__":
    main()
