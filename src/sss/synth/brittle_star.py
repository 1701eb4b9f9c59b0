"""Five-armed brittle star rowing across the frame (paper: 843 frames, Fig. 2B).

A dark disc and five tapering arms, numbered 1..5 clockwise on screen from the upper arm (arm 1 points
up, -y). The star moves the way Wakita et al. describe: one arm leads (arm 2 until the switch frame,
about frame 500 of 843, then arm 3), the two arms adjacent to the leader row in synchrony as a mirror
pair (root swing plus a lagging bend, power stroke away from the leader), the two rear arms wander
slowly and independently, and the disc drifts in the leading arm's direction, pulsed by the strokes.
Between the two regimes the motion is blended over ``blend_frames``.

Truth: one centreline per arm from the disc centre (the basal point) to the arm tip, straight and
radial inside the disc. The radius inside the disc is the arm's root half-width; the disc itself
(radius ``disc_radius`` px) is drawn but not part of ``truth.npz`` (it is in ``meta.json``).
Extra output: ``leading_arm.csv`` (frame, arm), arm numbers 1-based.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.spatial.distance import cdist

from .render import (
    Style,
    case_setup,
    curve_from_angles,
    smooth_noise,
    smoothstep,
    write_case,
)

N_FRAMES = 843
QUICK_FRAMES = 200
M = 1000
ARMS = 5

STYLE = Style(background=205.0, body=55.0, gradient=0.15, texture=4.0, noise_sigma=3.0, blur_sigma=0.9)
#: lengths in px at 640 x 480 (scaled with the frame), angles in degrees, times in frames
PARAMS = dict(disc_radius=26.0, arm_length=150.0, r_root=7.5, r_tip=1.8, period=90.0,
              stroke_deg=20.0, bend_rad=0.5, bend_lag_rad=1.2, lead_wiggle_deg=4.0,
              rear_wiggle_deg=7.0, rear_bend_rad=0.25, turn_deg=3.0, drift_px=150.0,
              switch_fraction=500.0 / 843.0, blend_frames=40.0, leaders=(2, 3), min_gap_px=1.5,
              pixel_size_mm=0.1)


def base_angles() -> np.ndarray:
    """Rest direction of arms 1..5, radians from +x with y down (arm 1 up, then clockwise). [5]"""
    return -0.5 * np.pi + np.arange(ARMS) * 2 * np.pi / ARMS


def arm_radius(s: np.ndarray, p: dict) -> np.ndarray:
    """Half-width along an arm at distance ``s`` (px, from the disc centre): root width inside the
    disc, then a linear taper to the tip. [M]"""
    u = np.clip((s - p["disc_radius"]) / (p["arm_length"] - p["disc_radius"]), 0, 1)
    return p["r_root"] + (p["r_tip"] - p["r_root"]) * u


def _role_motion(leader: int, phase: np.ndarray, amp: np.ndarray, noise: dict, p: dict):
    """Root swing psi [arms, frames] (rad) and bend amplitude/phase for one leading arm (0-based).

    Returns psi [A, F] and bend [A, F] (tip tangent offset, rad; for the rowing pair an amplitude
    that kinematics() multiplies by the lagged stroke).
    """
    F = len(phase)
    psi = np.zeros((ARMS, F))
    bend = np.zeros((ARMS, F))
    stroke = np.sin(phase) + 0.25 * np.sin(2 * phase)  # asymmetric rowing waveform
    for k in range(ARMS):
        rel = (k - leader) % ARMS  # 0 leader, 1 clockwise neighbour, 4 counter-clockwise, 2/3 rear
        if rel == 0:
            psi[k] = np.deg2rad(p["lead_wiggle_deg"]) * noise["psi"][k]
            bend[k] = 0.5 * p["rear_bend_rad"] * noise["bend"][k]
        elif rel in (1, 4):  # mirror pair: + is clockwise, away from the leader for rel == 1
            sign = 1.0 if rel == 1 else -1.0
            psi[k] = sign * np.deg2rad(p["stroke_deg"]) * amp * stroke
            bend[k] = sign * p["bend_rad"] * amp  # modulated by the lagged stroke in kinematics()
        else:
            psi[k] = np.deg2rad(p["rear_wiggle_deg"]) * noise["psi"][k]
            bend[k] = p["rear_bend_rad"] * noise["bend"][k]
    return psi, bend


def kinematics(n_frames: int, scale: float, rng: np.random.Generator, p: dict = PARAMS):
    """Arm centrelines relative to the disc centre and the disc centre path.

    Returns
    -------
    rel : [frames, 5, M, 2] centrelines minus the disc centre, px.
    centre : [frames, 2] disc centre path (starting at the origin), px.
    radius : [M] arm half-width, px.
    leading : [frames] int, leading arm (1-based).
    """
    p = {k: (v * scale if k in ("disc_radius", "arm_length", "r_root", "r_tip", "drift_px")
             else v) for k, v in p.items()}
    p["r_tip"] = max(p["r_tip"], 1.2)  # keep the tips visible through blur at small scales
    F = n_frames
    t = np.arange(F, dtype=np.float64)
    phase = 2 * np.pi * t / p["period"] + 0.3 * smooth_noise(rng, F, 30.0)
    amp = 1.0 + 0.15 * smooth_noise(rng, F, 60.0)
    noise = {"psi": np.clip(smooth_noise(rng, F, 40.0, ARMS), -2, 2) / 2,
             "bend": np.clip(smooth_noise(rng, F, 40.0, ARMS), -2, 2) / 2}
    switch = p["switch_fraction"] * F
    w = smoothstep((t - switch + 0.5 * p["blend_frames"]) / p["blend_frames"])  # 0: first leader
    l0, l1 = (a - 1 for a in p["leaders"])
    psi0, bend0 = _role_motion(l0, phase, amp, noise, p)
    psi1, bend1 = _role_motion(l1, phase, amp, noise, p)
    psi = (1 - w) * psi0 + w * psi1
    turn = np.deg2rad(p["turn_deg"]) * smooth_noise(rng, F, 80.0)

    s = np.linspace(0.0, p["arm_length"], M)
    u = np.clip((s - p["disc_radius"]) / (p["arm_length"] - p["disc_radius"]), 0, 1)  # [M]
    # rowing pair: the bend travels from root to tip with a lag; other arms: quasi-static bend
    lagged = np.sin(phase[None, :, None] - p["bend_lag_rad"] * u[None, None, :])  # [1, F, M]
    pair0 = np.array([(k - l0) % ARMS in (1, 4) for k in range(ARMS)])[:, None, None]
    pair1 = np.array([(k - l1) % ARMS in (1, 4) for k in range(ARMS)])[:, None, None]
    shape0 = np.where(pair0, lagged, 1.0) * bend0[:, :, None]
    shape1 = np.where(pair1, lagged, 1.0) * bend1[:, :, None]
    bend_field = ((1 - w)[None, :, None] * shape0 + w[None, :, None] * shape1) * u[None, None, :] ** 1.5
    theta = (base_angles()[:, None, None] + turn[None, :, None] + psi[:, :, None] + bend_field)
    rel = curve_from_angles(np.zeros((ARMS, F, 2)), theta, s[1] - s[0]).transpose(1, 0, 2, 3)

    lead_angle = (1 - w) * base_angles()[l0] + w * base_angles()[l1] + turn
    speed = 1.0 + 0.7 * np.sin(phase)  # pulsed by the strokes
    speed *= p["drift_px"] / speed.sum()
    vel = np.stack([np.cos(lead_angle), np.sin(lead_angle)], axis=1) * speed[:, None]
    centre = np.concatenate([[[0.0, 0.0]], np.cumsum(vel[:-1], axis=0)])
    leading = np.where(t < switch, p["leaders"][0], p["leaders"][1]).astype(np.int64)
    return rel, centre, arm_radius(s, p), leading, p


def min_arm_gap(centerlines: np.ndarray, radius: np.ndarray, basal: np.ndarray, r_exclude: float,
                every: int = 10) -> np.ndarray:
    """Smallest surface-to-surface distance between different arms, per frame, px.

    Only arm points farther than ``r_exclude`` from the basal point count (the arms merge in the disc).

    Parameters
    ----------
    centerlines : [frames, arms, M, 2];  radius : [frames, arms, M];  basal : [frames, 2].
    every : use every ``every``-th centreline point.

    Returns
    -------
    [frames] minimum gap (negative where two arms overlap).
    """
    c = centerlines[:, :, ::every].astype(np.float64)
    r = radius[:, :, ::every].astype(np.float64)
    F, A, P, _ = c.shape
    arm = np.repeat(np.arange(A), P)
    out = np.full(F, np.inf)
    for f in range(F):
        pts, rad = c[f].reshape(-1, 2), r[f].reshape(-1)
        keep = np.linalg.norm(pts - basal[f], axis=1) > r_exclude
        pts, rad, lab = pts[keep], rad[keep], arm[keep]
        d = cdist(pts, pts) - rad[:, None] - rad[None, :]
        d[lab[:, None] == lab[None, :]] = np.inf
        out[f] = d.min() if d.size else np.inf
    return out


def generate(outdir, n_frames: int | None = None, seed: int = 0, quick: bool = False) -> dict:
    """Write the brittle-star case (video, truth, meta, leading_arm.csv) into ``outdir``.

    Parameters
    ----------
    outdir : output directory.
    n_frames : frames (default 843, quick 200); the leader switch stays at 500/843 of the length.
    seed : random seed.
    quick : 320 x 240 instead of 640 x 480.

    Returns
    -------
    meta dict (also in ``meta.json``).
    """
    width, height, n, rng = case_setup(quick, n_frames, N_FRAMES, QUICK_FRAMES, seed)
    scale = width / 640
    rel, centre, r, leading, p = kinematics(n, scale, rng)
    # centre the whole trajectory (arms included) in the frame
    pts = rel + centre[:, None, None, :]
    lo, hi = pts.min(axis=(0, 1, 2)) - p["r_root"], pts.max(axis=(0, 1, 2)) + p["r_root"]
    shift = np.array([width, height]) / 2 - (lo + hi) / 2
    centre = centre + shift
    cl = rel + centre[:, None, None, :]
    lo, hi = lo + shift, hi + shift
    if lo.min() < 3 or hi[0] > width - 4 or hi[1] > height - 4:
        raise RuntimeError("brittle star leaves the frame; reduce drift_px or arm_length")
    radius = np.broadcast_to(r, (n, ARMS, M))
    gap = min_arm_gap(cl, radius, centre, p["disc_radius"])
    if gap.min() < p["min_gap_px"] * scale:
        raise RuntimeError(f"brittle star arms come within {gap.min():.2f} px of each other")
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "leading_arm.csv", "w") as f:
        f.write("frame,arm\n")
        f.writelines(f"{i},{a}\n" for i, a in enumerate(leading))
    switch = int(np.argmax(leading != leading[0])) if np.any(leading != leading[0]) else None
    meta = {
        "case": "brittle_star", "quick": bool(quick), "pixel_size_mm": PARAMS["pixel_size_mm"] / scale,
        "params": PARAMS, "disc_radius_px": p["disc_radius"],
        "arm_order": "arm 1 points up (-y), arms 1..5 clockwise on screen",
        "basal": "disc centre (first point of every arm centreline)",
        "leading_arm": {"arms": list(PARAMS["leaders"]), "switch_frame": switch,
                        "file": "leading_arm.csv"},
        "min_arm_gap_px": float(gap.min()), "extra_files": ["leading_arm.csv"],
        "skeletonize": {"arms": ARMS, "basal_mode": "max-distance", "polarity": "dark",
                        "threshold": "otsu", "epsilon": round(15 * scale, 1), "n_points": 1000,
                        "basal": [round(float(v), 2) for v in centre[0]]},
    }
    disc_r = np.array([p["disc_radius"]])
    return write_case(out, "brittle_star", cl, radius, centre, (height, width), STYLE, 30.0,
                      seed, meta, extra=lambda i: ([centre[i][None]], [disc_r]))
