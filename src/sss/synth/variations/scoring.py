"""The ground truth of a clip, the faint part's contrast measured on the written file, the scoring of a
run of ``sss`` against the truth, and running ``sss`` on a cell of the grid."""
from __future__ import annotations

import shutil
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

from ...curve import arc_length
from ..shapes import curve_errors, extreme_point
from .clip import body_alpha, clean_frame, read_back, style_of, write_recording
from .recording import FAINT_PART, HEAD, M, Cell, Pose, Recording, frame_layout, pose, resample

# ------------------------------------------------------------------------------------------- truth


def in_view(body: Pose | None, shape: tuple[int, int]) -> bool:
    """Whether the whole body (every centreline point with its half-width) lies inside the frame's
    pixels, which reach half a pixel beyond the outer pixel centres."""
    if body is None:
        return False
    H, W = shape
    x, y, r = body.centreline[:, 0], body.centreline[:, 1], body.radius
    return bool(np.all((x - r >= -0.5) & (x + r <= W - 0.5) & (y - r >= -0.5) & (y + r <= H - 0.5)))


def truth(rec: Recording) -> dict:
    """The clip's ground truth, per frame.

    Returns
    -------
    dict with ``centrelines`` float [F, M, 2] (px, head or fixed end first; NaN without a body),
    ``radius`` float [F, M] px, ``in_view`` bool [F] (the whole body in the frame), ``length`` float [F]
    px (NaN without a body), ``shape`` (H, W) and ``ends_alike`` (bool).
    """
    shape, _ = frame_layout(rec)
    F = rec.clip_frames
    centrelines, radius = np.full((F, M, 2), np.nan), np.full((F, M), np.nan)
    view, length = np.zeros(F, bool), np.full(F, np.nan)
    for k in range(F):
        # an interlaced frame's body is half way between its two fields' (t and t + 0.5)
        body = pose(rec, k + (0.25 if rec.interlace else 0.0))
        if body is None:
            continue
        centrelines[k], radius[k] = body.centreline, body.radius
        view[k], length[k] = in_view(body, shape), arc_length(body.centreline)[-1]
    return {"centrelines": centrelines, "radius": radius, "in_view": view, "length": length,
            "shape": shape, "ends_alike": rec.ends_alike}


def faint_samples(body: Pose) -> np.ndarray:
    """(x, y) px [k, 2] of the faint part's centreline (arc-length fractions :data:`FAINT_PART`)."""
    s = np.linspace(0.0, 1.0, M)
    return body.centreline[(s >= FAINT_PART[0]) & (s <= FAINT_PART[1])]


def _bilinear(image: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """image [H, W, C] sampled at (x, y) px [k, 2] (bilinear), [k, C]."""
    maps = xy.astype(np.float32).reshape(-1, 1, 2)
    return cv2.remap(image, maps[..., 0], maps[..., 1], cv2.INTER_LINEAR).reshape(len(xy), -1)


def measure_faint_contrast(rec: Recording, path) -> dict:
    """Per frame, the faint part's contrast in noise sigmas, measured on the written file.

    The contrast is the mean, over the faint part's centreline, of |floor - body| on the noiseless
    frame (the same frame rendered without the body gives the floor); the noise is the standard
    deviation of (file's frame - noiseless frame) over the floor's pixels clear of the body (farther
    than twice its greatest half-width and 3 blur sigmas) and of clipping: the camera's noise plus
    whatever the encoder (JPEG, MPEG-4), the dither or the interlacing leaves. Colour frames: the
    channel (B, G, R or the grey level) where the contrast is the largest in sigmas.

    Returns
    -------
    dict of float [F] arrays (NaN on frames without the whole body in view): ``sigmas``, ``contrast``
    (grey levels), ``noise`` (grey levels) and ``grey_sigmas`` (the grey level's sigmas, what a run on
    the grey frames sees; ``sigmas`` for grey frames).
    """
    shape, _ = frame_layout(rec)
    F = rec.clip_frames
    out = {key: np.full(F, np.nan) for key in ("sigmas", "contrast", "noise", "grey_sigmas")}
    for k, stored in enumerate(read_back(path)):
        body = pose(rec, k + (0.25 if rec.interlace else 0.0))
        if k >= F or not in_view(body, shape):
            continue
        clean = clean_frame(rec, k).reshape(shape + (-1,))
        empty = clean_frame(rec, k, with_body=False).reshape(shape + (-1,))
        stored = stored.astype(np.float32)
        if clean.shape[2] == 1:
            stored = cv2.cvtColor(stored, cv2.COLOR_BGR2GRAY)[..., None]
        else:  # colour: each channel and the grey level the run sees
            def with_grey(image):
                return np.concatenate([image, cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)[..., None]], axis=2)
            clean, empty, stored = with_grey(clean), with_grey(empty), with_grey(stored)
        clear = cv2.distanceTransform((body_alpha(body, shape) == 0).astype(np.uint8), cv2.DIST_L2, 5)
        floor = (clear > 2 * body.radius.max() + 3 * max(rec.blur, 1.0)) & \
            np.all((empty > 8) & (empty < 247), axis=2)
        noise = (stored - clean)[floor].std(axis=0)
        samples = faint_samples(body)
        contrast = np.abs(_bilinear(empty, samples) - _bilinear(clean, samples)).mean(axis=0)
        best = int(np.argmax(contrast / noise))
        out["sigmas"][k], out["contrast"][k], out["noise"][k] = contrast[best] / noise[best], contrast[best], \
            noise[best]
        out["grey_sigmas"][k] = contrast[-1] / noise[-1]  # the grey level's (the last channel)
    return out


def asked_sigmas(rec: Recording) -> float:
    """The faint part's contrast in noise sigmas the recording asks for, before blur, compression and
    the body's edge: ``faint * HEAD * |floor - ink| / noise`` at the arena's mean light (NaN for colour,
    whose levels are not the grey Style's)."""
    if rec.colour:
        return float("nan")
    style = style_of(rec)
    return rec.faint * HEAD * abs(style.background - style.body) / max(rec.noise, 1e-9)


# ----------------------------------------------------------------------------------------- scoring

#: a curve point farther than this from the true centreline makes an ok frame wrong, px
MAX_ERROR = 3.0
#: an ok curve shorter than this fraction of the true length is a part of the body
MIN_LENGTH = 0.9


def frame_score(curve: np.ndarray, centreline: np.ndarray, radius: np.ndarray) -> dict:
    """How one curve [N, 2] compares with the true centreline [M, 2] (head first) and half-width [M].

    Returns
    -------
    dict: ``mean_error``, ``max_error`` px (distances of the curve's points to the centreline continued
    through the round caps to the body's extreme points, :func:`sss.synth.shapes.curve_errors`, leaving
    out the points within two half-widths of either extreme point: the cap and one half-width into the
    body, where a skeleton's end may lie anywhere),
    ``length_ratio`` (curve length / true length), ``end_off`` px (how far the farther end lies beyond
    3 px + the local half-width from its true end, head and tail paired as they fit best; <= 0 is
    right), ``reversed`` (the curve's first point nearer the true tail than the true head) and
    ``wrong``: a list of what is wrong ("error", "short", "end") — empty for a right curve.
    """
    head_cap, tip_cap = extreme_point(centreline[::-1], radius[::-1]), extreme_point(centreline, radius)
    reach = np.vstack([head_cap, centreline, tip_cap])  # the body's axis through its round caps
    away = (np.hypot(*(curve - head_cap).T) > 2 * radius[0]) & (np.hypot(*(curve - tip_cap).T) > 2 * radius[-1])
    errors = curve_errors(curve[away], reach, np.zeros(len(reach)))  # (no tip left out: done here)
    mean_error = float(errors.mean()) if len(errors) else np.inf
    max_error = float(errors.max()) if len(errors) else np.inf
    ratio = float(arc_length(curve)[-1] / arc_length(centreline)[-1])
    head, tail = centreline[0], centreline[-1]
    slack_head, slack_tail = MAX_ERROR + radius[0], MAX_ERROR + radius[-1]

    def off(first, last):
        return max(np.hypot(*(curve[0] - first[0])) - first[1], np.hypot(*(curve[-1] - last[0])) - last[1])

    end_off = min(off((head, slack_head), (tail, slack_tail)), off((tail, slack_tail), (head, slack_head)))
    reversed_ = bool(np.hypot(*(curve[0] - tail)) < np.hypot(*(curve[0] - head)))
    wrong = [why for why, bad in (("error", max_error > MAX_ERROR), ("short", ratio < MIN_LENGTH),
                                  ("end", end_off > 0)) if bad]
    return {"mean_error": mean_error, "max_error": max_error, "length_ratio": ratio, "end_off": float(end_off),
            "reversed": reversed_, "wrong": wrong}


def score_run(points: np.ndarray, ok: np.ndarray, frame_index: np.ndarray, true: dict) -> dict:
    """Score a run's curves against the truth.

    Parameters
    ----------
    points : float [R, N, 2] curves of the run (one arm), px; ok : bool [R]; frame_index : int [R],
        the clip frame of each row (skeleton.npz ``frame``).
    true : :func:`truth`'s dict.

    Returns
    -------
    dict: ``frames_in_view``, ``ok_in_view``, ``fraction_ok`` (ok frames among those with the whole
    body in view), ``mean_error`` px (mean over ok, right-in-view frames of each frame's mean error),
    ``ok_but_wrong`` (ok frames whose curve is wrong, :func:`frame_score`, or that have no whole body
    in view), ``wrong_reasons`` {what: frames}, ``swaps`` (ok frames whose head and tail are swapped:
    against the true head; with ends alike, against the run's first ok frame), ``wrong_frames`` and
    ``swap_frames`` (their clip frames).
    """
    view = true["in_view"]
    scores, wrong, reasons, orientation = [], [], {}, []
    for row in np.flatnonzero(ok):
        k = int(frame_index[row])
        if not view[k]:
            wrong.append(k)
            reasons["no_whole_body"] = reasons.get("no_whole_body", 0) + 1
            continue
        score = frame_score(np.asarray(points[row], float), true["centrelines"][k], true["radius"][k])
        orientation.append((k, score["reversed"]))
        if score["wrong"]:
            wrong.append(k)
            for why in score["wrong"]:
                reasons[why] = reasons.get(why, 0) + 1
        else:
            scores.append(score["mean_error"])
    reference = orientation[0][1] if orientation and true["ends_alike"] else False
    swaps = [k for k, flipped in orientation if flipped != reference]
    in_view_rows = view[np.asarray(frame_index, int)]
    n_view = int(view.sum())
    ok_view = int(np.sum(np.asarray(ok, bool) & in_view_rows))
    return {"frames_in_view": n_view, "ok_in_view": ok_view, "fraction_ok": ok_view / n_view if n_view else np.nan,
            "mean_error": float(np.mean(scores)) if scores else np.nan, "ok_but_wrong": len(wrong),
            "wrong_reasons": reasons, "swaps": len(swaps), "wrong_frames": wrong, "swap_frames": swaps}


def flag_reasons(reasons) -> dict:
    """{reason: frames}, most frequent first, of frames.csv's ``reason`` column (``;``-separated
    reasons; a frame flagged for several counts for each)."""
    counts: dict = {}
    for text in reasons:
        for why in filter(None, str(text).split(";")):
            counts[why] = counts.get(why, 0) + 1
    return dict(sorted(counts.items(), key=lambda item: -item[1]))


def run_sss(source, outdir, threshold: str = "auto", **options):
    """Run ``sss``'s real entry point with the defaults (``threshold`` and ``options`` aside) as
    ``sss skeletonize SOURCE -o OUTDIR`` would, one worker; returns (the skeleton.npz's arrays, or
    None when the run stopped with an error, the error message or "")."""
    from ...params import SkeletonParams
    from ...run import skeletonize_video

    try:
        npz = skeletonize_video(source, outdir, SkeletonParams(threshold=threshold, **options), progress=False,
                                preview=False, workers=1)
    except Exception as error:  # a run that stops is a result of the grid, recorded with its message
        return None, f"{type(error).__name__}: {error}".splitlines()[0][:300]
    with np.load(npz) as data:
        if data["ok"].ndim == 3:  # animals: auto took one body for several: a wrong count, scored as an error
            return None, f"counted {data['ok'].shape[1]} animals in a one-body recording"
        return {key: data[key] for key in ("points", "ok", "frame")}, ""


def _median_in_view(values: np.ndarray, view: np.ndarray) -> float:
    """Median of per-frame values over the frames with the body in view (NaN when there are none)."""
    values = values[view]
    return float(np.nanmedian(values)) if np.isfinite(values).any() else float("nan")


def run_cell(cell: Cell, workdir=None, thresholds=("auto",), keep: bool = False, curve_points: int = 100) -> dict:
    """Generate a cell's clip, run ``sss`` on it with each threshold method and score every run.

    Parameters
    ----------
    cell : the grid's cell.  workdir : where to write the clip and the runs (None: a temp folder).
    thresholds : the ``threshold`` methods to run.  keep : keep the files (else deleted).
    curve_points : points each run's curves are resampled to in the result (for drawing).

    Returns
    -------
    dict: ``cell`` (the Cell), ``truth`` (:func:`truth`, plus ``faint_sigmas`` [F]: the faint part's
    contrast in noise sigmas per frame), ``contrast`` (:func:`measure_faint_contrast`),
    ``faint_sigmas`` and ``grey_sigmas`` (their medians over the frames with the body in view),
    ``source`` (the path written,
    valid while ``keep``), ``runs`` {threshold: :func:`score_run`'s dict plus ``error`` (the message of
    a run that stopped, or ""), ``flags`` (:func:`flag_reasons`), ``seconds``, ``curves`` float
    [F, curve_points, 2] per clip frame (NaN where the run has no curve), ``ok`` bool [F] and
    ``reasons`` [F] (frames.csv's reason per clip frame)}.
    """
    import pandas as pd

    root = Path(workdir) if workdir is not None else Path(tempfile.mkdtemp(prefix="sss_grid_"))
    folder = root / cell.name
    if folder.exists():
        shutil.rmtree(folder)
    rec = cell.recording
    source = write_recording(rec, folder / "clip")
    true = truth(rec)
    contrast = measure_faint_contrast(rec, source)
    true["faint_sigmas"] = contrast["sigmas"]
    out = {"cell": cell, "truth": true, "contrast": contrast, "source": source, "runs": {},
           "faint_sigmas": _median_in_view(contrast["sigmas"], true["in_view"]),
           "grey_sigmas": _median_in_view(contrast["grey_sigmas"], true["in_view"])}
    F = rec.clip_frames
    for threshold in thresholds:
        tick = time.perf_counter()
        outdir = folder / f"run_{threshold}"
        data, error = run_sss(source, outdir, threshold)
        curves, ok, reasons = np.full((F, curve_points, 2), np.nan, np.float32), np.zeros(F, bool), [""] * F
        if data is not None:
            index = data["frame"].astype(int)
            result = score_run(data["points"][:, 0], data["ok"][:, 0], index, true)
            for row, k in enumerate(index):
                if np.isfinite(data["points"][row, 0]).all():
                    curves[k] = resample(data["points"][row, 0].astype(float), curve_points)
            ok[index] = data["ok"][:, 0]
            table = pd.read_csv(outdir / "frames.csv", keep_default_na=False)
            for k, why in zip(table["frame"], table["reason"]):
                reasons[int(k)] = str(why)
            flags = flag_reasons(table["reason"])
        else:
            result = {"frames_in_view": int(true["in_view"].sum()), "ok_in_view": 0, "fraction_ok": 0.0,
                      "mean_error": np.nan, "ok_but_wrong": 0, "wrong_reasons": {}, "swaps": 0,
                      "wrong_frames": [], "swap_frames": []}
            flags = {}
        out["runs"][threshold] = {**result, "error": error, "flags": flags, "curves": curves, "ok": ok,
                                  "reasons": reasons, "seconds": time.perf_counter() - tick}
    if not keep:
        shutil.rmtree(folder, ignore_errors=True)
    return out


def meets_criteria(faint_sigmas: float, run: dict) -> list[str]:
    """What of issue 27's "Done when" a run breaks: a run that stops with an error; any ok-but-wrong
    frame; and where the faint part stands >= 3 noise sigmas out, under 95 % of the frames ok.
    Returns the broken criteria as short texts (empty: it meets them)."""
    broken = []
    if run["error"]:
        broken.append("stopped with an error")
    if run["ok_but_wrong"]:
        broken.append(f"{run['ok_but_wrong']} ok-but-wrong")
    if faint_sigmas >= 3 and not run["fraction_ok"] >= 0.95:
        broken.append(f"{100 * run['fraction_ok']:.0f} % ok")
    return broken
