"""Bodies that touch (issue 29): generated crawling worms that turn into themselves, run with the defaults
and scored frame by frame against the truth, contact frames apart from the others.

Usage: python benchmarks/bench_contacts.py [--write-docs] [--keep DIR]

Each clip is :func:`sss.synth.coiling.through_turns`: a worm of 100 px (ends alike) crawling at
1.5 px a frame that makes the turns named (none: the plain crawl, the control), written as a PNG
folder and run through ``sss.run.skeletonize_video`` with ``SkeletonParams()`` (the defaults), one
worker. A frame is a contact frame where the truth's ``contact`` holds (two parts of the body more
than three widths apart along it touch or cross in the image). For each set of frames the table gives
their count, the share reported ok, the mean error of the ok frames that are right (px, the grid's
:func:`~sss.synth.variations.scoring.frame_score`) and the ok frames that are wrong; then the ok frames
reported head to tail (the ends being alike, against the run's first ok frame, as
:func:`~sss.synth.variations.scoring.score_run` judges them), their share among the frames after the
first contact, and the flags seen on contact frames. Then the workflow's ``swimmers`` case, two animals
crossing (:func:`swimmers_crossing`). ``--write-docs`` writes the table into
docs/benchmarks.md (section "contacts").
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

from sss.params import SkeletonParams
from sss.run import skeletonize_video
from sss.synth import several
from sss.synth.animal_scoring import score_animals
from sss.synth.coiling import through_turns, truth, write_clip
from sss.synth.variations.scoring import flag_reasons, frame_score, run_sss, score_run

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_baseline import update_docs  # noqa: E402

#: the clips: (label, turns)
CLIPS = [("crawl (control)", ()), ("omega", ("omega",)), ("delta", ("delta",)), ("coil", ("coil",)),
         ("omega + delta + coil", ("omega", "delta", "coil"))]


def tally(frames: list[int], ok: np.ndarray, scores: dict, wrong: set) -> dict:
    """Count, ok share, mean error of the right ok frames and ok-but-wrong of one set of frames."""
    shown = [k for k in frames if ok[k]]
    right = [scores[k]["mean_error"] for k in shown if k not in wrong]
    return {"n": len(frames), "ok": len(shown) / len(frames) if frames else np.nan,
            "error": float(np.mean(right)) if right else np.nan, "wrong": sum(k in wrong for k in shown)}


def run_clip(label: str, turns: tuple, workdir: Path) -> dict:
    """Write one clip, run the defaults on it and score it; its row of the table."""
    worm = through_turns(turns)
    true = truth(worm)
    folder = workdir / (label.split(" ")[0] if not turns else "_".join(turns))
    source = write_clip(worm, folder / "clip")
    tick = time.perf_counter()
    data, error = run_sss(source, folder / "run")
    seconds = time.perf_counter() - tick
    contact = true["contact"]
    row = {"label": label, "frames": worm.frames, "error": error, "seconds": seconds}
    if data is None:
        return row
    index = data["frame"].astype(int)
    ok = np.zeros(worm.frames, bool)
    ok[index] = data["ok"][:, 0]
    scored = score_run(data["points"][:, 0], data["ok"][:, 0], index, true)
    scores = {int(k): frame_score(np.asarray(data["points"][r, 0], float), true["centrelines"][k], true["radius"][k])
              for r, k in enumerate(index) if data["ok"][r, 0]}
    wrong, swapped = set(scored["wrong_frames"]), set(scored["swap_frames"])
    frames = np.arange(worm.frames)
    row["contact"] = tally(list(frames[contact]), ok, scores, wrong)
    row["other"] = tally(list(frames[~contact]), ok, scores, wrong)
    row["swaps"] = len(swapped)
    row["swaps_after"] = sum(k > np.argmax(contact) for k in swapped) if contact.any() else 0
    row["ok_after"] = int(ok[np.argmax(contact):].sum()) if contact.any() else 0
    row["swap_spans"] = _spans(sorted(swapped))
    table = pd.read_csv(folder / "run" / "frames.csv", keep_default_na=False)
    reasons = dict(zip(table["frame"].astype(int), table["reason"]))
    row["flags_contact"] = flag_reasons(reasons.get(int(k), "") for k in frames[contact])
    row["flags_other"] = flag_reasons(reasons.get(int(k), "") for k in frames[~contact])
    return row


def swimmers_crossing(workdir: Path) -> str:
    """The workflow's ``swimmers`` case (``sss.synth.several.generate``: three tapered bodies, two of which
    cross), run with the defaults and scored against its truth (:func:`sss.synth.animal_scoring.score_animals`):
    issue 29's "Done when" for crossing animals, >= 95 % of the animal-frames ok through the crossing."""
    folder = workdir / "swimmers"
    several.generate(folder)
    with np.load(skeletonize_video(folder / "video.mp4", folder / "run", SkeletonParams(), progress=False,
                                   preview=False, workers=1)) as npz:
        data = {key: npz[key] for key in ("points", "ok", "frame")}
    true = np.load(folder / "truth.npz")
    frames = [[(c, r) for c, r in zip(cs, rs)] for cs, rs in zip(true["centerlines"], true["radius"])]
    scored = score_animals(data["points"][:, :, 0], data["ok"][:, :, 0], frames, data["frame"])
    table = pd.read_csv(folder / "run" / "frames.csv", keep_default_na=False)
    flags = ", ".join(f"{why} {n}" for why, n in flag_reasons(table["reason"]).items()) or "-"
    touching = scored["animal_frames"] - scored["outside"]
    return (f"The `swimmers` case (three animals, {len(frames)} frames, two crossing on {scored['contact_frames']} "
            f"frames): {100 * scored['ok'] / scored['animal_frames']:.1f} % of the {scored['animal_frames']} "
            f"animal-frames ok (>= 95 % asked); outside the crossing {scored['ok_outside']} of {scored['outside']} "
            f"ok and right, in it {scored['ok'] - scored['ok_outside'] - scored['ok_but_wrong']} of {touching} "
            f"animal-frames ok and right; {scored['ok_but_wrong']} ok but wrong, {scored['switches']} identity "
            f"switches, {scored['head_to_tail']} ok head to tail; flags: {flags}.")


def pool(tallies: list[dict]) -> dict:
    """The tallies of several clips' frames as one (the mean error weighted by the right ok frames)."""
    n = sum(t["n"] for t in tallies)
    shown = sum(t["n"] * t["ok"] for t in tallies if t["n"])
    right = [(t["n"] * t["ok"] - t["wrong"], t["error"]) for t in tallies if t["n"] and np.isfinite(t["error"])]
    weight = sum(w for w, _ in right)
    return {"n": n, "ok": shown / n if n else np.nan, "wrong": sum(t["wrong"] for t in tallies),
            "error": sum(w * e for w, e in right) / weight if weight else np.nan}


def right(t: dict) -> float:
    """The share of a tally's frames reported ok whose curve is right."""
    return (t["n"] * t["ok"] - t["wrong"]) / t["n"] if t["n"] else np.nan


def _spans(frames: list[int]) -> str:
    """'a-b, c-d' of the runs of consecutive frames."""
    spans, start = [], None
    for i, k in enumerate(frames):
        if start is None:
            start = k
        if i + 1 == len(frames) or frames[i + 1] != k + 1:
            spans.append(f"{start}-{k}" if k != start else f"{k}")
            start = None
    return ", ".join(spans) or "-"


def _cells(t: dict) -> str:
    if not t["n"]:
        return "0 | - | - | -"
    error = f"{t['error']:.2f}" if np.isfinite(t["error"]) else "-"
    return f"{t['n']} | {100 * t['ok']:.0f} | {error} | {t['wrong']}"


def table(rows: list[dict]) -> str:
    lines = ["| clip | frames | contact frames | ok % | mean error px | ok-but-wrong | other frames | ok % | "
             "mean error px | ok-but-wrong | ok head to tail (after the first contact: of its ok) | "
             "head-to-tail frames | flags on contact frames | flags on other frames |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if "contact" not in r:
            lines.append(f"| {r['label']} | {r['frames']} | stopped: {r['error']} |" + " |" * 11)
            continue

        def flags(counts):
            return ", ".join(f"{why} {n}" for why, n in counts.items()) or "-"

        after = f"{r['swaps']} ({r['swaps_after']} of {r['ok_after']})" if r["contact"]["n"] else f"{r['swaps']}"
        lines.append(f"| {r['label']} | {r['frames']} | {_cells(r['contact'])} | {_cells(r['other'])} | {after} | "
                     f"{r['swap_spans']} | {flags(r['flags_contact'])} | {flags(r['flags_other'])} |")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write-docs", action="store_true", help="write the table into docs/benchmarks.md")
    ap.add_argument("--keep", help="write the clips and runs into this folder (kept)")
    args = ap.parse_args()
    tick = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="sss_contacts_") as temp:
        work = Path(args.keep) if args.keep else Path(temp)
        rows = []
        for label, turns in CLIPS:
            rows.append(run_clip(label, turns, work))
            print(table(rows[-1:]).splitlines()[-1], flush=True)
        crossing = swimmers_crossing(work)
        print(crossing)
    single = [r for r, (_, turns) in zip(rows, CLIPS) if "contact" in r and len(turns) <= 1]
    contact, other = (pool([r[key] for r in single]) for key in ("contact", "other"))
    text = (f"Generated by `python benchmarks/bench_contacts.py` on {time.strftime('%Y-%m-%d', time.gmtime())} "
            f"({len(rows)} clips of the generated crawling worm, `sss.synth.coiling`, "
            f"{sum(r['frames'] for r in rows)} frames, {(time.perf_counter() - tick) / 60:.1f} min), each run with "
            f"the defaults. Issue 29's Done when: >= 90 % of contact frames ok at <= 1.5 px; >= 98 % of the other "
            f"frames ok at <= 0.3 px; 0 frames ok head to tail. Measured over the control and the one-turn clips: "
            f"contact frames {100 * contact['ok']:.0f} % ok, {100 * right(contact):.0f} % ok and right "
            f"({contact['wrong']} ok but wrong of {contact['n']}); other frames {100 * other['ok']:.0f} % ok, "
            f"{100 * right(other):.1f} % ok and right, at {other['error']:.2f} px; "
            f"{sum(r['swaps'] for r in single)} ok frames head to tail "
            f"({sum(r['swaps'] for r in rows if 'swaps' in r)} with the three-turn clip).\n\n" + table(rows)
            + "\n\n" + crossing)
    print(text)
    if args.write_docs:
        update_docs("contacts", text)


if __name__ == "__main__":
    main()
