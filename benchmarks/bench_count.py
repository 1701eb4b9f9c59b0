"""How many animals the defaults find (issue 28's count): generated recordings of 1-14 larvae in every
kind of arena, each run with no options at all.

Usage: python benchmarks/bench_count.py [--frames 30] [--jobs 2] [--write-docs]

Each recording is :func:`sss.synth.several.scene`: ``count`` larvae of ``length`` px circling in their
own cells, in an open floor, a dish in a dark frame, a tank with dark walls or a plate with one well
per animal; "touching" variants send the first two across each other mid-way, and a few are drawn
noisier, blurrier, with a fainter body (LOOKS, the robustness grid's variations) or lit unevenly by
a lamp. It is written as a PNG folder and run through ``sss.run.skeletonize_video`` with
``SkeletonParams()`` (``animals: auto``), one worker; the table gives the count found, whether the
run judged it certain, the counts on the 16 frames it was judged on, the share of animal-frames
reported ok, and the run scored against the generator's truth (:func:`sss.synth.animal_scoring.score_animals`): the share of true animal-frames
outside contacts an ok right curve lies on, the ok curves that are wrong (on no animal, or wrong
against the one they lie on), those head to tail, and the identity switches (outside contacts / at
them), with a summary against issue 28's "Done when". ``--write-docs`` writes the table into
docs/benchmarks.md (section "count").
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np

from sss.io.skeleton_file import load_animals
from sss.params import SkeletonParams
from sss.run import skeletonize_video
from sss.synth.animal_scoring import scene_truth, score_animals
from sss.synth.several import ARENAS, STYLE, scene

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_baseline import update_docs  # noqa: E402

#: the looks crossed with a few of the recordings (what :func:`scene` is given): the default, the
#: robustness grid's noisier, blurrier and lower-contrast variations, and a lamp above the frame whose
#: light falls by 60 % across the floor and lights a patch of the outside near it
LOOKS = {"plain": {}, "noise 12": {"style": replace(STYLE, noise_sigma=12.0)},
         "blur 2.5": {"style": replace(STYLE, blur_sigma=2.5)},
         "contrast 0.3": {"style": replace(STYLE, body=STYLE.background - 0.3 * (STYLE.background - STYLE.body))},
         "lamp 0.6": {"lamp": 0.6}}
CASES = [(arena, count, length, False, "plain") for arena in ARENAS for count in (1, 3, 6, 14)
         for length in (40.0, 100.0)] + \
        [(arena, count, 60.0, True, "plain") for arena in ("open", "dish", "tank") for count in (2, 3, 6)] + \
        [(arena, count, 60.0, False, look) for arena, count in (("open", 6), ("dish", 3), ("wells", 6), ("tank", 1))
         for look in LOOKS if look != "plain"] + [("wells", 14, 40.0, False, "lamp 0.6")]


def run_case(case, frames: int, workdir: str) -> dict:
    """Write and run one recording; its row of the table."""
    cv2.setNumThreads(1)
    arena, count, length, touching, look = case
    folder = Path(workdir) / f"{arena}_{count}_{int(length)}_{'touch' if touching else 'apart'}_{look}"
    (folder / "clip").mkdir(parents=True)
    images, truth = scene(arena, count, length, frames, touching=touching, **LOOKS[look])
    for k, image in enumerate(images):
        cv2.imwrite(str(folder / "clip" / f"{k:03d}.png"), image)
    tick = time.perf_counter()
    try:
        npz = skeletonize_video(folder / "clip", folder / "run", SkeletonParams(), progress=False, preview=False)
    except Exception as error:  # a stopped run is a result: none of its animal-frames ok
        nothing = score_animals(np.zeros((frames, 0, 2, 2)), np.zeros((frames, 0), bool),
                                scene_truth(arena, count, length, frames, touching))
        return {"case": case, "truth": truth, "error": f"{type(error).__name__}: {error}"[:200],
                "score": _counts(nothing)}
    seconds = time.perf_counter() - tick
    with np.load(npz) as data:
        used = json.loads(str(data["params"]))
    run = load_animals(npz)
    ok = run["ok"][:, :, 0]
    score = score_animals(run["points"][:, :, 0], ok, scene_truth(arena, count, length, frames, touching),
                          run["frame"])
    counted = used.get("animals_counted", {})
    return {"case": case, "truth": truth, "found": int(used["animals"]), "certain": counted.get("certain"),
            "per_frame": counted.get("per_frame", []), "ok": float(ok.mean()), "error": "", "score": _counts(score),
            "seconds": seconds}


def _counts(score: dict) -> dict:
    """:func:`score_animals`' counts, without its lists of frames (a row of the table)."""
    return {key: value for key, value in score.items() if not isinstance(value, list)}


def table(rows) -> str:
    lines = ["| arena | animals | length px | touching | look | found | certain | per-frame counts | ok % | "
             "ok % outside contacts | ok but wrong | head to tail ok | switches outside / at contacts | |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        arena, count, length, touching, look = r["case"]
        if r["error"]:
            lines.append(f"| {arena} | {count} | {length:g} | {'yes' if touching else 'no'} | {look} | - | - | - | - | "
                         f"- | - | - | - | stopped: {r['error']} |")
            continue
        s = r["score"]
        at = s["switches"] - s["switches_outside"]
        why = ", ".join(f"{what} {n}" for what, n in s["wrong_reasons"].items())
        scored = f"{100 * s['fraction_ok_outside']:.0f} | {s['ok_but_wrong']}{f' ({why})' if why else ''} | " \
                 f"{s['head_to_tail']} | " \
                 f"{s['switches_outside']} / {at} ({s['contacts']} contacts)"
        counts = r["per_frame"]
        spread = f"{min(counts)}-{max(counts)}" if counts and min(counts) != max(counts) else \
            (str(counts[0]) if counts else "wells")
        right = "right" if r["found"] == count else "WRONG"
        lines.append(f"| {arena} | {count} | {length:g} | {'yes' if touching else 'no'} | {look} | {r['found']} | "
                     f"{'yes' if r['certain'] else 'no'} | {spread} | {100 * r['ok']:.0f} | {scored} | {right} |")
    return "\n".join(lines)


def summary(rows) -> str:
    """The grid against issue 28's "Done when": the count right on >= 95 % of the videos; >= 95 % of
    animal-frames ok outside contacts; 0 ok-but-wrong; 0 head-tail swaps reported ok; 0 identity
    switches outside contacts and <= 1 per 10 contacts. A stopped run's animal-frames count as not ok."""
    right = sum(not r["error"] and r["found"] == r["truth"] for r in rows)
    scores = [r["score"] for r in rows]
    outside = sum(s["outside"] for s in scores)
    ok_outside = sum(s["ok_outside"] for s in scores)
    wrong, flipped = sum(s["ok_but_wrong"] for s in scores), sum(s["head_to_tail"] for s in scores)
    off_contact = sum(s["switches_outside"] for s in scores)
    at_contact = sum(s["switches"] - s["switches_outside"] for s in scores)
    contacts = sum(s["contacts"] for s in scores)

    def verdict(good):
        return "met" if good else "NOT met"

    share = ok_outside / outside if outside else float("nan")
    return (f"Against issue 28's Done when: count right on {right} of {len(rows)} videos "
            f"({100 * right / len(rows):.0f} %, >= 95 %: {verdict(right >= 0.95 * len(rows))}); "
            f"{100 * share:.1f} % of the animal-frames outside contacts ok and right "
            f"({ok_outside} of {outside}; "
            f">= 95 %: {verdict(share >= 0.95)}); {wrong} ok-but-wrong (0: {verdict(wrong == 0)}); "
            f"{flipped} ok head to tail (0: {verdict(flipped == 0)}); {off_contact} identity switches outside "
            f"contacts (0: {verdict(off_contact == 0)}) and {at_contact} at {contacts} contacts "
            f"(<= 1 per 10: {verdict(at_contact <= 0.1 * contacts)}).")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=30)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--write-docs", action="store_true")
    args = ap.parse_args()
    tick = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="sss_count_") as work, ProcessPoolExecutor(args.jobs) as pool:
        rows = list(pool.map(run_case, CASES, [args.frames] * len(CASES), [work] * len(CASES)))
    right = sum(not r["error"] and r["found"] == r["truth"] for r in rows)
    text = (f"Generated by `python benchmarks/bench_count.py` ({len(rows)} recordings of {args.frames} frames, "
            f"{(time.perf_counter() - tick) / 60:.1f} min), each run with no options. "
            f"{right} of {len(rows)} counted right. Scored against the generator's truth "
            f"(`sss.synth.animal_scoring`): a contact is two true bodies closer than their half-widths + 2 px; "
            f"ok % outside contacts is the share of the true animal-frames out of contact that an ok, right curve "
            f"lies on; switches: an output animal's true animal changing between two of its ok frames.\n\n"
            + summary(rows) + "\n\n" + table(rows))
    print(text)
    if args.write_docs:
        update_docs("count", text)


if __name__ == "__main__":
    main()
