"""The ``sss`` command: skeletonize a video, generate a synthetic case study, reconstruct 3D."""
from __future__ import annotations

import argparse
import os
import sys

from .errors import InputError


def _frame_range(text: str):
    try:
        start, stop = text.split(":")
        return (int(start) if start else None, int(stop) if stop else None)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected START:STOP (e.g. 0:500), got {text!r}") from None


def _threshold(text: str):
    if text in ("otsu", "triangle"):
        return text
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a grey level, 'otsu' or 'triangle', got {text!r}") from None


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="sss", description="Soft Skeleton Solver")
    sub = parser.add_subparsers(dest="command", required=True)

    sk = sub.add_parser("skeletonize", help="skeletal curves of every frame of a video",
                        description="Extract the skeletal curve of each arm from every frame. Writes "
                                    "skeleton.npz, frames.csv and preview.png to OUTDIR.")
    sk.add_argument("input", help="video file, image folder, multi-page TIFF or image")
    sk.add_argument("-o", "--outdir", required=True)
    sk.add_argument("--arms", type=int, default=1, help="number of arms (curves) N")
    sk.add_argument("--basal", type=float, nargs=2, metavar=("X", "Y"), help="first-frame basal point")
    sk.add_argument("--tip", type=float, nargs=2, metavar=("X", "Y"), action="append",
                    help="first-frame tip point (once per arm)")
    sk.add_argument("--basal-mode", default="auto",
                    choices=["auto", "end", "max-distance", "fixed-row", "fixed-column", "track"])
    sk.add_argument("--basal-track", help="CSV frame,x,y of the annotated basal point")
    sk.add_argument("--threshold", type=_threshold, default="otsu", help="grey level, 'otsu' or 'triangle'")
    sk.add_argument("--polarity", default="auto", choices=["auto", "dark", "bright"])
    sk.add_argument("--background", default="none", choices=["none", "median", "mog2"])
    sk.add_argument("--alpha", type=float, default=0.5, help="speed convexity (eq. 1)")
    sk.add_argument("--delta", type=float, default=0.5, help="backtracking step, px")
    sk.add_argument("--smooth", type=int, default=4, help="moving-average half-width K (eq. 5)")
    sk.add_argument("--smooth-ends", default="reflect", choices=["reflect", "clamp"],
                    help="moving average at the curve's ends: reflect (keeps the end points) or clamp (eq. 5 as printed)")
    sk.add_argument("--n-points", type=int, default=1000, help="points per curve N_dim")
    sk.add_argument("--epsilon", type=float, default=20.0, help="search radius, px")
    sk.add_argument("--frames", type=_frame_range, help="frame range START:STOP")
    sk.add_argument("--roi", type=int, nargs=4, metavar=("X", "Y", "W", "H"), help="region of interest")
    sk.add_argument("--channel", default="gray", choices=["gray", "blue", "green", "red"])
    sk.add_argument("--workers", type=int, default=None,
                    help="parallel processes for long videos (default: the CPU cores available, at most 4)")
    sk.add_argument("--no-progress", action="store_true", help="hide the progress bar")

    sy = sub.add_parser("synth", help="generate a synthetic case study with ground truth")
    sy.add_argument("case", help="dead_trout, brittle_star, hydra, soft_arm or stereo_arm")
    sy.add_argument("-o", "--outdir", required=True)
    sy.add_argument("--frames", type=int, help="number of frames (default: the paper's)")
    sy.add_argument("--seed", type=int, default=0)
    sy.add_argument("--quick", action="store_true", help="a short, small version (seconds)")

    st = sub.add_parser("stereo", help="3D skeletons from a front and a side view")
    st.add_argument("front", help="sss skeletonize output of the front camera")
    st.add_argument("side", help="sss skeletonize output of the side camera")
    st.add_argument("-o", "--outdir", required=True)
    st.add_argument("--n-points", type=int, default=1000)
    return parser


def _skeletonize(args) -> None:
    from .skeletonize import SkeletonParams, skeletonize_video

    params = SkeletonParams(
        arms=args.arms, basal=tuple(args.basal) if args.basal else None,
        tips=[tuple(t) for t in args.tip] if args.tip else None, basal_mode=args.basal_mode,
        basal_track=args.basal_track, threshold=args.threshold, polarity=args.polarity,
        background=args.background, alpha=args.alpha, delta=args.delta, smooth=args.smooth,
        smooth_ends=args.smooth_ends,
        n_points=args.n_points, epsilon=args.epsilon, frames=args.frames,
        roi=tuple(args.roi) if args.roi else None, channel=args.channel)
    workers = args.workers if args.workers is not None else min(4, len(os.sched_getaffinity(0)))
    path = skeletonize_video(args.input, args.outdir, params, progress=not args.no_progress, workers=workers)
    _summary(path)


def _summary(path) -> None:
    import numpy as np

    with np.load(path) as data:
        ok = data["ok"]
    print(f"{path}: {ok.shape[0]} frames x {ok.shape[1]} arm(s), {ok.mean():.1%} ok "
          f"(flagged frames and reasons in frames.csv)")


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    try:
        if args.command == "skeletonize":
            _skeletonize(args)
        elif args.command == "synth":
            from .synth import generate
            generate(args.case, args.outdir, n_frames=args.frames, seed=args.seed, quick=args.quick)
            print(f"wrote {args.case} to {args.outdir}")
        elif args.command == "stereo":
            from .stereo import run
            run(args.front, args.side, args.outdir, n_points=args.n_points)
            print(f"wrote {args.outdir}/skeleton3d.npz")
    except InputError as exc:
        print(f"sss: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("sss: interrupted (results so far are written)", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
