"""Agreement of our skeletons with the ones the paper's authors drew over their recordings, frame by
frame and arm by arm (the drawn curves are read by :mod:`sss.cases.drawn`).

- :func:`curve_agreement`: mean distance ours -> theirs and theirs -> ours, length ratio, basal and
  tip end distances of one curve pair.
- :func:`match_arms`: one assignment of our arms to their curves for the whole video (identity
  kept over the frames), and :func:`agreement_table` for every frame and arm.
- :func:`agreement_claims`: the rows of results/claims.md for the agreement.

Coordinates follow docs/formats.md: (x, y) px, x right, y down.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from ..curve import arc_length
from ..errors import InputError
from .drawn import load_drawn, nearest_distances
from .markdown import markdown_table

#: a curve whose two directed mean distances are both at most this (px) agrees with the drawn one
AGREE_PX = 2.0


def shared_stretch(curves: list[np.ndarray], tol: float = 2.0) -> float:
    """Arc length, px, from the basal point along which the curves of one frame (each [n, 2], basal
    -> tip) run together: the body column up to where the arms part (the hydra's hypostome).

    Per curve, the length along it to its first point farther than ``tol`` px from every other
    curve; the smallest over the curves (where the first arm leaves: two arms that share their way
    out further do not lengthen the column). NaN with fewer than two curves.
    """
    curves = [np.asarray(c, float) for c in curves if c is not None and np.isfinite(c).all()]
    if len(curves) < 2:
        return np.nan
    parts = []
    for k, c in enumerate(curves):
        gap = np.min([nearest_distances(c, o) for j, o in enumerate(curves) if j != k], axis=0)
        away = np.flatnonzero(gap > tol)
        parts.append(arc_length(c)[away[0]] if len(away) else arc_length(c)[-1])
    return float(np.min(parts))


# -- agreement -----------------------------------------------------------------------------------

METRICS = ["mean_ours_to_theirs_px", "mean_theirs_to_ours_px", "max_ours_to_theirs_px",
           "max_theirs_to_ours_px", "length_ours_px", "length_theirs_px", "length_ratio",
           "basal_distance_px", "tip_distance_px", "ends_swapped"]


def curve_agreement(ours: np.ndarray, theirs: np.ndarray) -> dict:
    """Agreement of our curve [n, 2] (basal -> tip) with theirs [m, 2] (ordered the same way).

    Mean / max distance from each of our points to their polyline and back, our length over theirs,
    and the distances between the two basal ends and the two tips (px). ``ends_swapped``: our basal
    end lies at their tip and ours tip at their basal end (pairing them crosswise is closer).
    """
    a, b = nearest_distances(ours, theirs), nearest_distances(theirs, ours)
    lo, lt = arc_length(ours)[-1], arc_length(theirs)[-1]
    return dict(mean_ours_to_theirs_px=float(a.mean()), mean_theirs_to_ours_px=float(b.mean()),
                max_ours_to_theirs_px=float(a.max()), max_theirs_to_ours_px=float(b.max()),
                length_ours_px=float(lo), length_theirs_px=float(lt),
                length_ratio=float(lo / lt) if lt > 0 else np.nan,
                basal_distance_px=float(np.hypot(*(ours[0] - theirs[0]))),
                tip_distance_px=float(np.hypot(*(ours[-1] - theirs[-1]))),
                ends_swapped=bool(np.hypot(*(ours[0] - theirs[-1])) + np.hypot(*(ours[-1] - theirs[0])) <
                                  np.hypot(*(ours[0] - theirs[0])) + np.hypot(*(ours[-1] - theirs[-1]))))


def _symmetric(ours, theirs) -> float:
    """Mean of the two directed mean distances (the matching cost of one pair)."""
    return 0.5 * (nearest_distances(ours, theirs).mean() + nearest_distances(theirs, ours).mean())


def match_arms(points: np.ndarray, ok: np.ndarray, curves: list[dict], names: list[str],
               every: int = 1) -> dict[int, str]:
    """{our arm: their curve name}: one assignment for the whole video (arm identity is kept over
    the frames, so a swap shows up as disagreement instead of being matched away).

    The cost of a pair is the median over frames (every ``every``-th) of the symmetric mean distance;
    solved as a linear assignment (more of their curves than our arms: some stay unmatched).
    """
    from scipy.optimize import linear_sum_assignment

    arms = points.shape[1]
    cost = np.full((arms, len(names)), np.nan)
    for a in range(arms):
        for j, name in enumerate(names):
            d = [_symmetric(points[k, a], curves[k][name]) for k in range(0, len(curves), every)
                 if ok[k, a] and curves[k].get(name) is not None]
            cost[a, j] = np.median(d) if d else np.nan
    filled = np.where(np.isfinite(cost), cost, 1e9)
    rows, cols = linear_sum_assignment(filled)
    return {int(a): names[j] for a, j in zip(rows, cols) if np.isfinite(cost[a, j])}


#: two of our arms whose tips lie closer than this (px) end on one tentacle (arms_share_tip)
SHARED_TIP_PX = 5.0


def shared_tips(tips: np.ndarray, distance: float = SHARED_TIP_PX) -> np.ndarray:
    """bool [frames, arms]: the arm's tip lies within ``distance`` px of another arm's tip (two arms
    on one tentacle: the tentacles touch there, or one arm lost its own). tips [frames, arms, 2]."""
    tips = np.asarray(tips, float)
    gaps = np.linalg.norm(tips[:, :, None] - tips[:, None], axis=-1)
    gaps[:, np.arange(tips.shape[1]), np.arange(tips.shape[1])] = np.inf
    return np.nan_to_num(gaps, nan=np.inf).min(axis=-1) < distance


def shared_paths(points: np.ndarray, tol: float = 2.0, fraction: float = 0.6, stride: int = 10) -> np.ndarray:
    """bool [frames, arms]: the arm's curve lies within ``tol`` px of one other arm's curve along
    more than ``fraction`` of its points (it runs along another tentacle where two touch, not only
    up the body column that all arms share: about 0.4 of a hydra tentacle's curve). points
    [frames, arms, N, 2]; every ``stride``-th point is tested."""
    pts = np.asarray(points, float)[:, :, ::stride]
    out = np.zeros(pts.shape[:2], bool)
    for k, frame in enumerate(pts):
        good = [a for a in range(len(frame)) if np.isfinite(frame[a]).all()]
        for a in good:
            out[k, a] = any((nearest_distances(frame[a], frame[b], 0.5) < tol).mean() > fraction
                            for b in good if b != a)
    return out


def arm_contacts(tips: np.ndarray, points: np.ndarray) -> np.ndarray:
    """str [frames, arms]: "arms_share_tip" (:func:`shared_tips`), else "arms_share_path"
    (:func:`shared_paths`), else "" (one arm: all "")."""
    tip, path = shared_tips(tips), shared_paths(points) if np.shape(points)[1] > 1 else None
    out = np.full(tip.shape, "", dtype=object)
    if path is not None:
        out[path] = "arms_share_path"
    out[tip] = "arms_share_tip"
    return out


def agreement_table(points: np.ndarray, ok: np.ndarray, frame: np.ndarray, curves: list[dict],
                    matching: dict[int, str], contact: np.ndarray | None = None) -> pd.DataFrame:
    """One row per frame and matched arm: frame, arm (1-based), curve, ours_ok, reason,
    theirs_found, and :data:`METRICS` (NaN where either curve is missing; ours is compared also on
    flagged frames when it has points, ``ours_ok`` says which). ``contact`` [frames, arms]
    (:func:`arm_contacts`): an arm on another arm's tip or path is not ok here even where the
    tracker passed it, with that reason."""
    rows = []
    for k, f in enumerate(frame):
        for arm, name in matching.items():
            theirs = curves[k].get(name)
            ours = points[k, arm]
            why = "" if contact is None else contact[k, arm]
            row = dict(frame=int(f), arm=arm + 1, curve=name, ours_ok=bool(ok[k, arm]) and not why,
                       reason=why, theirs_found=theirs is not None)
            have = theirs is not None and np.isfinite(ours).all()
            row.update(curve_agreement(ours, theirs) if have else {**{m: np.nan for m in METRICS},
                                                                    "ends_swapped": False})
            rows.append(row)
    return pd.DataFrame(rows, columns=["frame", "arm", "curve", "ours_ok", "reason", "theirs_found"] + METRICS)


def summary(table: pd.DataFrame) -> pd.DataFrame:
    """Per curve: frames compared, median and 95th percentile of both directed mean distances, median
    length ratio and end distances, the fraction of our frames flagged and of frames agreeing
    (both directed means <= :data:`AGREE_PX`)."""
    out = []
    for (arm, name), g in table.groupby(["arm", "curve"], sort=True):
        both = g.dropna(subset=["mean_ours_to_theirs_px"])
        good = both[both["ours_ok"]]
        out.append(dict(
            arm=arm, curve=name, frames=len(g), compared=len(good),
            flagged_fraction=float(1 - g["ours_ok"].mean()), theirs_missing=int((~g["theirs_found"]).sum()),
            **{f"{m}_{q}": float(np.percentile(good[m], p)) if len(good) else np.nan
               for m in ("mean_ours_to_theirs_px", "mean_theirs_to_ours_px") for q, p in (("median", 50), ("p95", 95))},
            length_ratio_median=float(good["length_ratio"].median()),
            basal_distance_median=float(good["basal_distance_px"].median()),
            tip_distance_median=float(good["tip_distance_px"].median()),
            ok_ends_swapped=int(good["ends_swapped"].astype(bool).sum()),
            agree_fraction=float(((good["mean_ours_to_theirs_px"] <= AGREE_PX) &
                                  (good["mean_theirs_to_ours_px"] <= AGREE_PX)).mean()) if len(good) else np.nan))
    return pd.DataFrame(out)


def worst_frames(table: pd.DataFrame, count: int = 3, apart: int = 4) -> pd.DataFrame:
    """The ``count`` rows (compared, ours ok) with the largest symmetric mean distance, in frames at
    least ``apart`` frames from each other (a GIF may show one picture several frames running: the
    authors' hydra shows each one 4 times)."""
    good = table[table["ours_ok"]].dropna(subset=["mean_ours_to_theirs_px"]).copy()
    good["symmetric_px"] = 0.5 * (good["mean_ours_to_theirs_px"] + good["mean_theirs_to_ours_px"])
    picked, frames = [], []
    for i, f in good.sort_values("symmetric_px", ascending=False)["frame"].items():
        if all(abs(f - g) >= apart for g in frames):
            picked.append(i)
            frames.append(f)
            if len(picked) == count:
                break
    return good.loc[picked]


def agreement_claims(case: str, table_csv) -> list[dict]:
    """Rows for results/claims.md: our curves against the authors' drawn skeletons of ``case``.

    The claim holds when the median of both directed mean distances is at most :data:`AGREE_PX`
    for every curve (the paper's own output is the reference; a 3 px drawn line is its precision).
    """
    table = pd.read_csv(table_csv)
    s = summary(table)
    if s.empty:
        return [dict(claim=f"{case}: agrees with the authors' drawn skeletons", paper="authors' curves",
                     run="no curve compared", holds=None)]
    worst = s[["mean_ours_to_theirs_px_median", "mean_theirs_to_ours_px_median"]].max(axis=1)
    per = "; ".join(f"{r.curve} {r.mean_ours_to_theirs_px_median:.2f}/{r.mean_theirs_to_ours_px_median:.2f}"
                    for r in s.itertuples())
    flagged = 1 - table.groupby("frame")["ours_ok"].all().mean()
    swapped = int(s["ok_ends_swapped"].sum())
    return [dict(claim=f"{case}: our curves follow the authors' drawn skeletons (median distance <= "
                       f"{AGREE_PX:g} px both ways)",
                 paper="the published skeletons (GIF overlay)",
                 run=f"median ours->theirs / theirs->ours px per curve: {per}; {flagged:.1%} of frames "
                     f"flagged; {s['agree_fraction'].mean():.1%} of compared curves within {AGREE_PX:g} px; "
                     f"{swapped} ok frame(s) with basal end and tip swapped",
                 holds=bool((worst <= AGREE_PX).all() and swapped == 0))]


# -- files ---------------------------------------------------------------------------------------


def compare(skeleton: dict, frames: np.ndarray, curves: list[dict], names: list[str]) -> pd.DataFrame:
    """The agreement table (:func:`agreement_table`) of a skeleton.npz dict against drawn curves,
    on the frames both have, with arms matched once (:func:`match_arms`, on about 60 frames).
    Arms on one tip or one path (:func:`arm_contacts`) count as flagged, with that reason."""
    rows = {int(f): k for k, f in enumerate(skeleton["frame"])}
    common = [k for k, f in enumerate(frames) if int(f) in rows]
    if not common:
        raise InputError("the skeleton and the drawn curves share no frame")
    take = np.array([rows[int(frames[k])] for k in common])
    points, ok = np.asarray(skeleton["points"], float)[take], np.asarray(skeleton["ok"])[take]
    contact = arm_contacts(np.asarray(skeleton["tips"], float)[take], points)
    drawn = [curves[k] for k in common]
    matching = match_arms(points, ok & (contact == ""), drawn, names, every=max(1, len(drawn) // 60))
    return agreement_table(points, ok, frames[common], drawn, matching, contact)


def _reading(r) -> str:
    """One sentence on where the two curves of a summary row differ, from its numbers."""
    gap = r.mean_theirs_to_ours_px_median - r.mean_ours_to_theirs_px_median
    if max(r.mean_ours_to_theirs_px_median, r.mean_theirs_to_ours_px_median) <= AGREE_PX and \
            0.9 <= r.length_ratio_median <= 1.1:
        return "the two curves agree within the drawn line's width."
    parts = []
    if r.length_ratio_median < 0.9:
        end = "tip" if r.tip_distance_median > r.basal_distance_median else "basal end"
        parts.append(f"ours is shorter (length ratio {r.length_ratio_median:.2f}); the ends differ most at the "
                     f"{end} ({max(r.tip_distance_median, r.basal_distance_median):.1f} px median)")
    elif r.length_ratio_median > 1.1:
        end = "tip" if r.tip_distance_median > r.basal_distance_median else "basal end"
        parts.append(f"ours is longer (length ratio {r.length_ratio_median:.2f}), most at the {end} "
                     f"({max(r.tip_distance_median, r.basal_distance_median):.1f} px median)")
    if gap > 1.0:
        parts.append("theirs runs where ours does not (theirs -> ours exceeds ours -> theirs by "
                     f"{gap:.1f} px)")
    elif gap < -1.0:
        parts.append(f"ours runs where theirs does not (ours -> theirs exceeds theirs -> ours by {-gap:.1f} px)")
    return "; ".join(parts) + "." if parts else "the curves follow each other, with an offset along their length."


def _ranges(table: pd.DataFrame, curve: str) -> str:
    """The ok frames of ``curve`` with swapped ends, as runs 'a-b, c'."""
    return _runs(table[(table["curve"] == curve) & table["ours_ok"] &
                       table["ends_swapped"].astype(bool)]["frame"].to_numpy())


def _runs(f: np.ndarray) -> str:
    """Sorted frame numbers as runs 'a-b, c'."""
    runs = np.split(f, np.flatnonzero(np.diff(f) != 1) + 1) if len(f) else []
    return ", ".join(f"{r[0]}-{r[-1]}" if len(r) > 1 else f"{r[0]}" for r in runs)


def diagnose(row, ours: np.ndarray, theirs: dict) -> str:
    """What one compared row (a frame and arm of the agreement table) shows, from the two curves:
    ``ours`` [N, 2] basal -> tip, ``theirs`` {name: polyline or None} of that frame (``row.curve``
    is the matched one). One sentence; where the cause is plain from the geometry it says which
    curve is right."""
    if row.ends_swapped:
        return (f"our basal end and tip are swapped (our basal end {row.basal_distance_px:.0f} px from theirs): "
                "theirs is right.")
    tip = ours[-1:]
    on_other = {name: float(nearest_distances(tip, c)[0]) for name, c in theirs.items()
                if c is not None and name != row.curve}
    own = theirs.get(row.curve)
    if on_other and own is not None:
        name, d = min(on_other.items(), key=lambda kv: kv[1])
        if d <= 3 * AGREE_PX and nearest_distances(tip, own)[0] > 5 * AGREE_PX:
            return (f"our arm ends on their {name} curve ({d:.1f} px), not on {row.curve}: it follows another "
                    "tentacle (identity lost, two arms on one, or arms swapped); theirs is right.")
    if row.basal_distance_px > max(5 * AGREE_PX, row.tip_distance_px):
        return (f"the curves start {row.basal_distance_px:.0f} px apart and end {row.tip_distance_px:.0f} px "
                f"apart (length x{row.length_ratio:.2f}).")
    if row.length_ratio < 0.9:
        return f"ours stops {row.tip_distance_px:.0f} px before their tip (length x{row.length_ratio:.2f})."
    if row.length_ratio > 1.1:
        return f"ours runs on {row.tip_distance_px:.0f} px beyond their tip (length x{row.length_ratio:.2f})."
    return f"the curves run side by side, {row.symmetric_px:.1f} px apart on average."


def agreement_markdown(table: pd.DataFrame, case: str, worst: int = 5, shows: list[str] | None = None,
                       notes: list[str] | None = None) -> str:
    """results/<case>/agreement.md: the summary per curve, the worst frames and a reading of each
    difference, all from ``table``'s numbers; ``shows``: one sentence per worst frame
    (:func:`diagnose`), ``notes``: the case's reading of the frames (config ``agreement.notes``)."""

    s = summary(table)
    flagged = 1 - table.groupby("frame")["ours_ok"].all().mean()
    lines = [f"# {case}: our skeleton against the authors' drawn skeletons", "",
             "Written by the workflow (rule `agreement`, `sss.cases.agreement`) from agreement.csv. Distances in "
             "px: the mean distance from each of our points to their curve (ours -> theirs) and back "
             "(theirs -> ours), per frame; medians and 95th percentiles over the frames where our curve is "
             f"ok. {flagged:.1%} of the frames have at least one flagged arm. docs/paper_cases.md says "
             "which curve is right where they differ.", "",
             markdown_table(s, 2), "", "## Where they differ", ""]
    lines += [f"- arm {r.arm} / {r.curve}: {_reading(r)}" + (
        f" In {r.ok_ends_swapped} frames reported ok our basal end and tip are swapped (frames "
        f"{_ranges(table, r.curve)})." if r.ok_ends_swapped else "") for r in s.itertuples()]
    cols = ["frame", "arm", "curve", "symmetric_px", "mean_ours_to_theirs_px", "mean_theirs_to_ours_px",
            "length_ratio", "basal_distance_px", "tip_distance_px"]
    reasons = table["reason"].fillna("") if "reason" in table else pd.Series("", index=table.index)
    for why, what in (("arms_share_tip", "two of our arms end on one tip"),
                      ("arms_share_path", "one of our arms runs along another's tentacle")):
        touch = table[reasons == why]
        if len(touch):
            lines += [f"- {what} (tentacles touching or crossing, or an arm took another's), flagged `{why}` "
                      "here: " + "; ".join(f"arm {a} in frames {_runs(g['frame'].to_numpy())}"
                                          for a, g in touch.groupby("arm")) + "."]
    bad = worst_frames(table, worst)
    lines += ["", f"## The {worst} worst frames (ok frames, symmetric mean distance, at least 4 frames apart)", "",
              markdown_table(bad[cols], 2), ""]
    if shows:
        lines += [f"- frame {r.frame}, arm {r.arm} / {r.curve}: {text}" for r, text in zip(bad.itertuples(), shows)]
        lines.append("")
    if notes:
        lines += ["## Which curve is right (from the frames; docs/paper_cases.md)", ""]
        lines += [f"- {n}" for n in notes] + [""]
    return "\n".join(lines)


def write_agreement(skeleton_npz, drawn_npz, csv_path, md_path, case: str, notes: list[str] | None = None,
                    worst: int = 5) -> str:
    """agreement.csv and agreement.md of a case; returns the markdown."""
    from ..io.skeleton_file import load_skeleton

    frames, curves, names = load_drawn(drawn_npz)
    skeleton = load_skeleton(skeleton_npz)
    table = compare(skeleton, frames, curves, names)
    table.to_csv(csv_path, index=False, float_format="%.4g")
    ours_row = {int(f): k for k, f in enumerate(skeleton["frame"])}
    drawn_row = {int(f): k for k, f in enumerate(frames)}
    shows = [diagnose(r, np.asarray(skeleton["points"], float)[ours_row[r.frame], r.arm - 1],
                      curves[drawn_row[r.frame]]) for r in worst_frames(table, worst).itertuples()]
    text = agreement_markdown(table, case, worst, shows, notes)
    with open(md_path, "w") as f:
        f.write(text)
    return text
