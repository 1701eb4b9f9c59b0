"""The review sheet of a run (``sss review OUTDIR``): the stretches of frames a user should look at,
one image each (:mod:`sss.plots.review_sheet`), with the corrections line that would fix it, and an
index (review/index.md, index.csv) and a corrections template (review/corrections.yaml); and the
review page, review/index.html (:mod:`sss.review_page`), to scrub through the run in a browser and
make the corrections there.

The stretches (frame numbers included at both ends, as a corrections file takes them):

- ``flagged``: a run of flagged frames (runs at most ``gap`` frames apart merged); fix ``drop: [a, b]``;
- ``jump``: flagged with ``basal_jump``, ``tip_jump`` or ``folded``, then ok again (the tracker
  restarted: is it on the body again?); fix ``restart`` at the first frame with the points found right
  after the stretch;
- ``contact``: flagged with a contact (``arms_share_tip``, ``arms_share_path``, ``self_contact``,
  ``animals_touch``); fix ``drop``, or a restart after the contact from each arm's last good points;
- ``orientation``: one-arm runs, a stretch of ok frames whose head and tail are swapped against the
  orientation most of the run has (or flagged ``orientation_unsure``); fix ``flip: [a, b]``.

Frames the user dropped (``dropped_by_user``) are settled and never part of a stretch.
"""
from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import InputError
from .io.skeleton_file import load_skeleton
from .track.corrections import DROPPED, format_entry

JUMP = {"basal_jump", "tip_jump", "folded"}
CONTACT = {"arms_share_tip", "arms_share_path", "self_contact", "animals_touch"}
ORIENTATION = {"orientation_unsure"}
#: stretches drawn per run (the longest; the index lists every stretch)
LIMIT = 20
#: frame images of the review page at most (sss.review_page.data.image_rows)
IMAGES = 1500


@dataclass
class Stretch:
    """Rows ``first``..``last`` (positions in the run, both included) and their frame numbers."""

    kind: str
    first: int
    last: int
    start: int
    stop: int
    reasons: list[str]
    fixes: list[dict] = field(default_factory=list)  # corrections entries, the first is the fix

    @property
    def frames(self) -> int:
        return self.stop - self.start + 1

    def lines(self) -> list[str]:
        return [format_entry(e) for e in self.fixes]


@dataclass
class Run:
    """What the review reads of a run: frame [n], ok [n, arms], reasons [n][arms] (sets), basal
    [n, 2], tips [n, arms, 2], params."""

    frame: np.ndarray
    ok: np.ndarray
    reasons: list
    basal: np.ndarray
    tips: np.ndarray
    params: dict

    @classmethod
    def load(cls, outdir) -> "Run":
        outdir = Path(outdir)
        data = load_skeleton(outdir / "skeleton.npz")
        if data["points"].ndim == 5:
            raise InputError(f"{outdir / 'skeleton.npz'} holds {data['points'].shape[1]} animals: review one animal "
                             "at a time (the workflow writes each into results/<case>/animal<k>/skeleton/; "
                             "sss.io.animal_output.write_animal cuts one out)")
        arms = data["ok"].shape[1]
        with open(outdir / "frames.csv", newline="") as f:
            rows = [set(filter(None, row["reason"].split(";"))) for row in csv.DictReader(f)]
        reasons = [rows[k:k + arms] for k in range(0, len(rows) - len(rows) % arms, arms)][:len(data["frame"])]
        return cls(data["frame"], data["ok"], reasons, data["basal"], data["tips"], data["params"])


def find_stretches(run: Run, gap: int = 2) -> list[Stretch]:
    """Every stretch of ``run`` to review, in frame order (see the module docstring)."""
    n = len(run.frame)
    dropped = np.array([any(DROPPED in r for r in why) for why in run.reasons], bool)
    good = run.ok.all(axis=1) & ~dropped
    flagged = ~run.ok.all(axis=1) & ~dropped
    out = []
    for first, last in _runs(flagged, gap, dropped):
        why = sorted(set().union(*(r for k in range(first, last + 1) for r in run.reasons[k])) - {DROPPED})
        after = last + 1 if last + 1 < n and good[last + 1] else None
        kind = "orientation" if ORIENTATION & set(why) else "contact" if CONTACT & set(why) else \
            "jump" if JUMP & set(why) and after is not None else "flagged"
        out.append(_stretch(run, kind, first, last, why, good, after))
    if run.ok.shape[1] == 1:
        out += [_stretch(run, "orientation", a, b, ["head and tail swapped"], good, None)
                for a, b in _swapped(run, good)]
    return sorted(out, key=lambda s: (s.start, s.kind))


def _runs(flags: np.ndarray, gap: int, dropped: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) rows of the runs of ``flags``, merged across at most ``gap`` rows (not across
    dropped frames)."""
    idx = np.flatnonzero(flags)
    out = []
    for k in idx:
        if out and k - out[-1][1] - 1 <= gap and not dropped[out[-1][1] + 1:k].any():
            out[-1][1] = k
        else:
            out.append([k, k])
    return [(int(a), int(b)) for a, b in out]


def _swapped(run: Run, good: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) rows of the stretches of a one-arm run whose orientation is the minority's:
    between consecutive good frames the orientation changes when the basal point lies nearer the
    other frame's tip than its basal point (the sum over both ends). Across a gap in which the body
    moved about its own length that test means nothing (a swimmer's head comes to lie where its tail
    was), so there the basal-to-tip direction decides: it turned by more than 90 degrees."""
    rows = np.flatnonzero(good)
    if len(rows) < 2:
        return []
    b, t = run.basal[rows], run.tips[rows, 0]
    keep = np.hypot(*(b[1:] - b[:-1]).T) + np.hypot(*(t[1:] - t[:-1]).T)
    swap = np.hypot(*(b[1:] - t[:-1]).T) + np.hypot(*(t[1:] - b[:-1]).T)
    chord = t - b
    moved_far = np.minimum(keep, swap) > np.hypot(*chord[:-1].T)
    turned = np.sum(chord[1:] * chord[:-1], axis=1) < 0
    label = np.concatenate([[0], np.cumsum(np.where(moved_far, turned, swap < keep)) % 2])
    reference = int(np.sum(label == 1) > np.sum(label == 0))
    out = []
    for k, lab in enumerate(label):
        if lab == reference:
            continue
        if out and out[-1][2] == k - 1:
            out[-1][1:] = [int(rows[k]), k]
        else:
            out.append([int(rows[k]), int(rows[k]), k])
    return [(a, b) for a, b, _ in out]


def _points(run: Run, row: int | None) -> dict | None:
    if row is None:
        return None
    return {"basal": [round(float(v), 1) for v in run.basal[row]],
            "tips": [[round(float(v), 1) for v in tip] for tip in run.tips[row]]}


def _last_good(good: np.ndarray, before: int) -> int | None:
    rows = np.flatnonzero(good[:before])
    return int(rows[-1]) if len(rows) else None


def _stretch(run: Run, kind, first, last, why, good, after) -> Stretch:
    start, stop = int(run.frame[first]), int(run.frame[last])
    s = Stretch(kind, first, last, start, stop, list(why))
    before = _points(run, _last_good(good, first))
    drop = {"drop": [start, stop]}
    applied = [e["flip"] for e in run.params.get("corrections") or [] if "flip" in e]
    if kind == "orientation" and any(a <= start and stop <= b for a, b in applied):
        s.reasons.append("inside a flip of this run's corrections: remove or shorten that entry")
    elif kind == "orientation":
        s.fixes = [{"flip": [start, stop]}]
    elif kind == "jump":
        s.fixes = [{"restart": {"frame": start, **_points(run, after)}}, drop]
    elif kind == "contact":
        s.fixes = [drop] + ([{"restart": {"frame": int(run.frame[last + 1]), **before}}]
                            if before is not None and last + 1 < len(run.frame) else [])
    else:
        s.fixes = [drop] + ([{"restart": {"frame": start, **before}}]
                            if before is not None and last == len(run.frame) - 1 else [])
    if "animal" in run.params:  # one animal of several: its fixes name it, and none can restart it
        s.fixes = [{**f, "animal": run.params["animal"]} for f in s.fixes if "restart" not in f]
    return s


def review(outdir, reviewdir=None, limit: int = LIMIT, video=None, gap: int = 2, images: int = IMAGES) -> Path:
    """Write the review of the run in ``outdir`` (a folder with skeleton.npz and frames.csv) into
    ``reviewdir`` (default ``outdir/review``): one PNG per stretch (the ``limit`` longest), index.md,
    index.csv, corrections.yaml and the review page index.html (with at most ``images`` frame
    images). ``video``: the source, if not the one in ``params``. Returns index.md's path."""
    from .plots.review_sheet import draw_stretch
    from .review_page import write_page

    outdir = Path(outdir)
    reviewdir = Path(reviewdir) if reviewdir is not None else outdir / "review"
    reviewdir.mkdir(parents=True, exist_ok=True)
    for old in reviewdir.glob("stretch_*.png"):
        old.unlink()
    run = Run.load(outdir)
    stretches = find_stretches(run, gap)
    drawn = set(sorted(range(len(stretches)), key=lambda k: -stretches[k].frames)[:limit])
    source = run_frames(run, outdir, video)
    budget, images = images, {}
    for k, s in enumerate(stretches, 1):
        if k - 1 in drawn:
            name = f"stretch_{k:02d}_{s.kind}_{s.start}-{s.stop}.png"
            draw_stretch(reviewdir / name, run, s, k, source, outdir)
            images[k] = name
    _write_index(reviewdir, outdir, run, stretches, images)
    write_page(reviewdir, run, stretches, source, outdir, budget)
    return reviewdir / "index.md"


def run_frames(run: Run, outdir, video=None):
    """The frames of ``run`` (:class:`sss.plots.review_sheet.open_source`): from ``video``, else the
    video its ``params["source"]`` names (as given, or inside ``outdir``)."""
    from .plots.review_sheet import open_source

    return open_source(video or run.params.get("source"), run.params, outdir)


def _write_index(reviewdir: Path, outdir: Path, run: Run, stretches, images) -> None:
    with open(reviewdir / "index.csv", "w", newline="") as f:
        table = csv.writer(f)
        table.writerow(["stretch", "kind", "start", "stop", "frames", "reasons", "fix", "alternative", "image"])
        for k, s in enumerate(stretches, 1):
            lines = s.lines() + ["", ""]
            table.writerow([k, s.kind, s.start, s.stop, s.frames, ";".join(s.reasons), lines[0], lines[1],
                            images.get(k, "")])
    n, flagged = len(run.frame), int((~run.ok.all(axis=1)).sum())
    how = ("Copy a fix into a corrections file (corrections.yaml here holds them all, commented out) and run "
           "`sss skeletonize ... --corrections FILE` again (docs/howto/corrections.md).")
    if "animal" in run.params:  # one animal cut from a run of several (sss.io.animal_output.write_animal)
        how = (f"This is animal {run.params['animal']} of a run with {run.params.get('animals_in_video')} animals: "
               "its fixes name it (`animal:`) and go into the corrections of the whole run (a restart is not "
               "possible there: run the animal alone with `--include` around it to restart it).")
    md = [f"# Review of {outdir}", "",
          f"{n} frames, {flagged} with a flagged arm; {len(stretches)} stretch(es) to look at "
          f"({len(images)} drawn, the longest). {how}", "",
          "Or open [index.html](index.html) in a browser: scrub through the run, flip, drop or restart, and "
          "download the corrections file.", "",
          "| # | kind | frames | reasons | fix | sheet |", "|---|---|---|---|---|---|"]
    for k, s in enumerate(stretches, 1):
        sheet = f"[{images[k]}]({images[k]})" if k in images else "(not drawn)"
        fix = "<br>or ".join(f"`{line}`" for line in s.lines()) or "see reasons"
        md.append(f"| {k} | {s.kind} | {s.start}-{s.stop} ({s.frames}) | {', '.join(s.reasons)} | {fix} | {sheet} |")
    (reviewdir / "index.md").write_text("\n".join(md) + "\n")
    yaml = ["# Corrections for " + str(outdir) + ": uncomment the lines you want (one fix per stretch),",
            "# then: sss skeletonize VIDEO -o OUT --corrections this-file"]
    applied = run.params.get("corrections") or []
    if applied:
        yaml += ["# already applied to this run:"] + [f"- {format_entry(e)}" for e in applied]
    for k, s in enumerate(stretches, 1):
        yaml.append(f"# stretch {k}, {s.kind}, frames {s.start}-{s.stop}: {', '.join(s.reasons)}")
        yaml += [f"# - {line}" for line in s.lines()]
    (reviewdir / "corrections.yaml").write_text("\n".join(yaml) + "\n")
