"""Soft octopus arm: a silicone arm hanging in a water tank from a servo, with 10 bend sensors.

Side view (camera looking along the world y axis): the servo at the top of the frame, the arm hanging
down, so the basal point is a fixed point on one image row (skeletonize with basal_mode "fixed-row").
The arm is the Cosserat rod of :mod:`sss.synth.arm_physics`; the servo turns the arm's base about the
viewing axis to +A or -A following a random binary input u(t) that switches every tau_state = 11
frames, with a smooth slew. Ten bend sensors read the local curvature through a first-order lag, a
gain spread, an offset, a mild nonlinearity, noise and a 10-bit ADC.

Extra outputs: ``input.csv`` (frame, u), ``sensors.csv`` (frame, s0..s9, volts),
``sensor_positions.json`` (arc-length fraction of each sensor, 0 at the servo).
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
    planar_curvature,
    radius_profile,
    servo_trajectory,
    simulate,
)
from .render import Style, write_case

FPS = 30.0
TAU_STATE = 11
WASHOUT_STEPS, TRAIN_STEPS, EVAL_STEPS = 100, 1250, 1250
N_FRAMES = (WASHOUT_STEPS + TRAIN_STEPS + EVAL_STEPS) * TAU_STATE  # 28,600
QUICK_FRAMES = 200 * TAU_STATE
M = 1000
AMPLITUDE_DEG = 20.0   # servo angle for u = 1 (+A) and u = 0 (-A)
SLEW_S = 0.2           # duration of one servo transition
VIEW_AXIS = np.array([0.0, -1.0, 0.0])  # servo axis; +angle swings the arm toward +x (image right)
STYLE = Style(background=190.0, body=75.0, gradient=0.15, texture=4.0, noise_sigma=2.5, blur_sigma=0.8)
#: frame (H, W) px, arm length and basal row as fractions of H
GEOMETRY = dict(height=480, width=400, quick_height=240, quick_width=200, arm_frac_h=0.79,
                basal_row_frac_h=0.085)
#: bend-sensor model: lag time constants (s), gain (V per 1/m) with a log-normal spread, offsets (V),
#: quadratic nonlinearity (fraction at |kappa| = kappa_ref), white noise (V), ADC (bits over 0..5 V)
SENSORS = dict(n=10, tau_s=(0.04, 0.12), gain=0.08, gain_spread=0.25, offset=2.5, offset_spread=0.15,
               quadratic=0.1, kappa_ref=10.0, noise=0.01, adc_bits=10, vref=5.0)


def sensor_positions(n: int = SENSORS["n"]) -> np.ndarray:
    """Arc-length fractions [n] of the sensor centres: the middles of n equal segments."""
    return (np.arange(n) + 0.5) / n


def binary_input(n_steps: int, rng: np.random.Generator) -> np.ndarray:
    """Random binary input u [n_steps] in {0, 1}, one value per tau_state interval (int8)."""
    return rng.integers(0, 2, n_steps).astype(np.int8)


def planar_pose(u: np.ndarray, fps: float = FPS, tau_state: int = TAU_STATE,
                amplitude_deg: float = AMPLITUDE_DEG, slew_s: float = SLEW_S):
    """Servo pose function (see `arm_physics.Pose`) for the input u [K]: angle +-A about the view axis.

    After the last input step the servo holds its angle.
    """
    levels = np.deg2rad(amplitude_deg) * (2.0 * np.asarray(u, float) - 1.0)
    angle = servo_trajectory(levels, tau_state / fps, slew_s)

    def pose(t):
        th, thd = angle(t)
        return axis_rotation(VIEW_AXIS, th), thd * VIEW_AXIS

    return pose


def world_to_image(points: np.ndarray, scale: float, basal_px: tuple[float, float]) -> np.ndarray:
    """Side-view projection: world (x, ., z) m -> image (x, y) px, y down, base at `basal_px`.

    points : [..., 3] (m); scale : px per m. Returns [..., 2] float.
    """
    return np.stack([basal_px[0] + scale * points[..., 0], basal_px[1] - scale * points[..., 2]], axis=-1)


def curvature_at(nodes: np.ndarray, p: ArmParams, s_frac: np.ndarray) -> np.ndarray:
    """True signed curvature (1/m, in the x-z plane) at arc-length fractions `s_frac` [S].

    nodes : [F, n + 1, 3] (m). Interpolates the node curvature linearly in arc length; returns [F, S].
    """
    kappa = planar_curvature(nodes[..., [0, 2]].astype(np.float64), p.length / p.n_elements)
    s_nodes = np.arange(1, p.n_elements) / p.n_elements
    return np.stack([np.interp(s_frac, s_nodes, k) for k in kappa])


def sensor_response(kappa: np.ndarray, fps: float, rng: np.random.Generator, cfg: dict = SENSORS):
    """Bend-sensor readings (V) from the true curvature at each sensor.

    v = offset + g * (y + q * y |y| / kappa_ref) + noise, quantised to the ADC, where y follows the
    curvature with a first-order lag, dy/dt = (kappa - y) / tau (exact for a piecewise-constant kappa
    between frames). Per-sensor tau, g and offset are drawn once from `rng`.

    Parameters
    ----------
    kappa : [F, S] curvature (1/m) at each sensor.
    fps : frame rate (1/s).
    rng : random generator (sensor constants, then the noise).

    Returns
    -------
    (signals float32 [F, S] in V, constants dict of lists tau_s, gain_v_per_inv_m, offset_v).
    """
    n = kappa.shape[1]
    tau = rng.uniform(*cfg["tau_s"], n)
    gain = cfg["gain"] * np.exp(cfg["gain_spread"] * rng.standard_normal(n))
    offset = cfg["offset"] + cfg["offset_spread"] * rng.standard_normal(n)
    a = np.exp(-1.0 / (fps * tau))
    y = np.empty_like(kappa, dtype=np.float64)
    y[0] = kappa[0]
    for f in range(1, len(kappa)):
        y[f] = a * y[f - 1] + (1.0 - a) * kappa[f]
    v = offset + gain * (y + cfg["quadratic"] * y * np.abs(y) / cfg["kappa_ref"])
    v = v + cfg["noise"] * rng.standard_normal(v.shape)
    lsb = cfg["vref"] / 2 ** cfg["adc_bits"]
    v = np.clip(np.round(v / lsb) * lsb, 0.0, cfg["vref"])
    return v.astype(np.float32), {"tau_s": tau.tolist(), "gain_v_per_inv_m": gain.tolist(),
                                  "offset_v": offset.tolist()}


def centerlines_px(nodes: np.ndarray, project, m: int = M) -> np.ndarray:
    """Dense image centrelines float32 [F, m, 2] from rod nodes [F, n + 1, 3] via ``project(nodes)``."""
    xy = project(nodes.astype(np.float64))
    out = np.empty((len(nodes), m, 2), np.float32)
    for f in range(len(nodes)):
        out[f] = dense_centerline(xy[f], m)
    return out


def suggested_epsilon(cl: np.ndarray) -> float:
    """Search radius epsilon (px) for the skeletonizer: 1.5 x the largest tip step between frames + 4 px.

    cl : [F, M, 2] centrelines, px. The arm's tip moves up to ~30 px per frame at full size.
    """
    step = np.linalg.norm(np.diff(cl[:, -1], axis=0), axis=1).max() if len(cl) > 1 else 0.0
    return float(np.ceil(1.5 * step + 4.0))


def check_in_frame(cl: np.ndarray, radius: np.ndarray, shape: tuple[int, int], margin: float = 2.0) -> None:
    """Raise RuntimeError when the body (centrelines [F, M, 2], radius [M] px) leaves the frame (H, W)."""
    lo = (cl - radius[None, :, None]).min(axis=(0, 1))
    hi = (cl + radius[None, :, None]).max(axis=(0, 1))
    if lo.min() < margin or hi[0] > shape[1] - 1 - margin or hi[1] > shape[0] - 1 - margin:
        raise RuntimeError(f"arm leaves the frame (bbox {lo.round(1)}..{hi.round(1)}, frame {shape})")


def generate(outdir, n_frames: int | None = None, seed: int = 0, quick: bool = False,
             params: ArmParams = ArmParams(), progress: bool = False) -> dict:
    """Simulate, render and write the soft-arm case into ``outdir``.

    Parameters
    ----------
    outdir : output directory.
    n_frames : frames (default 2600 x 11 = 28,600; quick 200 x 11 = 2,200).
    seed : random seed (input sequence, sensor constants, sensor and pixel noise).
    quick : half-size frames (200 x 240) and the quick length.
    params : rod parameters (see docs/soft_arm_physics.md).
    progress : show a progress bar for the simulation.

    Returns
    -------
    meta dict (also written to ``meta.json``).
    """
    g = GEOMETRY
    h, w = (g["quick_height"], g["quick_width"]) if quick else (g["height"], g["width"])
    n = int(n_frames or (QUICK_FRAMES if quick else N_FRAMES))
    rng_u, rng_s, rng_v = (np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(3))
    u = binary_input(-(-n // TAU_STATE), rng_u)
    nodes = simulate(params, planar_pose(u), n, FPS, progress=progress)

    scale = g["arm_frac_h"] * h / params.length
    basal_px = (0.5 * (w - 1), round(g["basal_row_frac_h"] * h))
    cl = centerlines_px(nodes, lambda x: world_to_image(x, scale, basal_px))
    radius = (scale * radius_profile(np.linspace(0.0, 1.0, M), params)).astype(np.float32)
    check_in_frame(cl, radius, (h, w))

    s_pos = sensor_positions()
    signals, constants = sensor_response(curvature_at(nodes, params, s_pos), FPS, rng_s)
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    frames = np.arange(n)
    u_frames = u[frames // TAU_STATE]
    np.savetxt(out / "input.csv", np.c_[frames, u_frames], fmt="%d", delimiter=",", header="frame,u",
               comments="")
    np.savetxt(out / "sensors.csv", np.c_[frames, signals], fmt=["%d"] + ["%.4f"] * len(s_pos),
               delimiter=",", header="frame," + ",".join(f"s{i}" for i in range(len(s_pos))), comments="")
    (out / "sensor_positions.json").write_text(json.dumps(
        {"arc_length_fraction": s_pos.tolist(), "from": "servo (basal point) = 0, tip = 1"}, indent=2) + "\n")

    meta = {
        "case": "soft_arm", "quick": bool(quick), "tau_state": TAU_STATE,
        "steps": {"washout": WASHOUT_STEPS, "train": TRAIN_STEPS, "eval": EVAL_STEPS,
                  "total": int(len(u))},
        "pixel_size_mm": 1e3 / scale, "px_per_m": scale,
        "view": "side view along the servo axis; servo at the top, arm hanging down (+y)",
        "servo": {"amplitude_deg": AMPLITUDE_DEG, "slew_s": SLEW_S,
                  "mapping": "u=1 -> +A (tip toward +x), u=0 -> -A; a switch starts at frame k * tau_state"},
        "physics": asdict(params), "sensors": {**SENSORS, **constants},
        "basal": "servo end of the arm (fixed point, first centreline point)",
        "extra_files": ["input.csv", "sensors.csv", "sensor_positions.json"],
        "skeletonize": {"arms": 1, "basal_mode": "fixed-row", "basal": [float(basal_px[0]), float(basal_px[1])],
                        "polarity": "dark", "threshold": "otsu", "epsilon": suggested_epsilon(cl),
                        "n_points": 1000},
    }
    basal = np.broadcast_to(np.asarray(basal_px, np.float32), (n, 2))
    meta = write_case(out, "soft_arm", cl[:, None], np.broadcast_to(radius, (n, 1, M)), basal, (h, w),
                      STYLE, FPS, seed + 1, meta)
    return meta
