"""Three-dimensional skeletal curves from two perpendicular camera views (paper appendix, eq. A6).

A front camera sees the body as ``(x_f, z)`` and a side camera as ``(x_s, z)``: both look along
horizontal axes at right angles, share the vertical image axis (row = z, down) and the body is
monotone in z. The front vertical coordinate is mapped onto the side one by minimising

    L({t_i^s}) = sum_i |z_f(t_i^f) - z_s(t_i^s)|                                   (A6)

over monotone sequences ``0 = t_1^s <= ... <= t_N^s = 1`` for a given grid ``t_i^f``, where
``z_f, z_s`` are quadratic interpolants of each view's row coordinate along normalised arc length and
the side curve is scaled affinely to the front z range. The minimum over a grid of side samples is
found exactly by dynamic programming (:func:`monotone_align`), then refined to the sub-grid crossing.
The 3D point of sample i is ``(x_f(t_i^f), a * x_s(t_i^s), z_f(t_i^f))`` with ``a`` the z scale,
i.e. every coordinate is in front-camera pixels. See docs/stereo.md.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.interpolate import make_interp_spline

from .errors import InputError

__all__ = ["view_spline", "monotone_align", "align_views", "reconstruct_frame",
           "reconstruct_3d", "write_outputs", "run"]

TABLE_COLUMNS = ["frame", "status", "reason", "z_range_front", "z_range_side", "cost"]


def view_spline(xy, k=2):
    """Quadratic interpolant of one view's skeleton along normalised arc length.

    Parameters
    ----------
    xy : array_like, shape [N, 2]
        Polyline (x, y) in pixels, basal to tip; any parametrisation (consecutive duplicates dropped).
    k : int
        Spline degree (2: quadratic, as in the paper).

    Returns
    -------
    scipy.interpolate.BSpline
        ``spl(t)`` gives shape [..., 2] points (px) for ``t`` in [0, 1] (arc length / total length).
    """
    xy = np.asarray(xy, dtype=float)
    seg = np.hypot(*np.diff(xy, axis=0).T)
    keep = np.r_[True, seg > 1e-9]
    if keep.sum() < 2:
        raise ValueError("a view's skeleton needs at least two distinct points")
    s = np.r_[0.0, np.cumsum(seg[keep[1:]])]
    return make_interp_spline(s / s[-1], xy[keep], k=min(k, len(s) - 1))


def monotone_align(a, b):
    """Exact minimiser of ``sum_i |a_i - b_{k_i}|`` over non-decreasing ``k`` with fixed ends.

    Dynamic programming ``D_i(k) = |a_i - b_k| + min_{k' <= k} D_{i-1}(k')``, vectorised along k
    (prefix minimum), O(n m) time and memory.

    Parameters
    ----------
    a : ndarray, shape [n]
        Front values at the given grid ``t^f`` (n >= 2).
    b : ndarray, shape [m]
        Side values on a grid (m >= 1).

    Returns
    -------
    k : ndarray of int, shape [n]
        Indices into ``b``, ``k[0] = 0 <= k[1] <= ... <= k[-1] = m - 1``.
    cost : float
        The minimum of the sum.
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    n, m = len(a), len(b)
    idx = np.arange(m)
    arg = np.empty((n, m), dtype=np.intp)
    D = np.full(m, np.inf)
    D[0] = abs(a[0] - b[0])                          # t_1^s = 0
    for i in range(1, n):
        pm = np.minimum.accumulate(D)
        arg[i] = np.maximum.accumulate(np.where(D == pm, idx, 0))   # argmin of D[:k+1]
        D = np.abs(a[i] - b) + pm
    k = np.empty(n, dtype=np.intp)
    k[-1] = m - 1                                    # t_N^s = 1
    for i in range(n - 1, 0, -1):
        k[i - 1] = arg[i, k[i]]
    return k, float(D[-1])


def _zscale(zf, zs):
    """Affine map ``z -> a z + b`` of side z onto the front z range; returns (a, b)."""
    a = (zf.max() - zf.min()) / (zs.max() - zs.min())
    return a, zf.min() - a * zs.min()


def _refine(zf, zs, tg, k):
    """Move each matched grid sample to the crossing ``zs(t) = zf`` in an adjacent grid cell."""
    t = tg[k].copy()
    m = len(zs)
    for j in (np.clip(k - 1, 0, m - 2), np.clip(k, 0, m - 2)):
        d = zs[j + 1] - zs[j]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = (zf - zs[j]) / d
        hit = np.isfinite(u) & (u >= 0) & (u <= 1)
        t = np.where(hit, tg[j] + u * (tg[j + 1] - tg[j]), t)
    t = np.maximum.accumulate(t)
    t[0], t[-1] = 0.0, 1.0
    return t


def align_views(front_xy, side_xy, n_samples=200, n_side=None, refine=True, return_info=False):
    """Monotone correspondence between the front and side skeletons (eq. A6).

    Parameters
    ----------
    front_xy, side_xy : array_like, shape [N_f, 2], [N_s, 2]
        Each view's skeleton (x, row) in its own pixels, basal to tip.
    n_samples : int
        Size of the given grid ``t^f`` (uniform in [0, 1]).
    n_side : int, optional
        Size of the side grid searched by the DP (default ``n_samples``).
    refine : bool
        Move each side sample from its grid node to the sub-grid crossing of the scaled z (lowers
        the A6 cost, removes the grid quantisation).
    return_info : bool
        Also return a dict with the scale ``a`` and offset ``b`` (side z -> front z), the sampled
        splines and the DP cost on the grid.

    Returns
    -------
    t_f, t_s : ndarray, shape [n_samples]
        Monotone parameters, ``t[0] = 0``, ``t[-1] = 1``.
    cost : float
        A6 value ``sum_i |z_f(t_i^f) - (a z_s(t_i^s) + b)|`` in front pixels.
    info : dict, only with ``return_info``
    """
    spl_f, spl_s = view_spline(front_xy), view_spline(side_xy)
    t_f = np.linspace(0.0, 1.0, n_samples)
    tg = np.linspace(0.0, 1.0, n_side or n_samples)
    zf = spl_f(t_f)[:, 1]
    a, b = _zscale(zf, spl_s(tg)[:, 1])
    zs = a * spl_s(tg)[:, 1] + b
    k, grid_cost = monotone_align(zf, zs)
    t_s = _refine(zf, zs, tg, k) if refine else tg[k]
    xs = spl_s(t_s)
    cost = float(np.abs(zf - (a * xs[:, 1] + b)).sum())
    if not return_info:
        return t_f, t_s, cost
    return t_f, t_s, cost, dict(scale=a, offset=b, grid_cost=grid_cost,
                                front=spl_f(t_f), side=xs)


def _resample(p, n):
    """Resample a polyline [M, D] to ``n`` points equally spaced along its arc length."""
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))]
    u = np.linspace(0.0, s[-1], n)
    return np.stack([np.interp(u, s, p[:, d]) for d in range(p.shape[1])], axis=1)


def _view_check(xy, name, n_grid, min_z_range, monotone_tol):
    """Return (reason or '', z range, sampled z) for one view."""
    xy = np.asarray(xy, dtype=float)
    if xy.ndim != 2 or len(xy) < 3 or not np.isfinite(xy).all():
        return f"{name} view missing (NaN or < 3 points)", np.nan, None
    try:
        z = view_spline(xy)(np.linspace(0.0, 1.0, n_grid))[:, 1]
    except ValueError:
        return f"{name} view degenerate (fewer than 2 distinct points)", np.nan, None
    zr = float(z.max() - z.min())
    if zr < min_z_range:
        return f"{name} view flat in z (range {zr:.1f} px < {min_z_range:g})", zr, z
    w = z * np.sign(z[-1] - z[0] or 1.0)
    back = float((np.maximum.accumulate(w) - w).max()) / zr
    if back > monotone_tol:
        return (f"{name} view not monotone in z (backtrack {back:.1%} of range > "
                f"{monotone_tol:.0%})"), zr, z
    return "", zr, z


def reconstruct_frame(front_xy, side_xy, n_points=1000, n_samples=200, expected_ratio=1.0,
                      ratio_tol=0.3, monotone_tol=0.05, min_z_range=5.0, refine=True):
    """3D skeletal curve of one frame from its front and side skeletons.

    Parameters
    ----------
    front_xy, side_xy : array_like, shape [N_f, 2], [N_s, 2]
        Skeletons (x, row) in each camera's pixels, basal to tip; NaN marks a missing view.
    n_points : int
        Number N of output points, equally spaced along the 3D arc length.
    n_samples : int
        Grid size of the alignment (front and side).
    expected_ratio : float
        Expected ratio z_range_side / z_range_front (the cameras' magnification ratio).
    ratio_tol : float
        Flag when the observed ratio differs from ``expected_ratio`` by more than a factor
        ``1 + ratio_tol`` either way.
    monotone_tol : float
        Flag a view whose z goes back against its overall direction by more than this fraction of
        its z range.
    min_z_range : float
        Flag a view whose z range is below this (px): z no longer identifies the position.
    refine : bool
        Sub-grid refinement of the alignment (see :func:`align_views`).

    Returns
    -------
    points : ndarray, shape [n_points, 3]
        (x, y, z) in front-camera pixels: ``x = x_f``, ``y = scale * x_s``, ``z = row_f``;
        all NaN when flagged.
    info : dict
        ``status`` ('ok' | 'flagged'), ``reason`` ('' when ok), ``cost`` (mean |z mismatch| per
        aligned sample, px), ``z_range_front``, ``z_range_side`` (px, own camera), ``scale``,
        ``offset`` (side z -> front z).
    """
    nan = np.full((n_points, 3), np.nan)
    info = dict(status="flagged", reason="", cost=np.nan, z_range_front=np.nan,
                z_range_side=np.nan, scale=np.nan, offset=np.nan)
    rf, info["z_range_front"], _ = _view_check(front_xy, "front", n_samples, min_z_range,
                                               monotone_tol)
    rs, info["z_range_side"], _ = _view_check(side_xy, "side", n_samples, min_z_range,
                                              monotone_tol)
    if rf or rs:
        info["reason"] = "; ".join(r for r in (rf, rs) if r)
        return nan, info
    ratio = info["z_range_side"] / info["z_range_front"]
    if max(ratio / expected_ratio, expected_ratio / ratio) > 1.0 + ratio_tol:
        info["reason"] = (f"z-range ratio side/front {ratio:.3g} differs from expected "
                          f"{expected_ratio:.3g} by more than x{1 + ratio_tol:g}")
        return nan, info
    t_f, t_s, cost, al = align_views(front_xy, side_xy, n_samples=n_samples, refine=refine,
                                     return_info=True)
    a = al["scale"]
    p = np.column_stack([al["front"][:, 0], a * al["side"][:, 0], al["front"][:, 1]])
    info.update(status="ok", cost=cost / n_samples, scale=float(a), offset=float(al["offset"]))
    return _resample(p, n_points), info


def _load(src):
    """skeleton.npz contents (dir, file or dict) -> dict of arrays."""
    if isinstance(src, dict):
        return dict(src)
    p = Path(src)
    if p.is_dir():
        p = p / "skeleton.npz"
    if not p.is_file():
        raise InputError(f"{src}: no skeleton.npz found (run `sss skeletonize` on this view first)")
    with np.load(p, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def _views(d, arm):
    """(points [frames, N, 2], ok [frames], frame [frames]) of one arm of a skeleton dict."""
    pts = np.asarray(d["points"], dtype=float)
    if pts.ndim == 3:
        pts = pts[:, None]
    pts = pts[:, arm]
    ok = np.asarray(d.get("ok", np.isfinite(pts).all(axis=(1, 2))[:, None]))
    ok = ok[:, arm] if ok.ndim == 2 else ok
    frame = np.asarray(d.get("frame", np.arange(len(pts))), dtype=np.int64)
    return pts, ok.astype(bool), frame


def _raw_zrange(xy):
    z = xy[:, 1]
    return float(np.nanmax(z) - np.nanmin(z)) if np.isfinite(z).any() else np.nan


def reconstruct_3d(front, side, n_points=1000, arm=0, expected_ratio="median", **frame_kw):
    """3D skeletal curves for every frame present in both views.

    Parameters
    ----------
    front, side : str, Path or dict
        ``sss skeletonize`` output directory, its ``skeleton.npz``, or a dict with the same keys
        (``points`` [frames, arms, N, 2] or [frames, N, 2]; optional ``ok``, ``frame``, ``fps``).
    n_points : int
        N, points per output curve.
    arm : int
        Which arm of each skeleton to use.
    expected_ratio : float or 'median'
        Expected z_range_side / z_range_front; 'median' takes the median over frames where both
        views passed skeletonize (robust to the few wild frames it is meant to catch).
    **frame_kw
        Passed to :func:`reconstruct_frame` (``n_samples``, ``ratio_tol``, ``monotone_tol``,
        ``min_z_range``, ``refine``).

    Returns
    -------
    dict
        ``points`` float32 [frames, N, 3] (front pixels), ``ok`` bool [frames], ``frame`` int64
        [frames] (intersection of both views' frame indices, sorted), ``fps`` float, ``scale``
        float [frames], ``expected_ratio`` float, ``params`` dict, ``table`` DataFrame with columns
        frame, status, reason, z_range_front, z_range_side, cost.
    """
    df, ds = _load(front), _load(side)
    pf, okf, ff = _views(df, arm)
    ps, oks, fs = _views(ds, arm)
    frames, i_f, i_s = np.intersect1d(ff, fs, return_indices=True)
    if expected_ratio == "median":
        r = [_raw_zrange(ps[j]) / _raw_zrange(pf[i]) for i, j in zip(i_f, i_s)
             if okf[i] and oks[j]]
        r = np.asarray(r)[np.isfinite(r) & (np.asarray(r) > 0)] if r else np.array([])
        expected_ratio = float(np.median(r)) if len(r) else 1.0
    points = np.full((len(frames), n_points, 3), np.nan, dtype=np.float32)
    ok = np.zeros(len(frames), dtype=bool)
    scale = np.full(len(frames), np.nan)
    rows = []
    for n, (fr, i, j) in enumerate(zip(frames, i_f, i_s)):
        bad = [f"{v} view flagged by skeletonize" for v, o in (("front", okf[i]), ("side", oks[j]))
               if not o]
        if bad:
            rows.append(dict(frame=fr, status="flagged", reason="; ".join(bad),
                             z_range_front=_raw_zrange(pf[i]), z_range_side=_raw_zrange(ps[j]),
                             cost=np.nan))
            continue
        p, info = reconstruct_frame(pf[i], ps[j], n_points=n_points,
                                    expected_ratio=expected_ratio, **frame_kw)
        points[n], ok[n], scale[n] = p, info["status"] == "ok", info["scale"]
        rows.append({"frame": fr, **{c: info[c] for c in TABLE_COLUMNS[1:]}})
    table = pd.DataFrame(rows, columns=TABLE_COLUMNS).astype({"frame": np.int64})
    params = dict(n_points=n_points, arm=arm, expected_ratio=expected_ratio, **frame_kw)
    return dict(points=points, ok=ok, frame=frames.astype(np.int64),
                fps=float(df.get("fps", 0.0)), scale=scale, expected_ratio=expected_ratio,
                params=params, table=table)


def write_outputs(result, outdir):
    """Write ``skeleton3d.npz`` and ``stereo.csv`` (docs/formats.md) into ``outdir``.

    Parameters
    ----------
    result : dict
        Output of :func:`reconstruct_3d`.
    outdir : str or Path
        Created if missing.

    Returns
    -------
    dict
        Paths written, keys ``npz`` and ``csv``.
    """
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    npz, csv = out / "skeleton3d.npz", out / "stereo.csv"
    np.savez(npz, points=np.asarray(result["points"], dtype=np.float32),
             ok=np.asarray(result["ok"], dtype=bool),
             frame=np.asarray(result["frame"], dtype=np.int64),
             fps=np.float64(result.get("fps", 0.0)),
             params=np.str_(json.dumps(result.get("params", {}))))
    result["table"].to_csv(csv, index=False)
    return dict(npz=npz, csv=csv)


def run(front_dir, side_dir, outdir, n_points=1000, **kw):
    """``sss stereo FRONT_DIR SIDE_DIR -o OUTDIR``: reconstruct and write the outputs.

    Parameters
    ----------
    front_dir, side_dir : str or Path
        ``sss skeletonize`` output directories (each must hold ``skeleton.npz``).
    outdir : str or Path
        Output directory.
    n_points : int
        N, points per output curve.
    **kw
        Passed to :func:`reconstruct_3d`.

    Returns
    -------
    dict
        The :func:`reconstruct_3d` result.

    Raises
    ------
    sss.errors.InputError (a ValueError)
        If a directory lacks ``skeleton.npz``.
    """
    for name, d in (("front", front_dir), ("side", side_dir)):
        if not (Path(d) / "skeleton.npz").is_file():
            raise InputError(f"{name} directory {d} has no skeleton.npz "
                             f"(run `sss skeletonize VIDEO -o {d}` first)")
    result = reconstruct_3d(front_dir, side_dir, n_points=n_points, **kw)
    write_outputs(result, outdir)
    return result
