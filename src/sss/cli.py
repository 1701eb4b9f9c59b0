"""The ``sss`` command: skeletonize a video, generate a synthetic case study, reconstruct 3D."""
from __future__ import annotations

import argparse
import os
import signal
import sys
import threading

from .errors import InputError


def _frame_range(text: str):
    try:
        start, stop = text.split(":")
        return (int(start) if start else None, int(stop) if stop else None)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected START:STOP (e.g. 0:500), got {text!r}") from None


def _threshold(text: str):
    from .params import THRESHOLDS

    if text in THRESHOLDS:
        return text
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a grey level or one of {', '.join(THRESHOLDS)}, got {text!r}") \
            from None


def _animals(text: str):
    if text == "auto":
        return text
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of animals or auto, got {text!r}") from None


def _hsv_range(values):
    """[h, s, v, h, s, v] -> {"lower": [h, s, v], "upper": [h, s, v]}."""
    return None if values is None else {"lower": values[:3], "upper": values[3:]}


def _regions(groups):
    """--include/--exclude values: 4 numbers a rectangle x y w h, 6 or more a polygon x1 y1 x2 y2 ..."""
    if not groups:
        return None
    regions = []
    for values in groups:
        if len(values) == 4:
            regions.append(list(values))
        elif len(values) >= 6 and len(values) % 2 == 0:
            regions.append([list(values[i:i + 2]) for i in range(0, len(values), 2)])
        else:
            raise InputError(f"a region is X Y W H (a rectangle) or X1 Y1 X2 Y2 X3 Y3 ... (a polygon), "
                             f"got {len(values)} numbers: {' '.join(f'{v:g}' for v in values)}")
    return regions


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="sss", description="Soft Skeleton Solver")
    sub = parser.add_subparsers(dest="command", required=True)

    sk = sub.add_parser("skeletonize", help="skeletal curves of every frame of a video",
                        description="Extract the skeletal curve of each arm from every frame. Writes "
                                    "skeleton.npz, frames.csv and preview.png to OUTDIR.")
    sk.add_argument("input", help="video file, image folder, multi-page TIFF or image")
    sk.add_argument("-o", "--outdir", required=True)
    add_skeleton_options(sk)
    sk.add_argument("--workers", type=int, default=None,
                    help="parallel processes for long videos (default: the CPU cores available, at most 4)")
    sk.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    sk.add_argument("--corrections", metavar="FILE",
                    help="YAML corrections to apply: flip: [a, b], restart: {frame: N, basal: [x, y], tips: "
                         "[[x, y], ...]}, drop: [a, b] (docs/howto/corrections.md; sss review writes them)")

    sy = sub.add_parser("synth", help="generate a synthetic case study with ground truth")
    sy.add_argument("case", help="dead_trout, brittle_star, hydra, soft_arm, stereo_arm or swimmers")
    sy.add_argument("-o", "--outdir", required=True)
    sy.add_argument("--frames", type=int, help="number of frames (default: the paper's)")
    sy.add_argument("--seed", type=int, default=0)
    sy.add_argument("--quick", action="store_true", help="a short, small version (seconds)")

    ex = sub.add_parser("export", help="a skeleton as DeepLabCut, SLEAP, NWB or movement keypoint tracks",
                        description="Write SKELETON.npz as keypoints p000.. (basal to tip) per arm; "
                                    "flagged frames are NaN with confidence 0 (docs/formats.md, Exports).")
    ex.add_argument("skeleton", help="skeleton.npz of sss skeletonize")
    ex.add_argument("--to", required=True, choices=["dlc", "sleap", "nwb", "movement"], dest="format")
    ex.add_argument("-o", "--output", required=True, help="output file (its suffix is the format's own)")
    ex.add_argument("--points", type=int, help="keypoints per curve, equally spaced (default: all)")

    ins = sub.add_parser("inspect", help="contact sheet of the segmentation methods on a few frames",
                         description="Skeletonize about 6 frames spread over the input with each segmentation "
                                     "method (or each --thresholds value) and write DIR/inspect.png (one row per "
                                     "method) and DIR/inspect.csv; the top line recommends settings.")
    ins.add_argument("input", help="video file, image folder, multi-page TIFF or image")
    ins.add_argument("-o", "--outdir", default=".", help="output directory (default: the current one)")
    add_skeleton_options(ins)
    ins.add_argument("--thresholds", type=_threshold, nargs="+", metavar="T",
                     help="one row per threshold (grey levels or method names) instead of one per method")
    ins.add_argument("--columns", type=int, default=6, help="frames spread over the input (default 6)")
    ins.add_argument("--cell-size", type=int, default=320, help="long side of each cell, px (default 320)")
    ins.add_argument("--zoom", action="store_true", help="show in each column only the part of the frame "
                                                         "that holds the bodies found (small animals)")

    rv = sub.add_parser("review", help="a sheet per stretch of a run to look at, with the corrections that fix it",
                        description="Find the stretches of a run a user should look at (flagged runs, jumps, "
                                    "contacts, swapped head and tail) and write one PNG each (frames before, in "
                                    "and after, curves drawn, the corrections line that fixes it), index.md, "
                                    "index.csv, corrections.yaml and the review page index.html (open it in a "
                                    "browser: scrub, flip, drop, restart) into OUTDIR/review (or -o).")
    rv.add_argument("run", metavar="OUTDIR", help="the output folder of sss skeletonize (skeleton.npz, frames.csv)")
    rv.add_argument("-o", "--outdir", default=None, help="where to write the review (default OUTDIR/review)")
    rv.add_argument("--video", help="the video, if not where skeleton.npz params['source'] says")
    rv.add_argument("--limit", type=int, default=20, help="stretches drawn, the longest (default 20)")
    rv.add_argument("--gap", type=int, default=2, help="flagged runs at most this many frames apart: one stretch (default 2)")
    rv.add_argument("--serve", type=int, nargs="?", const=0, metavar="PORT", help="then serve the page on "
                    "127.0.0.1 (PORT, default any free one): every frame decoded when shown, corrections saved")

    st = sub.add_parser("stereo", help="3D skeletons from a front and a side view")
    st.add_argument("front", help="sss skeletonize output of the front camera")
    st.add_argument("side", help="sss skeletonize output of the side camera")
    st.add_argument("-o", "--outdir", required=True)
    st.add_argument("--n-points", type=int, default=1000)
    return parser


def add_skeleton_options(parser) -> None:
    """The SkeletonParams options (unset ones keep the library's defaults: sss.params)."""
    sk = parser
    sk.add_argument("--arms", type=int, help="number of arms (curves) N (default 1)")
    sk.add_argument("--basal", type=float, nargs=2, metavar=("X", "Y"), help="first-frame basal point")
    sk.add_argument("--tip", type=float, nargs=2, metavar=("X", "Y"), action="append",
                    help="first-frame tip point (once per arm)")
    sk.add_argument("--basal-mode", choices=["auto", "end", "max-distance", "fixed-row", "fixed-column", "track"])
    sk.add_argument("--basal-track", help="annotated basal point: CSV frame,x,y, DeepLabCut CSV/H5 or SLEAP "
                                          "analysis HDF5")
    sk.add_argument("--track-point", help="keypoint of a DeepLabCut/SLEAP basal track (e.g. snout)")
    sk.add_argument("--track-min-confidence", type=float,
                    help="track entries below this confidence count as missing (default 0.5)")
    sk.add_argument("--threshold", type=_threshold,
                    help="auto (chosen per video: hysteresis, or adaptive where it misses part of the body), "
                         "a grey level, otsu, triangle, hysteresis (faint parts kept) or adaptive (uneven "
                         "light); default auto")
    sk.add_argument("--noise-sigmas", type=float,
                    help="hysteresis/adaptive: noise standard deviations a faint body pixel stands out by (default 3)")
    sk.add_argument("--adaptive-block", type=int, help="adaptive: local window side, px, odd (default 51)")
    sk.add_argument("--presmooth", type=float, help="Gaussian blur of the frame before segmentation, px (default 0)")
    sk.add_argument("--polarity", choices=["auto", "dark", "bright"])
    sk.add_argument("--background", help="none, median, mog2, temporal (a brightness percentile over time, for animals "
                    "that rest), light (the floor's uneven light alone) or a background image file (default none)")
    sk.add_argument("--colour-range", type=int, nargs=6, metavar=("H", "S", "V", "H2", "S2", "V2"),
                    help="the body is the pixels in this OpenCV HSV range (H 0-179), instead of a threshold")
    sk.add_argument("--remove-colour", type=int, nargs=6, metavar=("H", "S", "V", "H2", "S2", "V2"),
                    help="inpaint the pixels in this HSV range (an overlay drawn on the video) first")
    sk.add_argument("--include", type=float, nargs="+", action="append", metavar="N",
                    help="only here may the body be: X Y W H (rectangle) or X1 Y1 X2 Y2 X3 Y3 ... (polygon); repeatable")
    sk.add_argument("--exclude", type=float, nargs="+", action="append", metavar="N",
                    help="never body (text, a dish rim): X Y W H or a polygon, as --include; repeatable")
    sk.add_argument("--opening", type=int, help="morphological opening size, px (removes thinner parts, e.g. fins)")
    sk.add_argument("--closing", type=int, help="morphological closing size, px (bridges narrower gaps)")
    sk.add_argument("--masks", help="video, image folder or TIFF of binary masks (one per frame) to use "
                                    "instead of the segmentation")
    sk.add_argument("--alpha", type=float, help="speed convexity (eq. 1; default 0.5)")
    sk.add_argument("--delta", type=float, help="backtracking step, px (default 0.5)")
    sk.add_argument("--smooth", type=int, help="moving-average half-width K (eq. 5; default 4)")
    sk.add_argument("--smooth-ends", choices=["reflect", "clamp"],
                    help="moving average at the curve's ends: reflect (keeps the end points; default) or clamp "
                         "(eq. 5 as printed)")
    sk.add_argument("--n-points", type=int, help="points per curve N_dim (default 1000)")
    sk.add_argument("--epsilon", type=float,
                    help="search radius, px (default 20, at most half the body's length surveyed over the recording)")
    sk.add_argument("--frames", type=_frame_range, help="frame range START:STOP")
    sk.add_argument("--roi", type=int, nargs=4, metavar=("X", "Y", "W", "H"),
                    help="region of interest, px; every coordinate in and out (--basal, --tip, the basal track, "
                         "regions, skeleton.npz, frames.csv) is then relative to its top-left corner (X, Y)")
    sk.add_argument("--channel", choices=["auto", "gray", "blue", "green", "red"])
    sk.add_argument("--animals", type=_animals,
                    help="number of animals (each with --arms curves), or auto: counted on frames spread over the "
                         "recording, several when the count is certain, else one (default auto)")
    sk.add_argument("--arena", choices=["auto", "find", "none"],
                    help="the dish, wells or tank the animals live in: auto (found; for one body only a dark-walled "
                         "dish, tank or wells count), find, none")
    sk.add_argument("--faint-ends", metavar="auto|floor|off|IMAGE",
                    help="continue the tail along its faint end, traced against the floor seen through the animals: "
                         "auto (when --threshold auto finds faint body; default), floor (always), off, or an image "
                         "of the empty floor")


def skeleton_params(args):
    """SkeletonParams from the options of :func:`add_skeleton_options` that were given."""
    from .params import SkeletonParams

    given = {
        "arms": args.arms, "basal": tuple(args.basal) if args.basal else None,
        "tips": [tuple(t) for t in args.tip] if args.tip else None, "basal_mode": args.basal_mode,
        "basal_track": args.basal_track, "track_point": args.track_point,
        "track_min_confidence": args.track_min_confidence, "threshold": args.threshold,
        "noise_sigmas": args.noise_sigmas, "adaptive_block": args.adaptive_block, "presmooth": args.presmooth, "polarity": args.polarity,
        "background": args.background, "colour_range": _hsv_range(args.colour_range),
        "remove_colour": _hsv_range(args.remove_colour), "include": _regions(args.include),
        "exclude": _regions(args.exclude), "opening": args.opening, "closing": args.closing,
        "masks": args.masks, "alpha": args.alpha, "delta": args.delta, "smooth": args.smooth,
        "smooth_ends": args.smooth_ends, "n_points": args.n_points, "epsilon": args.epsilon,
        "frames": args.frames, "roi": tuple(args.roi) if args.roi else None, "channel": args.channel,
        "animals": getattr(args, "animals", None), "arena": getattr(args, "arena", None),
        "faint_ends": getattr(args, "faint_ends", None),
    }
    return SkeletonParams.from_dict({k: v for k, v in given.items() if v is not None})


def _skeletonize(args) -> None:
    params = skeleton_params(args)
    if not args.corrections:  # the start's sample decoded in a thread while the library loads
        from .io import prefetch

        prefetch.start(args.input, params)
    from .run import skeletonize_video

    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers must be 1 or more (1: no parallel processes), got {args.workers}")
    workers = args.workers if args.workers is not None else min(4, len(os.sched_getaffinity(0)))
    if args.corrections:
        from .run import skeletonize_corrected
        from .track.corrections import load_corrections

        path = skeletonize_corrected(args.input, args.outdir, params, load_corrections(args.corrections),
                                     progress=not args.no_progress, workers=workers)
    else:
        path = skeletonize_video(args.input, args.outdir, params, progress=not args.no_progress, workers=workers)
    from .summary import print_summary

    print_summary(path)


#: longest file name (bytes) on Linux, macOS and Windows file systems
NAME_MAX = 255


def _check_outdir(outdir, source=None) -> None:
    """Fail before any work when ``outdir`` cannot become a writable directory, or when it is the
    input image folder (the next run would read the preview.png written there as a frame; a folder
    inside the input folder is fine, since only the folder's own files are frames)."""
    from pathlib import Path

    path = Path(outdir).absolute()
    for part in path.parts:
        if len(os.fsencode(part)) > NAME_MAX:
            raise InputError(f"output directory name {part[:40]}... is {len(os.fsencode(part))} bytes long, "
                             f"over the file system's limit of {NAME_MAX}; choose a shorter -o")
    existing = path
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise InputError(f"output directory {outdir}: {existing} is a file, not a directory; choose another -o")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise InputError(f"output directory {outdir}: cannot write in {existing} (read-only or no permission); "
                         "choose another -o")
    if source is not None and Path(source).is_dir() and path.resolve() == Path(source).resolve():
        raise InputError(f"output directory {outdir} is the input image folder: its preview.png would be read "
                         "as a frame by the next run; choose another -o (a subfolder is fine)")


def _os_error_message(exc: OSError, outdir) -> str:
    """One line for a file-system failure (a full disk, a directory that turned read-only, ...),
    saying what is kept when part of a run was written."""
    from pathlib import Path

    line = f"{exc.strerror or exc}: {exc.filename or outdir}"
    table = Path(outdir or ".") / "frames.csv"
    if outdir and table.is_file() and table.stat().st_size:
        line += f"; the frames done before it are kept in {table}"
    return line


def _interrupt(signum, frame):
    raise KeyboardInterrupt(signal.Signals(signum).name)


def _caused_by_interrupt(exc: BaseException) -> bool:
    """A KeyboardInterrupt is among the causes of ``exc``."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False


def _interrupted(args) -> int:
    """Exit code 130, and one line saying where the frames done are."""
    done = f"; the frames done so far are in {args.outdir}/skeleton.npz (complete: false)" \
        if args.command == "skeletonize" else ""
    print(f"sss: interrupted{done}", file=sys.stderr)
    return 130


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    # SIGTERM (kill, a job scheduler) stops a run like Ctrl-C: the frames computed are written
    in_main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _interrupt) if in_main else None
    try:
        if getattr(args, "outdir", None) is not None:
            _check_outdir(args.outdir, getattr(args, "input", None))
        if args.command == "skeletonize":
            _skeletonize(args)
        elif args.command == "synth":
            from .synth import generate
            generate(args.case, args.outdir, n_frames=args.frames, seed=args.seed, quick=args.quick)
            print(f"wrote {args.case} to {args.outdir}")
        elif args.command == "export":
            from .io.export import export
            print("wrote " + ", ".join(map(str, export(args.skeleton, args.format, args.output, args.points))))
        elif args.command == "inspect":
            from .inspect import inspect_video
            png, table, _, line = inspect_video(args.input, args.outdir, skeleton_params(args), args.thresholds,
                                                args.columns, args.cell_size, args.zoom)
            print(f"{line}\nwrote {png} and {table}")
        elif args.command == "review":
            from .review_page.serve import review_command
            review_command(args)
        elif args.command == "stereo":
            from .stereo import run
            run(args.front, args.side, args.outdir, n_points=args.n_points)
            print(f"wrote {args.outdir}/skeleton3d.npz")
    except InputError as exc:
        print(f"sss: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # the file system refused: no space left, no permission, ...
        print(f"sss: error: {_os_error_message(exc, getattr(args, 'outdir', None))}", file=sys.stderr)
        return 2
    except Exception as exc:  # Ctrl-C or SIGTERM inside compiled code comes out wrapped (numba: a SystemError)
        if not _caused_by_interrupt(exc):
            raise
        return _interrupted(args)
    except KeyboardInterrupt:
        return _interrupted(args)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    return 0


if __name__ == "__main__":
    sys.exit(main())
