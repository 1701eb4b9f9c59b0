"""Timing and convergence of the soft-arm generators (numbers quoted in docs/soft_arm_physics.md).

    python benchmarks/bench_soft_arm.py timing [--out DIR]   # quick + paper-scale soft arm, stereo arm
    python benchmarks/bench_soft_arm.py convergence          # dt stability scan, dt halved, elements doubled
"""
from __future__ import annotations

import argparse
import tempfile
import time
from dataclasses import replace

import numpy as np

from sss.synth import soft_arm, stereo_arm
from sss.synth.arm_physics import ArmParams, simulate

STEPS = 30  # input steps of the convergence run (330 frames, 11 s)


def timed(label: str, fn, *args, **kwargs):
    t = time.perf_counter()
    out = fn(*args, **kwargs)
    print(f"{label}: {time.perf_counter() - t:.1f} s", flush=True)
    return out


def timing(out: str | None) -> None:
    base = out or tempfile.mkdtemp(prefix="bench_soft_arm_")
    timed("soft_arm quick (2,200 frames, 200 x 240)", soft_arm.generate, f"{base}/quick", quick=True)
    timed("stereo_arm default (600 frames, 2 views 320 x 400)", stereo_arm.generate, f"{base}/stereo")
    timed("stereo_arm quick (150 frames)", stereo_arm.generate, f"{base}/stereo_quick", quick=True)
    timed(f"soft_arm paper scale ({soft_arm.N_FRAMES:,} frames, 400 x 480, simulation + rendering)",
          soft_arm.generate, f"{base}/paper", progress=True)
    print("outputs in", base)


def tip_track(p: ArmParams, u: np.ndarray) -> np.ndarray:
    """Tip (x, z) in m [frames, 2] for the input u."""
    return simulate(p, soft_arm.planar_pose(u), len(u) * soft_arm.TAU_STATE, soft_arm.FPS)[:, -1, ::2]


def convergence() -> None:
    u = soft_arm.binary_input(STEPS, np.random.default_rng(1))
    p0 = ArmParams()
    mm_per_px = 1e3 * p0.length / (soft_arm.GEOMETRY["arm_frac_h"] * soft_arm.GEOMETRY["height"])
    print(f"stability scan, {p0.n_elements} elements ({STEPS} input steps):")
    for steps in (1200, 1350, 1425, 1500, 1650, 1800):
        try:
            t = time.perf_counter()
            tip_track(replace(p0, dt=1.0 / steps), u)
            print(f"  dt = 1/{steps} s: stable ({(time.perf_counter() - t):.1f} s)")
        except FloatingPointError:
            print(f"  dt = 1/{steps} s: diverges")
    runs = {"n=50, dt": p0, "n=50, dt/2": replace(p0, dt=p0.dt / 2),
            "n=100, dt/2": replace(p0, n_elements=100, dt=p0.dt / 2),
            "n=100, dt/4": replace(p0, n_elements=100, dt=p0.dt / 4)}
    tips = {k: timed(f"  {k}", tip_track, p, u) for k, p in runs.items()}
    ref = tips["n=100, dt/4"]
    amp = np.ptp(ref[:, 0])
    print(f"tip difference to n=100, dt/4 (tip x range {1e3 * amp:.0f} mm; 1 px = {mm_per_px:.2f} mm):")
    for k, tip in tips.items():
        d = 1e3 * np.linalg.norm(tip - ref, axis=1)
        print(f"  {k:12s} max {d.max():.2f} mm, rms {np.sqrt(np.mean(d ** 2)):.2f} mm "
              f"({d.max() / mm_per_px:.2f} px max)")
    d = 1e3 * np.linalg.norm(tips["n=50, dt"] - tips["n=50, dt/2"], axis=1)
    print(f"dt halved at n=50: max {d.max():.3f} mm, rms {np.sqrt(np.mean(d ** 2)):.3f} mm")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("what", choices=["timing", "convergence"])
    ap.add_argument("--out", help="output directory for the timing run (default: a temporary one)")
    a = ap.parse_args()
    timing(a.out) if a.what == "timing" else convergence()
