"""Benchmark of `sss stereo` on the synthetic two-camera arm: 3D error vs truth3d.npz, time per frame.

Usage
-----
    sss synth stereo_arm -o DIR --quick
    python benchmarks/bench_stereo.py DIR [--front-skel D] [--side-skel D] [-n N]

If the skeleton directories (default DIR/front_skel, DIR/side_skel) hold no skeleton.npz, both views
are skeletonized first with the parameters meta.json suggests. truth3d.npz is in the frame `sss
stereo` reconstructs in (front pixels; y = side column / side_scale), so errors are reported:

- direct: |recon_i - truth_i| with the truth resampled to N points by 3D arc length (no fit);
- after one global similarity fit (Umeyama: rotation, scale, translation over all ok frames), which
  absorbs a common offset or stretch of both 2D skeletons;
- distance of each reconstructed point to the truth curve (blind to a skeleton a few px longer or
  shorter at its ends than the truth centreline);
- the 2D error of each view's skeleton vs its own truth.npz (what the 3D step inherits).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from sss.stereo import reconstruct_3d


def resample(p, n):
    """Polyline [M, D] -> n points equally spaced by arc length."""
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))]
    u = np.linspace(0.0, s[-1], n)
    return np.stack([np.interp(u, s, p[:, d]) for d in range(p.shape[1])], axis=1)


def umeyama(src, dst):
    """Similarity ``dst ~ s R src + t`` (R orthogonal); src, dst [P, 3]."""
    ms, md = src.mean(0), dst.mean(0)
    A, B = src - ms, dst - md
    U, S, Vt = np.linalg.svd(B.T @ A / len(A))
    s = S.sum() / (A ** 2).sum(axis=1).mean()
    return s, U @ Vt, md - s * (U @ Vt) @ ms


def ensure_skeletons(synth_dir, skel_dirs):
    from sss.params import SkeletonParams
    from sss.run import skeletonize_video
    meta = json.loads((synth_dir / "meta.json").read_text())
    for view, d in skel_dirs.items():
        if not (d / "skeleton.npz").is_file():
            kw = dict(meta["skeletonize"][view])
            kw["basal"] = tuple(kw["basal"]) if kw.get("basal") else None
            skeletonize_video(next((synth_dir / view).glob("video.*")), d, SkeletonParams(**kw),
                              progress=False)


def stats(e):
    return f"mean {e.mean():.3f}, median {np.median(e):.3f}, p95 {np.percentile(e, 95):.3f}, max {e.max():.3f}"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("synth_dir", type=Path)
    ap.add_argument("--front-skel", type=Path)
    ap.add_argument("--side-skel", type=Path)
    ap.add_argument("-n", "--n-points", type=int, default=200)
    a = ap.parse_args(argv)
    skel = {"front": a.front_skel or a.synth_dir / "front_skel",
            "side": a.side_skel or a.synth_dir / "side_skel"}
    ensure_skeletons(a.synth_dir, skel)
    t0 = time.perf_counter()
    res = reconstruct_3d(skel["front"], skel["side"], n_points=a.n_points)
    dt = (time.perf_counter() - t0) / max(len(res["frame"]), 1)
    with np.load(a.synth_dir / "truth3d.npz") as z:
        truth = z["points"].astype(float)
    ok = res["ok"]
    frames = res["frame"][ok]
    T = np.stack([resample(truth[f], a.n_points) for f in frames])
    P = res["points"][ok].astype(float)
    direct = np.linalg.norm(P - T, axis=2)
    s, R, t = umeyama(T.reshape(-1, 3), P.reshape(-1, 3))
    fitted = np.linalg.norm(P - (s * T @ R.T + t), axis=2)
    to_curve = np.concatenate([cKDTree(resample(truth[f], 20 * a.n_points)).query(p)[0]
                               for f, p in zip(frames, P)])
    print(f"frames: {len(res['frame'])}, ok: {ok.sum()}, flagged: {(~ok).sum()}")
    if (~ok).any():
        print(res["table"].loc[~ok, ["frame", "reason"]].to_string(index=False))
    print(f"side scale: median {np.nanmedian(res['scale']):.4f} (side_scale in meta.json: "
          f"{json.loads((a.synth_dir / 'meta.json').read_text()).get('side_scale')})")
    print(f"3D error, direct (front px):           {stats(direct)}")
    print(f"3D error, after similarity fit (s={s:.4f}): {stats(fitted)}")
    print(f"3D distance to the truth curve:        {stats(to_curve)}")
    print(f"mean signed error per axis (x, y, z):  {np.round((P - T).mean(axis=(0, 1)), 3)}")
    for view, d in skel.items():
        with np.load(d / "skeleton.npz") as sk, np.load(a.synth_dir / view / "truth.npz") as tr:
            e2 = [np.linalg.norm(resample(sk["points"][i, 0].astype(float), a.n_points)
                                 - resample(tr["centerlines"][f, 0].astype(float), a.n_points), axis=1)
                  for i, f in enumerate(sk["frame"]) if sk["ok"][i, 0]]
        print(f"2D skeleton error, {view:5s} (own px):    {stats(np.concatenate(e2))}")
    print(f"time per frame (3D step, load included): {dt * 1e3:.1f} ms")
    return float(direct.mean())


if __name__ == "__main__":
    main()
