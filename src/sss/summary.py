"""What ``sss skeletonize`` prints when a run is done: the share of frames ok, what the automatic
choices decided, and what to do where nothing was found (from the skeleton file alone, so the lines
say what the run recorded)."""
from __future__ import annotations

import csv
import json
import os

import numpy as np


def print_summary(path) -> None:
    """Print what the run whose skeleton.npz is ``path`` found, and what to do where it found nothing."""
    with np.load(path) as data:
        ok, frame, params = data["ok"], data["frame"], json.loads(str(data["params"]))
    animals = f"{ok.shape[1]} animal(s) x {ok.shape[2]} arm(s)" if ok.ndim == 3 else f"{ok.shape[1]} arm(s)"
    print(f"{path}: {ok.shape[0]} frames x {animals}, {ok.mean():.1%} ok "
          f"(flagged frames and reasons in frames.csv){_decode_note(frame, params)}")
    choice = params.get("segmentation")
    if choice and not choice["evidence"]:
        print(f"threshold auto: {choice['chosen']} (no frame with a body among the decision frames, spread over the recording, to decide on)")
    elif choice:
        said = sum(e["misses_body"] for e in choice["evidence"])
        print(f"threshold auto: {choice['chosen']} (the sensitive mask continues the body beyond the strict one "
              f"on {said} of {len(choice['evidence'])} frames with a body spread over the recording; params.segmentation has the evidence)")
    if params.get("faint_ends_requested"):
        print(f"faint ends: the tail tips traced beyond the mask against the floor seen through the animals "
              f"({params['faint_ends']}; --faint-ends off to leave them out)")
    missed = _count_reason(path, "faint_extension") if params.get("faint_check") else 0
    if missed:
        print(f"faint ends: on {missed} frame(s) a faint tail continues beyond the mask (checked against "
              f"the floor seen through the animals, {params['faint_check']}); they are flagged faint_extension: "
              f"--threshold adaptive --faint-ends floor holds and traces such a tail")
    if ok.size and not ok.any() and params.get("animals", 1) == 1 and not missed:
        print(_nothing_ok_line(params))


def _nothing_ok_line(params: dict) -> str:
    """What to say when no frame of a one-body run is ok, from what the run found (``params``: the
    skeleton file's): an arena where the animals' count found no body on any frame is a floor whose
    animals do not stand out of its own unevenness; else the arena and the animals may not be found."""
    counted, arena = params.get("animals_counted"), (params.get("arena_found") or {}).get("kind", "frame")
    if counted and arena != "frame" and not any(counted["per_frame"]):
        return (f"no frame is ok (frames.csv says why): the {arena} was found, but no body stands out of its floor "
                f"on any of the {len(counted['per_frame'])} frames spread over the recording where the animals were "
                "counted, neither on the frames themselves nor on the frames less their uneven light: animals as "
                "faint as the floor is uneven are not found by a threshold (--masks PATH takes masks from another tool)")
    return ("no frame is ok (frames.csv says why). If the animals live in a dish or a plate, whose dark rim and "
            "outside are larger than they are: --animals N (or auto) finds the arena and each animal, "
            "--include X Y W H keeps one")


def _count_reason(path, reason: str) -> int:
    """How many rows of the frames.csv beside ``path`` are flagged with ``reason``."""
    with open(os.path.join(os.path.dirname(path), "frames.csv"), newline="") as table:
        return sum(reason in row["reason"].split(";") for row in csv.DictReader(table))


def _decode_note(frame, params) -> str:
    """What the summary says about damaged frames and a video that ends before its container says."""
    note = ""
    if params.get("frames_damaged"):
        note += f"; {params['frames_damaged']} damaged frame(s) flagged decode_failed"
    reported, stop = params.get("frames_reported"), (params.get("frames") or [None, None])[1]
    end = frame[-1] + 1 if len(frame) else (params.get("frames") or [0])[0]
    if reported is not None and end < min(reported, stop or reported):
        note += (f"; WARNING: the video ends at frame {end} but its container reports {reported} frames "
                 "(a cut or damaged file; complete: false)")
    return note
