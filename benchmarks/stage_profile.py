"""Where a frame's time goes, in CPU time (the thread's own clock: other jobs on shared cores do not
count), for the run's own resolved parameters: per stage of the tracker, ms per frame, and the
start-up of a one-frame command split into its steps.

    python benchmarks/stage_profile.py VIDEO [--arms A] [--frames 300] [--json OUT]

Runs the code on ``sys.path`` (put a release's ``src`` on PYTHONPATH to profile it). The parameters
are resolved as ``sss skeletonize`` resolves them (``threshold: auto``, the faint ends' floor); the
frames are decoded one by one in the timing thread (no read-ahead thread), frame 0 (the automatic
start) left out. Stages that are part of another are indented.
"""
from __future__ import annotations

import argparse
import json
import tempfile
import time

CLOCK = time.thread_time


def stages():
    """[(owner, attribute, label), ...] of the wrapped functions (those this release has)."""
    import sss.backtrack as bt
    import sss.fields as fields
    import sss.segment.segmenter as segmenter
    import sss.track.curves as curves
    import sss.track.faint_end as faint_end
    import sss.track.flags as flags
    import sss.track.second_look as second_look
    import sss.track.tracker as tracker

    return [(segmenter.Segmenter, "segment", "segmentation"),
            (segmenter, "foreground", "  threshold (foreground)"),
            (segmenter, "body_mask", "  components, holes (body_mask)"),
            (tracker, "distance_field", "distance field D"),
            (tracker.Tracker, "_basal_source", "basal point"),
            (curves, "travel_time", "travel time T"),
            (fields, "travel_time_fmm", "  the compiled march (sss.fmm)"),
            (tracker, "extend_outside", "extend T outside"),
            (tracker, "track_tips", "tips"),
            (bt, "descend", "backtrack (RK2 descent)"),
            (bt, "refine_end", "tip refinement (ridge)"),
            (tracker, "smooth_curve", "curve (smooth, cubic, resample)"),
            (tracker, "end_on_axis", "head end on the axis"),
            (tracker, "end_between_eyes", "head end between the eyes"),
            (tracker, "continue_tip", "faint tail traced (continue_tip)"),
            (tracker, "misses_faint_end", "faint tail checked (misses_faint_end)"),
            (flags, "faint_extensions", "lenient check (faint_extensions)"),
            (flags, "faint_extension", "  hysteresis.faint_extension"),
            (second_look.SecondLook, "state", "second look: state copies"),
            (faint_end.FaintFloor, "extend", "  FaintFloor.extend (blur, trace)")]


def profile(video, arms, frames):
    from sss.io.video import open_frames
    from sss.params import SkeletonParams
    from sss.run.choice import resolve
    from sss.run.sequential import one_opencv_thread
    from sss.run.temporal import resolve_faint_ends
    from sss.track.tracker import Tracker

    one_opencv_thread()
    params = SkeletonParams(n_points=1000, **({"arms": arms} if arms else {}))
    params, notes, background = resolve(video, params)
    with tempfile.TemporaryDirectory() as tmp:
        params, notes = resolve_faint_ends(video, params, notes, tmp)
        totals, originals, order = {}, [], []
        for owner, attr, label in stages():
            fn = getattr(owner, attr, None)
            if fn is None:
                continue
            originals.append((owner, attr, fn))
            order.append(label)

            def timed(*a, _fn=fn, _label=label, **k):
                t = CLOCK()
                try:
                    return _fn(*a, **k)
                finally:
                    totals[_label] = totals.get(_label, 0.0) + CLOCK() - t
            static = isinstance(getattr(owner, "__dict__", {}).get(attr), staticmethod)
            setattr(owner, attr, staticmethod(timed) if static else timed)
        try:
            tracker = Tracker(params, background=background)
            source = iter(open_frames(video, frames=(0, frames)))
            decode = track = 0.0
            n = 0
            while True:
                t0 = CLOCK()
                item = next(source, None)
                t1 = CLOCK()
                if item is None:
                    break
                tracker(item[1], item[0])
                t2 = CLOCK()
                if item[0] == 0:
                    totals.clear()
                    continue
                decode, track, n = decode + t1 - t0, track + t2 - t1, n + 1
        finally:
            for owner, attr, fn in originals[::-1]:
                static = isinstance(getattr(owner, "__dict__", {}).get(attr), staticmethod)
                setattr(owner, attr, staticmethod(fn) if static else fn)
    top = [k for k in order if not k.startswith("  ")]
    rows = {"decode (read + grey, this thread)": decode, "tracker, all": track}
    rows.update({k: totals.get(k, 0.0) for k in order})
    rows["rest of the tracker"] = track - sum(totals.get(k, 0.0) for k in top)
    return {k: 1e3 * v / max(n, 1) for k, v in rows.items()}, dict(threshold=str(params.threshold),
                                                                    faint_ends=str(params.faint_ends), frames=n)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("video")
    ap.add_argument("--arms", type=int, default=0)
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--json")
    args = ap.parse_args()
    rows, info = profile(args.video, args.arms, args.frames)
    print(info)
    for k, v in rows.items():
        print(f"{k:45s} {v:7.3f} ms")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"rows": rows, "info": info}, f)


if __name__ == "__main__":
    main()
