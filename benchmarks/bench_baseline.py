"""The skeletonizer against the natural alternative (scikit-image skeletonize + skan's longest path).

Both methods see the same rendered frames of the moving shapes of ``sss.synth.shapes`` (straight,
arc, s_shape, spiral, star) and, optionally, the synthetic dead trout (``sss synth dead_trout``).
Per method: mean and 99th-percentile distance to the true centreline (``shapes.curve_errors``:
points farther than one tip radius from the tip; for one arm, also farther than the basal half-width
plus 1 px from the basal end, as in bench_accuracy's automatic mode), length coverage (curve length /
true centreline length), frames per second of the per-frame work (segmentation included, decoding
and rendering not), frames without a result, and the points a user sets by hand.

The baseline's paths are pixel centres; "skimage+smooth" is the same path through the
skeletonizer's own curve step (eq. 5 moving average, K=4, cubic resampling to 1000 points). For the
star the baseline has no arm identity: its five paths are matched to the true arms by the Hungarian
assignment on the tip distance, using the ground truth (a help the skeletonizer does not get);
"order changes" counts frames whose path order maps to the true arms differently from the previous frame.

    python benchmarks/bench_baseline.py [--frames 300] [--trout] [--write-docs]
"""
from __future__ import annotations

import argparse
import re
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.optimize import linear_sum_assignment

from sss.baseline import skimage_arms, smoothed
from sss.curve import curve_length
from sss.params import SkeletonParams
from sss.segment import body_mask, foreground
from sss.synth import shapes
from sss.track import Tracker

DOCS = Path(__file__).resolve().parents[1] / "docs" / "benchmarks.md"
METHODS = ("sss", "skimage", "skimage+smooth")


class Tally:
    def __init__(self):
        self.errors, self.coverage, self.seconds, self.missing, self.frames, self.order_changes = \
            [], [], 0.0, 0, 0, 0
        self.last_order = None

    def add(self, curves, arms, exclude, seconds):
        """``curves``: list matched to ``arms`` (None where missing)."""
        self.frames += 1
        self.seconds += seconds
        for curve, (centreline, radius) in zip(curves, arms):
            if curve is None or not np.isfinite(curve).all():
                self.missing += 1
                continue
            self.errors.append(shapes.curve_errors(curve, centreline, radius, exclude))
            self.coverage.append(curve_length(curve) / curve_length(centreline))

    def row(self):
        e = np.concatenate(self.errors) if self.errors else np.array([np.nan])
        cov = np.array(self.coverage) if self.coverage else np.array([np.nan])
        return dict(mean=e.mean(), p99=np.percentile(e, 99), cov=cov.mean(), cov_min=cov.min(),
                    fps=self.frames / self.seconds, missing=self.missing, order=self.order_changes)


def baseline_frame(gray, n_arms, truth_arms, polarity):
    """Segmentation as the skeletonizer's (Otsu, fixed polarity, largest component) + skimage/skan."""
    start = time.perf_counter()
    fg, _ = foreground(gray, "otsu", polarity, None)
    seg = body_mask(fg, None, min_area=50)
    curves = None if seg is None else skimage_arms(seg.mask, n_arms)
    seconds = time.perf_counter() - start
    if curves is None:
        return [None] * n_arms, seconds, None
    curves = [c + np.array(seg.box[:2], float) for c in curves]
    order = np.arange(n_arms)
    if n_arms > 1:  # no arm identity: match to the truth by tip distance (uses the ground truth)
        tips = np.array([shapes.extreme_point(*a) for a in truth_arms])
        ends = np.array([c[-1] for c in curves])
        cost = np.hypot(*(ends[:, None] - tips[None]).transpose(2, 0, 1))
        rows, cols = linear_sum_assignment(cost)
        matched = [None] * n_arms
        for r, c in zip(rows, cols):
            matched[c] = curves[r]
        curves, order = matched, cols
    return curves, seconds, tuple(order)


def run_frames(frames, truth, n_arms, params, exclude, tallies, polarity="dark"):
    """Feed (gray, arms) pairs to both methods, accumulating into ``tallies`` {method: Tally}."""
    from sss.io.tracks import read_track

    track = read_track(params.basal_track) if params.resolved_mode() == "track" else None
    tracker = Tracker(params, track)
    for i, (gray, arms) in enumerate(zip(frames, truth)):
        start = time.perf_counter()
        result = tracker(gray, i)
        seconds = time.perf_counter() - start
        ours = [c if ok else None for c, ok in zip(result.points, result.ok)]
        tallies["sss"].add(ours, arms, exclude, seconds)
        curves, seconds, order = baseline_frame(gray, n_arms, arms, polarity)
        tallies["skimage"].add(curves, arms, exclude, seconds)
        t = tallies["skimage"]
        if order is not None and t.last_order is not None and order != t.last_order:
            t.order_changes += 1
        if order is not None:
            t.last_order = order
        start = time.perf_counter()
        smooth = [None if c is None else smoothed(c) for c in curves]
        tallies["skimage+smooth"].add(smooth, arms, exclude, seconds + time.perf_counter() - start)


def shape_case(name, n_frames, seed=0):
    rng = np.random.default_rng(seed)
    make = shapes.SHAPES[name]
    truth = [make(2 * np.pi * i / max(n_frames, 1)) for i in range(n_frames)]
    frames = (shapes.render(arms, rng) for arms in truth)
    n_arms = len(truth[0])
    exclude = truth[0][0][1][0] + 1.0 if n_arms == 1 else 0.0
    return frames, truth, n_arms, SkeletonParams(arms=n_arms), exclude


def trout_cases(workdir):
    """The synthetic dead trout: (label, frames, truth, params, exclude) for ours with the annotated
    head track (the paper's way) and with the automatic start."""
    import json

    from sss.io.video import open_frames

    from sss.synth import generate

    generate("dead_trout", workdir, seed=0)
    meta = json.loads((Path(workdir) / "meta.json").read_text())
    with np.load(Path(workdir) / "truth.npz") as t:
        lines, radius = t["centerlines"], t["radius"]
    frames = [g for _, g in open_frames(Path(workdir) / meta["video"])]
    truth = [[(lines[i, 0].astype(float), radius[i, 0].astype(float))] for i in range(len(frames))]
    exclude = float(radius[0, 0, 0]) + 1.0
    given = dict(meta["skeletonize"], basal_track=str(Path(workdir) / meta["skeletonize"]["basal_track"]))
    return [("dead trout (head track)", frames, truth, SkeletonParams.from_dict(given), exclude,
             f"{len(frames)} (head track)"),
            ("dead trout (auto)", frames, truth, SkeletonParams(arms=1, polarity="dark", epsilon=15.0), exclude, "0")]


def table(rows):
    head = ("| case | method | mean err px | p99 err px | length coverage (mean, min) | frames/s | "
            "arm-frames without result | points set by hand |\n|---|---|---|---|---|---|---|---|")
    lines = [head]
    for case, method, r, hand in rows:
        lines.append(f"| {case} | {method} | {r['mean']:.3f} | {r['p99']:.3f} | {r['cov']:.3f}, "
                     f"{r['cov_min']:.3f} | {r['fps']:.0f} | {r['missing']} | {hand} |")
    return "\n".join(lines)


def update_docs(section: str, text: str, path: Path = DOCS) -> None:
    """Replace the block between ``<!-- section:start -->`` and ``<!-- section:end -->`` (or append it)."""
    block = f"<!-- {section}:start -->\n{text}\n<!-- {section}:end -->"
    old = path.read_text() if path.exists() else "# Benchmarks\n"
    pattern = re.compile(rf"<!-- {section}:start -->.*?<!-- {section}:end -->", re.S)
    new = pattern.sub(lambda _: block, old) if pattern.search(old) else old.rstrip() + "\n\n" + block + "\n"
    path.write_text(new)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=300, help="frames per moving shape sequence")
    ap.add_argument("--shapes", nargs="*", default=list(shapes.SHAPES))
    ap.add_argument("--trout", action="store_true", help="also the synthetic dead trout (178 frames)")
    ap.add_argument("--write-docs", action="store_true", help=f"write the table into {DOCS}")
    args = ap.parse_args()
    rows, notes = [], []
    warm = shape_case("star", 2)  # compile numba code (ours and skan's) before any timing
    run_frames(*warm, {m: Tally() for m in METHODS})
    for name in args.shapes:
        frames, truth, n_arms, params, exclude = shape_case(name, args.frames)
        tallies = {m: Tally() for m in METHODS}
        run_frames(frames, truth, n_arms, params, exclude, tallies)
        label = f"{name} ({n_arms} arms)" if n_arms > 1 else name
        for m in METHODS:
            hand = "0" if m == "sss" or n_arms == 1 else "0 (no arm identity)"
            rows.append((label, m, tallies[m].row(), hand))
        if n_arms > 1:
            notes.append(f"{name}: the baseline's path order changed in {tallies['skimage'].order_changes} "
                         f"of {args.frames - 1} frame transitions")
        print(table(rows[-3:]).splitlines()[-3:], flush=True)
    if args.trout:
        with tempfile.TemporaryDirectory() as tmp:
            for label, frames, truth, params, exclude, hand in trout_cases(tmp):
                tallies = {m: Tally() for m in METHODS}
                run_frames(frames, truth, 1, params, exclude, tallies)
                rows.append((label, "sss", tallies["sss"].row(), hand))
                if label.endswith("(auto)"):
                    rows += [(label.replace(" (auto)", ""), m, tallies[m].row(), "0") for m in METHODS[1:]]
    text = table(rows)
    text += "\n\n" + "\n".join(f"- {n}" for n in notes) if notes else ""
    print()
    print(text)
    if args.write_docs:
        update_docs("baseline", f"Command: `python benchmarks/bench_baseline.py --frames {args.frames}"
                    f"{' --trout' if args.trout else ''} --write-docs`\n\n{text}")


if __name__ == "__main__":
    main()
