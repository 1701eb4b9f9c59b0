"""Issue 30's figures, for ``benchmarks/bench_speed.py --split``: per benchmark video, the whole
command, the per-frame cost (the difference of a long and a short run over the frames between them)
and the start-up (a one-frame run), each beside the decode time of the same frames, for this
checkout and the previous release back to back in the same rounds.

The videos: the two 1,500-frame videos of ``bench_speed`` (one arm, five arms), a 1,500-frame larva
whose faint tail is traced against the floor (the robustness grid's default larva with its tail
faded to a quarter of the head's contrast, ``threshold: auto`` chooses the sensitive mask and
``faint_ends: auto`` traces the tail) and a 1,500-frame tank of three larvae (``animals: auto`` counts
them). The decode time of N frames: a subprocess that reads and converts the first N frames to grey
with OpenCV (as ``sss.io.video`` does), the in-loop time; the per-frame decode is the difference of
the long and the short read over the frames between them, like the command's.
"""
from __future__ import annotations

import os
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

import release
from bench_speed import DECODE_N, timed

#: frames of the short run; the long run is the whole video (1,500 frames)
SHORT = 100
#: label -> (file under the workdir, extra arguments, bar on the per-frame cost in decode times or None)
SPLIT_VIDEOS = {
    "one arm": ("arm1.mp4", ["--arms", "1"], 4.0),
    "five arms": ("star5.mp4", ["--arms", "5"], 6.0),
    "larva, traced tail": ("larva25/video.mp4", [], 5.0),
    "three animals": ("three.mp4", [], None),
}


def labels_named(names: str) -> list[str]:
    """The SPLIT_VIDEOS labels that the comma-separated ``names`` start (a label may hold a comma itself)."""
    wanted = [name.strip() for name in names.split(",") if name.strip()]
    labels = [label for label in SPLIT_VIDEOS if any(label.startswith(name) for name in wanted)]
    if not labels:
        raise SystemExit(f"--videos {names!r} names none of {list(SPLIT_VIDEOS)}")
    return labels


def make_split_videos(workdir: Path, frames: int = 1500) -> None:
    """Write the larva and the three-animal videos under ``workdir`` if missing (the others:
    bench_speed's ``make_video``)."""
    larva = workdir / "larva25" / "video.mp4"
    if not larva.exists():
        from sss.synth.variations.cells import default_recording
        from sss.synth.variations.clip import write_recording

        write_recording(replace(default_recording("larva", frames), container="mp4v", faint=0.25), larva.parent)
    three = workdir / "three.mp4"
    if not three.exists():
        from bench_animals_speed import write_recording as write_scene

        write_scene(three, "tank", 3, 60.0, frames)


def decode_seconds(video: Path, frames: int) -> float:
    """In-loop seconds to read and grey the first ``frames`` frames of ``video`` (a subprocess)."""
    _, _, out = timed([sys.executable, "-c", DECODE_N, str(video), str(frames)], False)
    return float(out.split()[1])


def run_split(workdir: Path, repeat: int, previous: str, labels=None, n_frames: int = 1500):
    """{label: {code: {"one", "short", "long": best wall s}, "decode": {...}}} over ``repeat`` rounds,
    every setting alternated within a round."""
    codes = [("this checkout", None), (f"previous release {previous[:7]}", release.release_src(previous))]
    labels = labels or list(SPLIT_VIDEOS)
    runs = {"one": (0, 1), "short": (0, SHORT), "long": (0, n_frames)}
    best: dict = {label: {"decode": {}, **{code: {} for code, _ in codes}} for label in labels}
    for label in labels:  # numba's on-disk caches filled, the files in the page cache
        name, extra, _ = SPLIT_VIDEOS[label]
        for code, src in codes:
            argv, env = release.sss_command(src)
            timed(argv + ["skeletonize", str(workdir / name), "-o", str(workdir / "split_warm"), "--n-points",
                          "1000", "--no-progress", "--frames", "0:5"] + extra, False, env)
    for round_ in range(repeat):
        for label in labels:
            name, extra, _ = SPLIT_VIDEOS[label]
            video = workdir / name
            for key, (a, b) in runs.items():
                seconds = decode_seconds(video, b)
                kept = best[label]["decode"]
                kept[key] = min(kept.get(key, np.inf), seconds)
                kept.setdefault("rounds", {}).setdefault(round_, {})[key] = seconds
            for key, (a, b) in runs.items():
                for code, src in (codes if round_ % 2 == 0 else codes[::-1]):
                    argv, env = release.sss_command(src)
                    out = workdir / f"split_{label.split(',')[0].replace(' ', '_')}_{key}"
                    wall, cpu, _ = timed(argv + ["skeletonize", str(video), "-o", str(out), "--n-points", "1000",
                                                 "--no-progress", "--frames", f"{a}:{b}"] + extra, False, env)
                    kept = best[label][code]
                    kept[key] = min(kept.get(key, np.inf), wall)
                    kept["cpu_" + key] = min(kept.get("cpu_" + key, np.inf), cpu)
                    kept.setdefault("rounds", {}).setdefault(round_, {}).update({key: wall, "cpu_" + key: cpu})
                    print(dict(video=label, code=code, run=key, wall=round(wall, 3), cpu=round(cpu, 2),
                               load=os.getloadavg()[0]), flush=True)
    return best, [code for code, _ in codes], n_frames


def median_step(r: dict, prefix: str, span: int = 1500 - SHORT) -> float:
    """The median over the rounds of each round's (long - short) / span, s per frame."""
    return float(np.median([(x[prefix + "long"] - x[prefix + "short"]) / span for x in r["rounds"].values()]))


def median_decode(d: dict, span: int = 1500 - SHORT) -> float:
    return float(np.median([(x["long"] - x["short"]) / span for x in d["rounds"].values()]))


def split_table(best, codes, n_frames: int) -> list[str]:
    """Markdown lines: per video and code the three figures beside their decode times."""
    span = n_frames - SHORT
    out = [f"Per video (N = 1000 points, the default `--workers`, {os.cpu_count()} cores), best of the rounds: "
           f"the whole command ({n_frames} frames), the per-frame cost ((wall of the {n_frames}-frame run - wall of "
           f"the {SHORT}-frame run) / {span}) and the start-up (the wall time of a one-frame run, `--frames 0:1`), each "
           "beside the decode of the same frames (OpenCV read + grey, in-loop; per frame: the difference of the "
           f"{n_frames}- and {SHORT}-frame reads over {span}). CPU: the same differences of the commands' user + sys "
           "time (all processes), less affected by other jobs on the shared cores than the wall time. The bests of the "
           "long and the short runs come from different rounds; the last two columns pair each round's own runs "
           "(the median of the rounds' differences).", "",
           "| video | code | whole command s | decode s | x | per frame ms | decode ms/frame | x | bar | "
           "start-up s | decode of 1 frame ms | CPU per frame ms | CPU start-up s | per frame, median of the rounds' "
           "differences: ms, x decode | CPU per frame, median of the rounds' ms |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for label, rows in best.items():
        d = rows["decode"]
        decode_frame = (d["long"] - d["short"]) / span
        bar = SPLIT_VIDEOS[label][2]
        for code in codes:
            r = rows[code]
            per_frame = (r["long"] - r["short"]) / span
            ratio = per_frame / decode_frame
            verdict = "" if bar is None else f"<= {bar:g}x {'met' if ratio <= bar else 'NOT met'}" \
                if code == "this checkout" else "(reported)"
            out.append(f"| {label} | {code} | {r['long']:.2f} | {d['long']:.2f} | {r['long'] / d['long']:.1f} | "
                       f"{1e3 * per_frame:.2f} | {1e3 * decode_frame:.2f} | {ratio:.1f} | {verdict} | "
                       f"{r['one']:.2f} | {1e3 * d['one']:.1f} | {1e3 * (r['cpu_long'] - r['cpu_short']) / span:.2f} | "
                       f"{r['cpu_one']:.2f} | {1e3 * median_step(r, '') :.2f}, "
                       f"{median_step(r, '') / median_decode(d):.1f} | {1e3 * median_step(r, 'cpu_'):.2f} |")
        this, prev = rows[codes[0]], rows[codes[1]]
        out.append(f"| {label} | this / previous | {this['long'] / prev['long']:.2f} | | | "
                   f"{(this['long'] - this['short']) / (prev['long'] - prev['short']):.2f} | | | | "
                   f"{this['one'] / prev['one']:.2f} | | "
                   f"{(this['cpu_long'] - this['cpu_short']) / (prev['cpu_long'] - prev['cpu_short']):.2f} | "
                   f"{this['cpu_one'] / prev['cpu_one']:.2f} | {median_step(this, '') / median_step(prev, ''):.2f} | "
                   f"{median_step(this, 'cpu_') / median_step(prev, 'cpu_'):.2f} |")
    return out
