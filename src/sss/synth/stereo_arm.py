"""Two-camera arm: the soft arm moving out of plane, seen by a front and a side camera (issue 6).

The rod of :mod:`sss.synth.arm_physics` hangs from a two-axis servo: one axis swings it toward +x,
the other toward +y, each following its own random binary input (switching every tau_state frames,
the second input half a step later). Two orthographic cameras share the vertical axis:

- front camera, looking along +y: image x = world x, image row = world -z (down);
- side camera, looking along x: image x = world y, image row = world -z, with magnification
  ``SIDE_SCALE`` relative to the front camera (a known scale difference the 3D step must match).

``truth3d.npz`` holds ``points`` float32 [frames, M, 3] in front-camera pixel units: (x, y, z) with
x and z the front image column and row, and y the side image column divided by ``SIDE_SCALE``
(the frame `sss stereo` reconstructs in). Each view's 2D truth is the exact projection (`project`).
"""
from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

import numpy as np

from .arm_physics import (
    ArmParams,
    axis_rotation,
    dense_centerline,
    radius_profile,
    servo_trajectory,
    simulate,
)
from .files import save_npz, write_meta
from .render import write_case
from .soft_arm import (
    FPS,
    STYLE,
    TAU_STATE,
    M,
    binary_input,
    check_in_frame,
    suggested_epsilon,
)

N_FRAMES = 600
QUICK_FRAMES = 150
SIDE_SCALE = 0.9                       # side magnification / front magnification
AMPLITUDE_DEG = (14.0, 12.0)           # servo angles toward +x and +y
SLEW_S = 0.25
AXES = (np.array([0.0, -1.0, 0.0]), np.array([1.0, 0.0, 0.0]))  # +angle: toward +x, toward +y
#: front frame (H, W) px, arm length and basal row as fractions of H (side frame: same H, its own W)
GEOMETRY = dict(height=400, width=320, quick_height=240, quick_width=192, arm_frac_h=0.8,
                basal_row_frac_h=0.08)


def two_axis_pose(u: np.ndarray, fps: float = FPS, tau_state: int = TAU_STATE,
                  amplitude_deg=AMPLITUDE_DEG, slew_s: float = SLEW_S):
    """Pose function (see `arm_physics.Pose`) of a two-axis servo driven by u [K, 2] in {0, 1}.

    R(t) = R_a(theta_1) R_b(theta_2) with a = -y (swing toward +x), b = +x (toward +y); the second
    input switches half a step (tau_state / 2 frames) after the first.
    """
    u = np.asarray(u, float)
    t_step = tau_state / fps
    angles = [servo_trajectory(np.deg2rad(a) * (2.0 * u[:, i] - 1.0), t_step, slew_s)
              for i, a in enumerate(amplitude_deg)]
    delay = (0.0, 0.5 * t_step)

    def pose(t):
        (t1, d1), (t2, d2) = (angles[i](max(t - delay[i], 0.0)) for i in range(2))
        ra, rb = axis_rotation(AXES[0], t1), axis_rotation(AXES[1], t2)
        return ra @ rb, d1 * AXES[0] + ra @ (d2 * AXES[1])

    return pose


def views(h: int, w: int, px_per_m: float) -> dict:
    """Camera description: front and side images of the 3D truth frame (front px units).

    A view maps a 3D point (x, y, z) to image (col, row) = scale * (p[axis], z - z0) + (c0, row0),
    with ``axis`` 0 (x) for the front and 1 (y) for the side.
    """
    row0 = float(round(GEOMETRY["basal_row_frac_h"] * h))
    c0 = 0.5 * (w - 1)
    return {"front": {"axis": 0, "scale": 1.0, "c0": 0.0, "row0": row0, "z0": row0, "frame_size": [w, h],
                      "looks_along": "+y", "image_x": "world x"},
            "side": {"axis": 1, "scale": SIDE_SCALE, "c0": 0.0, "row0": row0, "z0": row0,
                     "frame_size": [w, h], "looks_along": "x", "image_x": "world y"},
            "px_per_m_front": px_per_m, "basal_3d": [c0, c0 / SIDE_SCALE, row0]}


def project(points: np.ndarray, view: dict) -> np.ndarray:
    """Orthographic image (x, y) px [..., 2] of 3D truth points [..., 3] in one view (see `views`)."""
    col = view["c0"] + view["scale"] * points[..., view["axis"]]
    row = view["row0"] + view["scale"] * (points[..., 2] - view["z0"])
    return np.stack([col, row], axis=-1)


def truth_points(nodes: np.ndarray, px_per_m: float, basal_3d, m: int = M) -> np.ndarray:
    """Dense 3D centrelines float32 [F, m, 3] (front px units, z = front row) from nodes [F, n+1, 3] m."""
    p = np.stack([nodes[..., 0], nodes[..., 1], -nodes[..., 2]], axis=-1).astype(np.float64)
    p = np.asarray(basal_3d) + px_per_m * p
    return np.stack([dense_centerline(q, m) for q in p]).astype(np.float32)


def generate(outdir, n_frames: int | None = None, seed: int = 0, quick: bool = False,
             params: ArmParams = ArmParams()) -> dict:
    """Simulate the two-axis arm and write front/, side/, truth3d.npz and meta.json into ``outdir``.

    Parameters
    ----------
    outdir : output directory.
    n_frames : frames (default 600, quick 150).
    seed : random seed (inputs, pixel noise).
    quick : smaller frames (192 x 240) and the quick length.
    params : rod parameters.

    Returns
    -------
    meta dict (also in ``meta.json``).
    """
    g = GEOMETRY
    h, w = (g["quick_height"], g["quick_width"]) if quick else (g["height"], g["width"])
    n = int(n_frames or (QUICK_FRAMES if quick else N_FRAMES))
    rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(1)[0])
    u = np.stack([binary_input(-(-n // TAU_STATE) + 1, rng) for _ in range(2)], axis=1)
    nodes = simulate(params, two_axis_pose(u), n, FPS)
    px_per_m = g["arm_frac_h"] * h / params.length
    cams = views(h, w, px_per_m)
    pts = truth_points(nodes, px_per_m, cams["basal_3d"])
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    save_npz(out / "truth3d.npz", points=pts, fps=np.float64(FPS))
    r_front = px_per_m * radius_profile(np.linspace(0.0, 1.0, M), params)
    view_meta = {}
    for k, (name, cam) in enumerate((v, cams[v]) for v in ("front", "side")):
        cl = project(pts, cam).astype(np.float32)
        r = (cam["scale"] * r_front).astype(np.float32)
        check_in_frame(cl, r, (h, w))
        meta_v = {"case": "stereo_arm", "view": name, "quick": bool(quick), "camera": cam,
                  "pixel_size_mm": 1e3 / (cam["scale"] * px_per_m),
                  "skeletonize": {"arms": 1, "basal_mode": "fixed-row",
                                  "basal": [float(v) for v in cl[0, 0]], "polarity": "dark",
                                  "threshold": "otsu", "epsilon": suggested_epsilon(cl), "n_points": 1000}}
        view_meta[name] = write_case(out / name, "stereo_arm", cl[:, None], np.broadcast_to(r, (n, 1, M)),
                                     cl[:, 0], (h, w), STYLE, FPS, seed + 1 + k, meta_v)
    np.savetxt(out / "input.csv", np.c_[np.arange(n), u[np.arange(n) // TAU_STATE]], fmt="%d",
               delimiter=",", header="frame,u_x,u_y", comments="")
    meta = {"generator": "sss.synth.stereo_arm", "case": "stereo_arm", "seed": int(seed), "quick": bool(quick),
            "fps": FPS, "n_frames": n, "tau_state": TAU_STATE, "side_scale": SIDE_SCALE,
            "views": {"front": "front", "side": "side", **cams},
            "servo": {"amplitude_deg": list(AMPLITUDE_DEG), "slew_s": SLEW_S,
                      "input": "input.csv: u_x swings toward +x, u_y toward +y (half a step later)"},
            "physics": asdict(params),
            "truth3d": "points [frames, M, 3]: x, z = front column, row; y = side column / side_scale",
            "skeletonize": {v: view_meta[v]["skeletonize"] for v in ("front", "side")}}
    meta = json.loads(json.dumps(meta, default=float))
    write_meta(out / "meta.json", meta)
    return meta
