"""Accuracy of the skeletonizer on tapered tubes along known curves (issue 2's bar).

For each shape: mean and 99th-percentile distance from the extracted curve to the true centreline
(points farther than one tip radius from the tip), and the tip's distance to the silhouette's
extreme point, for the automatic start and for given first-frame points (the paper's way).
Moving sequences of ``--frames`` frames count arm identity swaps and unflagged failures.

    python benchmarks/bench_accuracy.py [--frames 300]
"""
from __future__ import annotations

import argparse

import numpy as np

from sss.params import SkeletonParams
from sss.synth import shapes
from sss.track import Tracker


def evaluate_frame(result, arms, exclude_start):
    """Per arm: curve-point errors [k] (px) and the tip's distance to the extreme point (px)."""
    errors, tip_errors = [], []
    for curve, tip, (centreline, radius) in zip(result.points, result.tips, arms):
        errors.append(shapes.curve_errors(curve, centreline, radius, exclude_start)
                      if np.isfinite(curve).all() else np.array([np.inf]))
        tip_errors.append(float(np.hypot(*(tip - shapes.extreme_point(centreline, radius)))))
    return errors, np.array(tip_errors)


def params_for(name, arms, automatic, **options):
    n = len(arms)
    if automatic:
        return SkeletonParams(arms=n, **options)
    return SkeletonParams(arms=n, basal=tuple(arms[0][0][0]), tips=[tuple(a[0][-1]) for a in arms],
                          basal_mode="max-distance", **options)


def run_sequence(name, frames, automatic, seed=0, **options):
    """Skeletonize a moving sequence; returns errors, tip errors, swaps, unflagged failures, flagged."""
    rng = np.random.default_rng(seed)
    make = shapes.SHAPES[name]
    first = make(0.0)
    tracker = Tracker(params_for(name, first, automatic, **options))
    all_err, all_tip, swaps, bad, flagged = [], [], 0, 0, 0
    # in the automatic mode the basal end's cap is part of the curve: leave one radius there out
    exclude = first[0][1][0] * 1.0 + 1 if (automatic and len(first) == 1) else 0.0
    for i in range(frames):
        arms = make(2 * np.pi * i / max(frames, 1))
        result = tracker(shapes.render(arms, rng), i)
        errors, tip_err = evaluate_frame(result, arms, exclude)
        truth_tips = np.array([shapes.extreme_point(*a) for a in arms])
        nearest = np.argmin(np.hypot(*(result.tips[:, None] - truth_tips[None]).transpose(2, 0, 1)), axis=1)
        swaps += int(np.any(nearest != np.arange(len(arms))))
        failed = (tip_err > 3.0) | np.array([e.max() > 3.0 for e in errors])
        bad += int(np.sum(failed & result.ok))
        flagged += int(np.sum(~result.ok))
        all_err += [e for e, ok in zip(errors, result.ok) if ok]
        all_tip += list(tip_err[result.ok])
    return np.concatenate(all_err), np.array(all_tip), swaps, bad, flagged


def _threshold(text):
    try:
        return float(text)
    except ValueError:
        return text


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--threshold", help="segmentation method (default: the library's default)")
    args = ap.parse_args()
    options = {"threshold": _threshold(args.threshold)} if args.threshold else {}
    print(f"{'shape':10s} {'start':9s} {'mean px':>8s} {'p99 px':>8s} {'tip max px':>10s} "
          f"{'swaps':>6s} {'unflagged bad':>13s} {'flagged':>8s}   ({args.frames} frames each)")
    for name in shapes.SHAPES:
        for automatic in (False, True):
            err, tip, swaps, bad, flagged = run_sequence(name, args.frames, automatic, **options)
            print(f"{name:10s} {'auto' if automatic else 'given':9s} {err.mean():8.3f} "
                  f"{np.percentile(err, 99):8.3f} {tip.max():10.3f} {swaps:6d} {bad:13d} {flagged:8d}")


if __name__ == "__main__":
    main()
