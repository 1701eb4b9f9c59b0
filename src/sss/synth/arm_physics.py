"""Cosserat-rod model of a silicone arm hanging in water from a servo (PyElastica).

Shared by the soft octopus arm (`soft_arm`, planar servo) and the two-camera arm
(`stereo_arm`, two-axis servo). World frame: metres, z up, the base at the origin,
the rest arm hanging along -z. See docs/soft_arm_physics.md for the model, the
parameter values and the convergence check.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import elastica as ea
import numpy as np
from numba import njit
from scipy.interpolate import CubicSpline

Pose = Callable[[float], tuple[np.ndarray, np.ndarray]]
"""pose(t) -> (R [3,3] rotation of the base from its rest pose, w [3] world angular velocity, rad/s)."""


@dataclass(frozen=True)
class ArmParams:
    """Physical and numerical parameters of the arm (SI units).

    Attributes
    ----------
    length : rest length L (m).
    radius_base, radius_tip : radius at the servo and at the tip (m), linear taper.
    n_elements : number of rod elements.
    density : silicone density (kg/m^3).
    water_density : fluid density (kg/m^3); buoyancy and added mass.
    added_mass_coefficient : C_a; the inertia density is density + C_a * water_density.
    youngs_modulus : E (Pa); shear modulus E / (2 (1 + poisson_ratio)).
    poisson_ratio : nu (0.5: incompressible silicone).
    drag_coefficient : C_d of the quadratic normal drag, f = -1/2 rho_w C_d (2 r) |v_n| v_n per length.
    linear_damping : linear drag rate (1/s) on node velocities and element angular velocities
        (PyElastica AnalyticalLinearDamper, uniform constant).
    gravity : g (m/s^2).
    dt : time step (s).
    """

    length: float = 0.30
    radius_base: float = 0.012
    radius_tip: float = 0.004
    n_elements: int = 50
    density: float = 1080.0
    water_density: float = 1000.0
    added_mass_coefficient: float = 1.0
    youngs_modulus: float = 1.0e5
    poisson_ratio: float = 0.5
    drag_coefficient: float = 1.2
    linear_damping: float = 0.4
    gravity: float = 9.81
    dt: float = 1.0 / 1800.0


def radius_profile(s_frac: np.ndarray, p: ArmParams) -> np.ndarray:
    """Radius (m) at arc-length fraction `s_frac` in [0, 1] (0: servo, 1: tip), any shape."""
    s = np.clip(np.asarray(s_frac, dtype=float), 0.0, 1.0)
    return p.radius_base + (p.radius_tip - p.radius_base) * s


def axis_rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation matrix [3,3] of `angle` (rad) about the unit vector `axis` [3] (Rodrigues)."""
    x, y, z = (float(a) for a in axis)
    c, s = math.cos(angle), math.sin(angle)
    k = 1.0 - c
    return np.array([[c + x * x * k, x * y * k - z * s, x * z * k + y * s],
                     [y * x * k + z * s, c + y * y * k, y * z * k - x * s],
                     [z * x * k - y * s, z * y * k + x * s, c + z * z * k]])


def servo_trajectory(levels: np.ndarray, t_switch: float, slew: float) -> Callable[[float], tuple[float, float]]:
    """Servo angle that holds ``levels[k]`` from ``k * t_switch`` on, slewing smoothly between levels.

    Each change of level is a smoothstep (3 s^2 - 2 s^3) of duration `slew` starting at the switch
    time, the way a position servo moves with limited speed; the angle starts at 0 and slews to
    ``levels[0]`` at t = 0.

    Parameters
    ----------
    levels : [K] target angle (rad) of each input step.
    t_switch : duration of one input step (s).
    slew : duration of one transition (s), <= t_switch.

    Returns
    -------
    angle(t) -> (theta, theta_dot) in rad and rad/s.
    """
    lev = np.asarray(levels, dtype=float)
    prev = np.concatenate([[0.0], lev[:-1]])

    def angle(t: float) -> tuple[float, float]:
        k = min(max(int(t // t_switch), 0), lev.size - 1)
        s = (t - k * t_switch) / slew
        a, b = prev[k], lev[k]
        if s >= 1.0:
            return b, 0.0
        s = max(s, 0.0)
        return a + (b - a) * s * s * (3.0 - 2.0 * s), (b - a) * 6.0 * s * (1.0 - s) / slew

    return angle


class ServoBase(ea.ConstraintBase):
    """Clamps node 0 at its rest position and drives the director of element 0 with `pose(t)`."""

    def __init__(self, x0: np.ndarray, q0: np.ndarray, pose: Pose, **kwargs):
        super().__init__(**kwargs)
        self._x0, self._q0, self._pose = x0, q0, pose
        self._cache = (None, None, None)

    def _state(self, time: float) -> tuple[np.ndarray, np.ndarray]:
        """(director [3,3], local angular velocity [3]) of element 0 at `time`, memoised."""
        if self._cache[0] != time:
            rot, w = self._pose(time)
            q = self._q0 @ rot.T
            self._cache = (time, q, q @ w)
        return self._cache[1], self._cache[2]

    def constrain_values(self, system, time):
        system.position_collection[..., 0] = self._x0
        system.director_collection[..., 0] = self._state(float(time))[0]

    def constrain_rates(self, system, time):
        system.velocity_collection[..., 0] = 0.0
        system.omega_collection[..., 0] = self._state(float(time))[1]


@njit(cache=True)
def _water_forces(x, v, r, vol, ext, rho_w, cd, w_net):
    """Quadratic normal drag and buoyant weight, lumped half to each node of every element.

    x, v : [3, n+1] node positions (m) and velocities (m/s); r, vol : [n] element radius (m), rest
    volume (m^3); ext : [3, n+1] external forces (N), added to in place; w_net : (rho - rho_w) g (N/m^3).
    """
    for i in range(r.size):
        tx, ty, tz = x[0, i + 1] - x[0, i], x[1, i + 1] - x[1, i], x[2, i + 1] - x[2, i]
        length = math.sqrt(tx * tx + ty * ty + tz * tz)
        tx, ty, tz = tx / length, ty / length, tz / length
        vx, vy, vz = 0.5 * (v[0, i] + v[0, i + 1]), 0.5 * (v[1, i] + v[1, i + 1]), 0.5 * (v[2, i] + v[2, i + 1])
        vt = vx * tx + vy * ty + vz * tz
        vx, vy, vz = vx - vt * tx, vy - vt * ty, vz - vt * tz
        c = -0.5 * 0.5 * rho_w * cd * 2.0 * r[i] * length * math.sqrt(vx * vx + vy * vy + vz * vz)
        fz = c * vz - 0.5 * w_net * vol[i]
        ext[0, i] += c * vx
        ext[0, i + 1] += c * vx
        ext[1, i] += c * vy
        ext[1, i + 1] += c * vy
        ext[2, i] += fz
        ext[2, i + 1] += fz


class WaterForces(ea.NoForces):
    """Buoyancy-reduced gravity and quadratic normal drag of still water on the rod."""

    def __init__(self, p: ArmParams):
        super().__init__()
        self._args = (p.water_density, p.drag_coefficient, (p.density - p.water_density) * p.gravity)

    def apply_forces(self, system, time=0.0):
        _water_forces(system.position_collection, system.velocity_collection, system.radius,
                      system.volume, system.external_forces, *self._args)


class _Simulator(ea.BaseSystemCollection, ea.Constraints, ea.Forcing, ea.Damping):
    pass


def build_arm(p: ArmParams, pose: Pose):
    """Assemble the PyElastica system: tapered rod, servo base, water forces, linear damping.

    Returns
    -------
    (simulator, rod, stepper) ready for ``stepper.step(simulator, t, p.dt)``.
    """
    n = p.n_elements
    s_mid = (np.arange(n) + 0.5) / n
    rod = ea.CosseratRod.straight_rod(
        n, np.zeros(3), np.array([0.0, 0.0, -1.0]), np.array([1.0, 0.0, 0.0]), p.length,
        radius_profile(s_mid, p), p.density + p.added_mass_coefficient * p.water_density,
        youngs_modulus=p.youngs_modulus,
        shear_modulus=p.youngs_modulus / (2.0 * (1.0 + p.poisson_ratio)))
    sim = _Simulator()
    sim.append(rod)
    sim.constrain(rod).using(ServoBase, pose=pose, constrained_position_idx=(0,),
                             constrained_director_idx=(0,))
    sim.add_forcing_to(rod).using(WaterForces, p=p)
    sim.dampen(rod).using(ea.AnalyticalLinearDamper, uniform_damping_constant=p.linear_damping,
                          time_step=p.dt)
    sim.finalize()
    return sim, rod, ea.PositionVerlet()


def simulate(p: ArmParams, pose: Pose, n_frames: int, fps: float, progress: bool = False) -> np.ndarray:
    """Integrate the arm and sample its nodes at the video frames t_k = k / fps.

    Parameters
    ----------
    p : parameters; ``1 / (fps * p.dt)`` is rounded to a whole number of steps per frame.
    pose : servo pose, see `Pose`.
    n_frames : number of frames.
    fps : frames per second.

    Returns
    -------
    nodes : float32 [n_frames, n_elements + 1, 3], node positions (m), base first.

    Raises
    ------
    FloatingPointError if the integration diverges (dt above the stability limit).
    """
    sim, rod, stepper = build_arm(p, pose)
    k = max(int(round(1.0 / (fps * p.dt))), 1)
    dt = 1.0 / (fps * k)
    out = np.empty((n_frames, p.n_elements + 1, 3), dtype=np.float32)
    t = np.float64(0.0)
    frames = range(n_frames)
    if progress:
        from tqdm import tqdm
        frames = tqdm(frames, desc="PyElastica", unit="frame", mininterval=10.0)
    for f in frames:
        out[f] = rod.position_collection.T
        if not np.isfinite(out[f, -1]).all() or np.abs(out[f]).max() > 10 * p.length:
            raise FloatingPointError(f"arm simulation diverged at frame {f} (dt={dt:.3g} s too large?)")
        for _ in range(k):
            t = stepper.step(sim, t, dt)
    return out


def dense_centerline(nodes: np.ndarray, m: int) -> np.ndarray:
    """Resample a polyline by a cubic spline to `m` points equally spaced in arc length.

    Parameters
    ----------
    nodes : [n, d] points (any unit), first to last.
    m : number of output points.

    Returns
    -------
    [m, d] float64, first and last node kept.
    """
    seg = np.linalg.norm(np.diff(nodes, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    spline = CubicSpline(s, nodes, axis=0)
    fine = np.linspace(0.0, s[-1], 8 * m)
    pts = spline(fine)
    sf = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    return spline(np.interp(np.linspace(0.0, sf[-1], m), sf, fine))


def planar_curvature(xy: np.ndarray, rest_length: float) -> np.ndarray:
    """Signed curvature (1/m) of planar polylines at their interior nodes.

    Parameters
    ----------
    xy : [..., n, 2] node positions (m).
    rest_length : rest length of one segment (m); curvature is per rest arc length.

    Returns
    -------
    [..., n - 2]: turning angle between consecutive segments / rest_length (positive counter-clockwise).
    """
    d = np.diff(xy, axis=-2)
    ang = np.arctan2(d[..., 1], d[..., 0])
    turn = np.angle(np.exp(1j * np.diff(ang, axis=-1)))
    return turn / rest_length
