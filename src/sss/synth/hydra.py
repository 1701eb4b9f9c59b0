"""Hydra: a semi-transparent, blurry-edged body that elongates, contracts and bends (paper: Video S5).

The foot (basal disc, the basal point) sits near the bottom of the frame on a fixed row and slides
only slowly sideways; the body column rises from it. The length follows contraction bursts (a fast
contraction, then a slow re-elongation, every ``period_frames``) and the half-width scales as
1/sqrt(length) (constant volume). The bend is a slowly varying base tilt, a uniform bend and an
S-shaped component. Rendered with ``Style.transparent`` (opacity grows with thickness) and a strong blur.
Tentacles are not modelled (the skeletonizer follows the body column).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .render import (
    Style,
    case_setup,
    curve_from_angles,
    smooth_noise,
    smoothstep,
    write_case,
)

N_FRAMES = 600
QUICK_FRAMES = 150
M = 1000

STYLE = Style(background=190.0, body=115.0, gradient=0.08, texture=2.0, noise_sigma=2.5, blur_sigma=2.5,
              transparent=True, gradient_angle=80.0)
#: lengths as fractions of the frame height, angles in radians
PARAMS = dict(length_min=0.35, length_max=0.7, r_ref=0.03, period_frames=200.0, contraction_frames=40.0,
              tilt=0.15, bend=1.2, s_bend=0.5, foot_wander=0.01, foot_row=0.87, pixel_size_mm=0.03,
              nominal_fps=10.0)


def radius_profile(u: np.ndarray) -> np.ndarray:
    """Relative half-width at fractional arc length ``u`` from the foot: narrow foot, full column,
    slightly narrower head. [M], 1 at the column."""
    return 0.6 + 0.4 * smoothstep(u / 0.2) - 0.2 * smoothstep((u - 0.6) / 0.4)


def contraction(n_frames: int, period: float, fast: float, rng: np.random.Generator) -> np.ndarray:
    """Extension state in [0, 1] per frame (1 fully extended): a contraction over ``fast`` frames,
    re-elongation over 0.6 ``period``, then a hold; one cycle per ``period`` frames. [frames]"""
    t = np.arange(n_frames) + 0.05 * period * smooth_noise(rng, n_frames, 30.0)
    tau = np.mod(t / period + 0.6, 1.0)
    fraction = fast / period
    down = 1.0 - smoothstep(tau / fraction)
    up = smoothstep((tau - fraction) / 0.6)
    return np.where(tau < fraction, down, up)


def kinematics(n_frames: int, width: int, height: int, rng: np.random.Generator, time_scale: float = 1.0):
    """Centrelines [frames, M, 2] (foot first) and radius [frames, M], px. ``time_scale`` shortens
    the contraction cycle (quick mode: 0.5, so its short video still holds 1.5 cycles)."""
    p = PARAMS
    c = contraction(n_frames, p["period_frames"] * time_scale, p["contraction_frames"], rng)
    length = height * (p["length_min"] + (p["length_max"] - p["length_min"]) * c)  # [F]
    L_ref = height * 0.5 * (p["length_min"] + p["length_max"])
    r_col = p["r_ref"] * height * np.sqrt(L_ref / length)  # constant volume
    u = np.linspace(0.0, 1.0, M)
    a0, a1, a2 = (np.clip(smooth_noise(rng, n_frames, 50.0), -2, 2) / 2 for _ in range(3))
    theta = (-0.5 * np.pi + p["tilt"] * a0[:, None] + p["bend"] * a1[:, None] * u
             + p["s_bend"] * a2[:, None] * np.sin(np.pi * u))
    foot = np.stack([0.5 * width + p["foot_wander"] * width * smooth_noise(rng, n_frames, 80.0),
                     np.full(n_frames, p["foot_row"] * height)], axis=1)
    cl = curve_from_angles(foot, theta, (length / (M - 1))[:, None, None])
    return cl, r_col[:, None] * radius_profile(u)[None, :]


def generate(outdir, n_frames: int | None = None, seed: int = 0, quick: bool = False) -> dict:
    """Write the hydra case (video, truth, meta) into ``outdir``.

    Parameters
    ----------
    outdir : output directory.
    n_frames : frames (default 600, quick 150 with a half-length contraction cycle).
    seed : random seed.
    quick : 320 x 240 instead of 640 x 480.

    Returns
    -------
    meta dict (also in ``meta.json``).
    """
    width, height, n, rng = case_setup(quick, n_frames, N_FRAMES, QUICK_FRAMES, seed)
    scale = width / 640
    cl, r = kinematics(n, width, height, rng, time_scale=scale)
    lo, hi = (cl - r[..., None]).min(axis=(0, 1)), (cl + r[..., None]).max(axis=(0, 1))
    if lo.min() < 3 or hi[0] > width - 4 or hi[1] > height - 4:
        raise RuntimeError("hydra leaves the frame; reduce length_max or bend")
    style = replace(STYLE, blur_sigma=STYLE.blur_sigma * scale)
    foot_row = float(cl[0, 0, 1])
    meta = {
        "case": "hydra", "quick": bool(quick), "pixel_size_mm": PARAMS["pixel_size_mm"] / scale,
        "params": PARAMS, "time_lapse": True,
        "basal": "foot (first centreline point); its row is fixed, it slides slowly in x",
        "skeletonize": {"arms": 1, "basal_mode": "fixed-row", "basal_row": round(foot_row, 2),
                        "polarity": "dark", "threshold": "otsu", "epsilon": round(15 * scale, 1),
                        "n_points": 1000, "basal": [round(float(v), 2) for v in cl[0, 0]]},
    }
    return write_case(outdir, "hydra", cl[:, None], r[:, None], cl[:, 0], (height, width), style,
                      PARAMS["nominal_fps"], seed, meta)
