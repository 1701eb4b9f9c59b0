"""Dead trout "swimming" behind a D-shaped cylinder (the Karman gait; paper: 178 frames).

Top view of a passive, inextensible fish body: the head is on the LEFT and the fish faces left
(upstream, -x); the tail extends to the right. A travelling wave runs from head to tail with a lateral
amplitude that grows toward the tail and a body wavelength longer than the body (the Karman gait of
Beal et al. 2006), the head slaloms laterally and drifts slowly. The lateral-displacement wave is turned
into tangent angles and integrated, so the body length is exactly constant.

Extra output: ``basal_track.csv`` (frame, x, y): the true head point plus Gaussian annotation noise, as
the paper's hand-annotated head track.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .render import Style, case_setup, curve_from_angles, smooth_noise, write_case

N_FRAMES = 178
QUICK_FRAMES = 100
M = 1000

STYLE = Style(background=185.0, body=70.0, gradient=0.2, texture=5.0, noise_sigma=3.0, blur_sigma=1.0)
#: geometry and gait, lengths as fractions of the body length L (L = 0.5 frame width)
PARAMS = dict(body_length_frac_width=0.5, r_max=0.06, r_head=0.033, r_tail=0.008, wavelength=1.4,
              amp_head=0.06, amp_tail=0.22, period_frames=45.0, drift=0.08, annotation_sigma_px=0.5,
              pixel_size_mm=0.35)


def radius_profile(u: np.ndarray, L: float) -> np.ndarray:
    """Half-width of the fish, px, at fractional arc length ``u`` in [0, 1] from the head.

    Blunt head (r_head at the head point, round cap), widest at u = 0.2 (r_max), tapering to the
    caudal peduncle and tail (r_tail).
    """
    p = PARAMS
    rise = p["r_head"] + (p["r_max"] - p["r_head"]) * np.sin(0.5 * np.pi * np.clip(u / 0.2, 0, 1))
    fall = p["r_tail"] + (p["r_max"] - p["r_tail"]) * np.cos(0.5 * np.pi * np.clip((u - 0.2) / 0.8, 0, 1)) ** 1.3
    return L * np.where(u < 0.2, rise, fall)


def kinematics(n_frames: int, width: int, height: int, rng: np.random.Generator):
    """Centrelines [frames, M, 2] (head first) and radius [M], px."""
    p = PARAMS
    L = p["body_length_frac_width"] * width
    u = np.linspace(0.0, 1.0, M)
    t = np.arange(n_frames, dtype=np.float64)
    phase = 2 * np.pi * t / p["period_frames"] + 0.25 * smooth_noise(rng, n_frames, 20.0)
    amp = (p["amp_head"] + (p["amp_tail"] - p["amp_head"]) * u ** 2) * L  # [M]
    k = 2 * np.pi / (p["wavelength"] * L)
    s = u * L
    # lateral wave h(s, t) = amp(s) sin(k s - phase(t)); its slope gives the tangent angle
    arg = k * s[None, :] - phase[:, None]
    dh = np.gradient(amp)[None, :] / (s[1] - s[0]) * np.sin(arg) + amp[None, :] * k * np.cos(arg)
    heading = 0.05 * smooth_noise(rng, n_frames, 30.0)  # slow yaw of the body axis, rad
    theta = heading[:, None] + np.arctan(dh)  # body axis along +x (head left)
    # head: slow upstream drift and back, lateral slalom of the wave at s = 0, small wander
    x_head = (0.22 * width - p["drift"] * width * np.sin(np.pi * t / max(n_frames - 1, 1))
              + 0.005 * width * smooth_noise(rng, n_frames, 25.0))
    y_head = 0.5 * height + amp[0] * np.sin(-phase) + 0.005 * width * smooth_noise(rng, n_frames, 25.0)
    cl = curve_from_angles(np.stack([x_head, y_head], axis=1), theta, L / (M - 1))
    return cl, radius_profile(u, L)


def generate(outdir, n_frames: int | None = None, seed: int = 0, quick: bool = False) -> dict:
    """Write the dead-trout case (video, truth, meta, basal_track.csv) into ``outdir``.

    Parameters
    ----------
    outdir : output directory.
    n_frames : frames (default 178, quick 100).
    seed : random seed (gait jitter, drift, annotation and sensor noise).
    quick : 320 x 240 instead of 640 x 480.

    Returns
    -------
    meta dict (also in ``meta.json``).
    """
    width, height, n, rng = case_setup(quick, n_frames, N_FRAMES, QUICK_FRAMES, seed)
    cl, r = kinematics(n, width, height, rng)
    lo, hi = (cl - r[None, :, None]).min(axis=(0, 1)), (cl + r[None, :, None]).max(axis=(0, 1))
    if lo.min() < 2 or hi[0] > width - 3 or hi[1] > height - 3:
        raise RuntimeError("trout leaves the frame; reduce drift/amplitude")
    basal = cl[:, 0]
    sigma = PARAMS["annotation_sigma_px"]
    track = basal + rng.normal(0.0, sigma, basal.shape)
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "basal_track.csv", "w") as f:
        f.write("frame,x,y\n")
        for i, (x, y) in enumerate(track):
            f.write(f"{i},{x:.3f},{y:.3f}\n")
    scale = width / 640
    meta = {
        "case": "dead_trout", "quick": bool(quick),
        "pixel_size_mm": PARAMS["pixel_size_mm"] / scale,
        "params": PARAMS, "orientation": "head on the left, facing left (-x); tail to the right",
        "basal": "head point (first centreline point), r_head inside the snout",
        "extra_files": ["basal_track.csv"],
        "skeletonize": {"arms": 1, "basal_mode": "track", "basal_track": "basal_track.csv",
                        "polarity": "dark", "threshold": "otsu", "epsilon": round(15 * scale, 1),
                        "n_points": 1000},
    }
    return write_case(out, "trout", cl[:, None], np.broadcast_to(r, (n, 1, M)), basal,
                      (height, width), STYLE, 30.0, seed, meta)
