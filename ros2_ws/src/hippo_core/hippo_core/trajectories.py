"""The trajectory library: X_ref, Ẋ_ref, Ẍ_ref of any mission at any t (docs/trajectories.md).

A trajectory is a *description*: one float64 array ``d`` whose ``d[0]`` is the family's kernel id,
evaluated by the numba kernel ``trajectory_reference(t, d, out)`` into the layout of the reference
buffer the laws read, ``out`` (9,) = [X_ref(3), Ẋ_ref(3), Ẍ_ref(3)] (NED, m, m/s, m/s²). So the
closed loops, the reference node and the controller's any-source mode evaluate one function.

* ``infinity`` (id 0): d = [0, a_x, a_y, ż, P], ``hippo_core.reference.infinity_reference`` itself;
* ``circle``/``helix`` (id 1): analytic, d = [1, R, ω, ż, c_x, c_y, z_0, φ_0];
* ``lawnmower`` (id 2): straight legs and circular turns at constant speed, a table of segments;
* ``waypoints`` (id 3): a C² cubic spline in time through the points (clamped, or periodic for a
  closed list), a table of cubic pieces; the knot times are stretched until the speed and
  acceleration limits hold (docs/trajectories.md §3).

``Trajectory`` holds a family's parameters and its description; ``make_trajectory(name, params,
file)`` builds one from the CLI/node form ``NAME[:FILE]`` plus ``k=v`` parameters;
``Trajectory.feasibility()`` compares its peaks with ``vehicle_limits`` (measured, docs §4).
"""
from __future__ import annotations

import csv
import functools
import math
import os
from dataclasses import dataclass, field

import numpy as np

from ._jit import njit
from .actuators import motors_from_wrench
from .frames_viz import WORLD_NED
from .model import body_forces
from .params import P_D, P_M, P_TMAX
from .reference import PAPER_AX, PAPER_AY, PAPER_PERIOD, PAPER_Z_RATE, infinity_reference

KIND_INFINITY, KIND_HELIX, KIND_SEGMENTS, KIND_SPLINE = 0, 1, 2, 3
TABLE_HEADER = 4          # tables: [kind, n, period (0: not repeating), t_end]
SEG_WIDTH = 8             # segment record: [t_start, type, a0..a5]
SEG_LINE, SEG_ARC = 0, 1
PIECE_WIDTH = 13          # spline piece: [t_start, 4 coefficients of x, of y, of z]
FAMILIES = ("infinity", "circle", "helix", "lawnmower", "waypoints", "path")
TRIM_SPEED = 0.05         # m/s: below it a path's bend is no steady pull-up (its angle of attack would go to 90°)


class TrajectoryError(ValueError):
    """A trajectory description is invalid; the message names the file or parameter and the entry."""


# ---------------------------------------------------------------------------------------------- kernels

@njit
def _helix(t, d, out):
    R, w, zr, cx, cy, z0, phi0 = d[1], d[2], d[3], d[4], d[5], d[6], d[7]
    a = phi0 + w * t
    c, s = math.cos(a), math.sin(a)
    out[0] = cx + R * c
    out[1] = cy + R * s
    out[2] = z0 + zr * t
    out[3] = -R * w * s
    out[4] = R * w * c
    out[5] = zr
    out[6] = -R * w * w * c
    out[7] = -R * w * w * s
    out[8] = 0.0


@njit
def _find(t, d, width, n):
    """Index of the last record whose start time is ≤ t (0 before the first)."""
    lo, hi = 0, n - 1
    if t <= d[TABLE_HEADER]:
        return 0
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if d[TABLE_HEADER + mid * width] <= t:
            lo = mid
        else:
            hi = mid - 1
    return lo


@njit
def _segments(t, d, out):
    n = int(d[1])
    i = _find(t, d, SEG_WIDTH, n)
    b = TABLE_HEADER + i * SEG_WIDTH
    tau = t - d[b]
    a = d[b + 2:b + 8]
    if int(d[b + 1]) == SEG_LINE:      # p0 + v τ
        for j in range(3):
            out[j] = a[j] + a[3 + j] * tau
            out[3 + j] = a[3 + j]
            out[6 + j] = 0.0
    else:                              # centre (a0, a1), depth a2, radius a3, angle a4 + a5 τ
        R, w = a[3], a[5]
        ang = a[4] + w * tau
        c, s = math.cos(ang), math.sin(ang)
        out[0] = a[0] + R * c
        out[1] = a[1] + R * s
        out[2] = a[2]
        out[3] = -R * w * s
        out[4] = R * w * c
        out[5] = 0.0
        out[6] = -R * w * w * c
        out[7] = -R * w * w * s
        out[8] = 0.0


@njit
def _spline(t, d, out):
    n = int(d[1])
    period, t_end, t0 = d[2], d[3], d[TABLE_HEADER]     # t0: the first knot (a received Path's start)
    hold = False
    if period > 0.0:
        t = t0 + (t - t0) - period * math.floor((t - t0) / period)
    elif t >= t_end:
        t = t_end
        hold = True
    elif t < t0:
        t = t0
        hold = True
    i = _find(t, d, PIECE_WIDTH, n)
    b = TABLE_HEADER + i * PIECE_WIDTH
    tau = t - d[b]
    for j in range(3):
        c0, c1, c2, c3 = d[b + 1 + 4 * j], d[b + 2 + 4 * j], d[b + 3 + 4 * j], d[b + 4 + 4 * j]
        out[j] = c0 + tau * (c1 + tau * (c2 + tau * c3))
        out[3 + j] = c1 + tau * (2.0 * c2 + 3.0 * c3 * tau)
        out[6 + j] = 2.0 * c2 + 6.0 * c3 * tau
        if hold:
            out[3 + j] = 0.0
            out[6 + j] = 0.0


@njit
def trajectory_reference(t, d, out):
    """Write [X_ref(3), Ẋ_ref(3), Ẍ_ref(3)] of the trajectory described by ``d`` at t into ``out`` (9,)."""
    kind = int(d[0])
    if kind == KIND_INFINITY:
        infinity_reference(t, d[1], d[2], d[3], d[4], out)
    elif kind == KIND_HELIX:
        _helix(t, d, out)
    elif kind == KIND_SEGMENTS:
        _segments(t, d, out)
    else:
        _spline(t, d, out)


@njit
def sample_trajectory(ts, d, out):
    """``trajectory_reference`` at every time of ``ts`` into the rows of ``out`` (n, 9)."""
    buf = np.empty(9)
    for k in range(ts.shape[0]):
        trajectory_reference(ts[k], d, buf)
        for j in range(9):
            out[k, j] = buf[j]


# ------------------------------------------------------------------------------------ vehicle limits

@dataclass(frozen=True)
class VehicleLimits:
    """The vehicle's peak speed and its lateral-acceleration envelope a_max(V) (docs/trajectories.md §4)."""

    speed: float                 # m/s, steady surge speed at full thrust, √(4T̄/d_u)
    speeds: np.ndarray = field(repr=False)      # grid of V (m/s)
    laterals: np.ndarray = field(repr=False)    # a_max at each V (m/s²)

    def lateral_at(self, v) -> np.ndarray:
        """a_max(V): the largest v²/r the vehicle holds in a steady turn at speed V (0 beyond ``speed``)."""
        return np.interp(np.abs(v), self.speeds, self.laterals, right=0.0)


def turn_utilisation(V, a, P) -> np.ndarray:
    """The motor utilisation max_i |T_i|/T̄ of the steady horizontal turn at speed V with v²/r = a
    (docs/trajectories.md §4): yaw rate r = a/V; the sideslip v from the sway balance
    d_v|v|v = −M_11 u r (u = √(V² − v²); its one root in (−V, 0], by bisection); then
    f = d_u u² − M_22 v r (surge), τ_ψ = d_r r|r| − (M_11 − M_22) u v (yaw), φ = θ = 0, and
    the utilisation (f/4 + |τ_ψ|/(4h_a))/T̄ of T = L⁻¹[f, 0, 0, τ_ψ]. A vehicle's linear damping l
    (hippo3's only damping) adds l_v v, l_u u and l_r r to the three balances."""
    from .params import P_D, P_DL, P_HA, P_M, P_TMAX

    V = np.abs(np.asarray(V, dtype=float))
    r = np.asarray(a, dtype=float) / np.maximum(V, 1e-12)
    m0, m1, du, dv, dr = P[P_M], P[P_M + 1], P[P_D], P[P_D + 1], P[P_D + 5]
    lu, lv, lr = P[P_DL], P[P_DL + 1], P[P_DL + 5]
    lo, hi = -V, np.zeros_like(V)
    for _ in range(60):
        v = 0.5 * (lo + hi)
        g = -dv * v * v + lv * v + m0 * np.sqrt(np.maximum(V * V - v * v, 0.0)) * r
        lo, hi = np.where(g > 0, lo, v), np.where(g > 0, v, hi)
    v = 0.5 * (lo + hi)
    u = np.sqrt(np.maximum(V * V - v * v, 0.0))
    f = du * u * u + lu * u - m1 * v * r
    ty = dr * r * np.abs(r) + lr * r - (m0 - m1) * u * v
    return (np.abs(f) / 4 + np.abs(ty) / (4 * P[P_HA])) / P[P_TMAX]


def climb_utilisation(V, gamma, a, P) -> np.ndarray:
    """The motor utilisation of the steady motion in the vertical plane at speed V, flight-path angle
    ``gamma`` (rad, + up) and normal acceleration ``a`` in that plane (m/s², + curving up), and the
    pitch-torque fraction it uses (docs/trajectories.md §4): pitch rate q = a/V; the angle of attack
    from the heave balance d_w|w|w = M_11 u q (u = √(V² − w²); solved in closed form); f = d_u u² + M_33 w q (surge);
    τ_θ = d_q q|q| + (M_11 − M_33) u w + W sin(γ + α), α = atan2(w, u) (pitch: the restoring moment
    of the pitch θ = γ + α), φ = ψ̇ = 0. Returns (utilisation (f/4 + |τ_θ|/(4h_a))/T̄, fraction
    |τ_θ|/(4h_a(T̄ − |f|/4)): the pitch torque over what the motors have left after the thrust)."""
    from .params import P_D, P_HA, P_M, P_TMAX, P_W

    V = np.maximum(np.abs(np.asarray(V, dtype=float)), 1e-12)
    q = np.asarray(a, dtype=float) / V
    m0, m2, du, dw, dq = P[P_M], P[P_M + 2], P[P_D], P[P_D + 2], P[P_D + 4]
    # d_w w² = M_11 |q| √(V² − w²): a quadratic in w², its positive root (written without cancellation)
    b = (m0 * q) ** 2
    den = b + np.sqrt(b * b + 4.0 * dw * dw * b * V * V)
    w = np.sign(q) * np.sqrt(np.where(den > 0, 2.0 * b * V * V / np.where(den > 0, den, 1.0), 0.0))
    u = np.sqrt(np.maximum(V * V - w * w, 0.0))
    f = du * u * u + m2 * w * q
    tq = dq * q * np.abs(q) + (m0 - m2) * u * w + P[P_W] * np.sin(np.asarray(gamma, dtype=float) + np.arctan2(w, u))
    left = 4 * P[P_HA] * np.maximum(P[P_TMAX] - np.abs(f) / 4, 0.0)
    util = (np.abs(f) / 4 + np.abs(tq) / (4 * P[P_HA])) / P[P_TMAX]
    return util, np.abs(tq) / np.maximum(left, 1e-12)


@njit
def _turning_climb_residual(V, gamma, chi_dot, gamma_dot, v, w, P, wrench, x):
    """The sway and heave forces left over by the body velocity (u, v, w) of the steady turning climb of
    ``turning_climb`` (u = √(V² − v² − w²)), and its surge force and three torques into ``wrench``."""
    u = math.sqrt(max(V * V - v * v - w * w, 0.0))
    rho = math.sqrt(u * u + w * w)
    s = V * math.sin(gamma) / max(rho, 1e-12)
    s = min(max(s, -1.0), 1.0)
    theta = math.atan2(w, u) + math.asin(s)        # ż = −sθ u + cθ w = −V sin γ (φ = 0)
    x[4] = theta
    x[6], x[7], x[8] = u, v, w
    x[9], x[10], x[11] = -math.sin(theta) * chi_dot, gamma_dot, math.cos(theta) * chi_dot   # ω = T⁻¹ Θ̇
    n0, n1, n2, n3, n4, n5 = body_forces(x, P, 0.0, 0.0, 0.0, 0.0)
    wrench[0], wrench[1], wrench[2], wrench[3] = -n0, -n3, -n4, -n5
    return n1, n2


@njit
def turning_climb(V, gamma, chi_dot, gamma_dot, P, out, warm=False):
    """The steady turning climb (a helix, or any sample of a path at once turning and climbing) at speed
    V, flight-path angle γ (rad, + up), course rate χ̇ (rad/s, the horizontal turn) and flight-path rate
    γ̇ (rad/s, + curving up), from the model's own balance (``model.body_forces``) and allocation
    (``actuators.motors_from_wrench``; docs/trajectories.md §4, *the motors at once*): φ = 0, Θ̇ =
    (0, γ̇, χ̇), so ω = T⁻¹Θ̇ = (−sθ χ̇, γ̇, cθ χ̇); the body velocity (u, v, w), |ν| = V, whose
    sideslip v and angle of attack w leave no sway and heave force (M ν̇ = 0; Newton from the
    single-axis balances), the pitch θ that puts the path at γ; then the surge force and the roll,
    pitch and yaw torques the motors must give, T = L⁻¹[f, τ_φ, τ_θ, τ_ψ]. Writes (f, τ_φ, τ_θ, τ_ψ,
    max_i |T_i|/T̄ (utilisation), max_i |T_i − f/4| / (T̄ − |f|/4) (the torques over what the thrust
    leaves: ≤ 1 is utilisation ≤ 1), residual, v, w, θ) into ``out`` (10,); ``warm``: Newton starts from the
    (v, w) already in ``out`` (a neighbouring solution) instead of the single-axis balances."""
    m0, dv, dw = P[P_M], P[P_D + 1], P[P_D + 2]
    if warm and out[7] * out[7] + out[8] * out[8] < 0.99 * V * V:
        v, w = out[7], out[8]
    else:
        r0 = math.cos(gamma) * chi_dot
        v = -math.copysign(min(math.sqrt(m0 * V * abs(r0) / dv), 0.7 * V), r0) if dv > 0.0 else 0.0
        w = math.copysign(min(math.sqrt(m0 * V * abs(gamma_dot) / dw), 0.7 * V), gamma_dot) if dw > 0.0 else 0.0
    wrench = np.empty(4)
    scratch = np.empty(4)
    x = np.zeros(12)
    h = 1e-7 * max(V, 1e-3)
    g1, g2 = _turning_climb_residual(V, gamma, chi_dot, gamma_dot, v, w, P, wrench, x)
    for _ in range(60):
        res = abs(g1) + abs(g2)
        if res < 1e-12:
            break
        a1, a2 = _turning_climb_residual(V, gamma, chi_dot, gamma_dot, v + h, w, P, scratch, x)
        b1, b2 = _turning_climb_residual(V, gamma, chi_dot, gamma_dot, v, w + h, P, scratch, x)
        j11, j21, j12, j22 = (a1 - g1) / h, (a2 - g2) / h, (b1 - g1) / h, (b2 - g2) / h
        det = j11 * j22 - j12 * j21
        if det == 0.0:
            break
        dv_ = -(j22 * g1 - j12 * g2) / det
        dw_ = -(-j21 * g1 + j11 * g2) / det
        step = 1.0
        for _ in range(30):                 # halve the step until the residual falls, inside |ν| = V
            vn, wn = v + step * dv_, w + step * dw_
            if vn * vn + wn * wn < 0.99 * V * V:
                c1, c2 = _turning_climb_residual(V, gamma, chi_dot, gamma_dot, vn, wn, P, scratch, x)
                if abs(c1) + abs(c2) < res:
                    break
            step *= 0.5
        v, w = vn, wn
        g1, g2 = _turning_climb_residual(V, gamma, chi_dot, gamma_dot, v, w, P, wrench, x)
    T = np.empty(4)
    motors_from_wrench(wrench[0], wrench[1], wrench[2], wrench[3], P, T)
    tmax, f4 = P[P_TMAX], 0.25 * wrench[0]
    util, torq = 0.0, 0.0
    for i in range(4):
        util = max(util, abs(T[i]) / tmax)
        torq = max(torq, abs(T[i] - f4))
    out[0], out[1], out[2], out[3] = wrench[0], wrench[1], wrench[2], wrench[3]
    out[4] = util
    out[5] = torq / max(tmax - abs(f4), 1e-12)
    out[6] = abs(g1) + abs(g2)
    out[7], out[8], out[9] = v, w, x[4]


@njit
def _turning_climbs(V, gamma, chi_dot, gamma_dot, P, out):
    buf = np.zeros(10)
    for k in range(V.shape[0]):
        turning_climb(V[k], gamma[k], chi_dot[k], gamma_dot[k], P, buf, False)
        for j in range(10):
            out[k, j] = buf[j]


DEMAND_SCALE_MAX = 64.0   # the demand scale searched up to: a fraction below 1/64 is reported as 1/64


@njit
def _scaled_utilisation(V, sg, chi_dot, gamma_dot, s, P, buf):
    """The turning climb's utilisation with its demand scaled by s: (s sin γ, s χ̇, s γ̇) at speed V."""
    if abs(s * sg) >= 1.0:
        return 2.0                          # steeper than vertical: beyond any limit
    turning_climb(V, math.asin(s * sg), s * chi_dot, s * gamma_dot, P, buf, True)
    return buf[4]


@njit
def demand_fraction(V, gamma, chi_dot, gamma_dot, P):
    """The fraction of the motors' combined limit a turning climb uses (docs/trajectories.md §4, *the
    motors at once*): 1/s*, s* the first scale of its demand (sin γ, χ̇, γ̇ together, at its speed V) at
    which ``turning_climb`` needs more than the motors have. Level turns: (v²/r)/a_max(V); straight
    climbs: sin γ / sin γ_max(V) (the lateral and vertical checks' fractions). A bisection on s in
    [0, DEMAND_SCALE_MAX], then a check that no smaller s crosses first (8 points below it)."""
    buf = np.zeros(10)
    sg = math.sin(gamma)
    if _scaled_utilisation(V, sg, chi_dot, gamma_dot, 0.0, P, buf) > 1.0:
        return DEMAND_SCALE_MAX              # straight running at this speed is already beyond the motors
    lo, hi = 0.0, 4.0
    if _scaled_utilisation(V, sg, chi_dot, gamma_dot, hi, P, buf) <= 1.0:
        lo, hi = hi, DEMAND_SCALE_MAX
        if _scaled_utilisation(V, sg, chi_dot, gamma_dot, hi, P, buf) <= 1.0:
            return 1.0 / DEMAND_SCALE_MAX
    for rounds in range(2):
        for _ in range(18):
            mid = 0.5 * (lo + hi)
            if _scaled_utilisation(V, sg, chi_dot, gamma_dot, mid, P, buf) > 1.0:
                hi = mid
            else:
                lo = mid
        first = -1
        for k in range(1, 9):               # a crossing below the one found: bisect the first bracket
            if _scaled_utilisation(V, sg, chi_dot, gamma_dot, lo * k / 9.0, P, buf) > 1.0:
                first = k
                break
        if first < 0:
            break
        lo, hi = lo * (first - 1) / 9.0, lo * first / 9.0
    return 1.0 / hi


@njit
def _demand_fractions(V, gamma, chi_dot, gamma_dot, P, out):
    for k in range(V.shape[0]):
        out[k] = demand_fraction(V[k], gamma[k], chi_dot[k], gamma_dot[k], P)


def path_rates(v, a):
    """(V, γ, χ̇, γ̇) of velocities ``v`` and accelerations ``a`` (n, 3) in NED: speed, flight-path angle
    (+ up), course rate (the horizontal velocity's turn rate, rad/s) and flight-path rate a_v/V (+ curving
    up, ``vertical_plane_motion``); below TRIM_SPEED both rates 0 (no steady turn from rest)."""
    V, gamma, a_v = vertical_plane_motion(v, a)
    vh2 = v[:, 0] ** 2 + v[:, 1] ** 2
    chi_dot = np.where(vh2 > 1e-12, (v[:, 0] * a[:, 1] - v[:, 1] * a[:, 0]) / np.maximum(vh2, 1e-12), 0.0)
    moving = V >= TRIM_SPEED
    return V, gamma, np.where(moving, chi_dot, 0.0), np.where(moving, a_v / np.maximum(V, 1e-12), 0.0)


def combined_fractions(v, a, P) -> np.ndarray:
    """``demand_fraction`` of every sample of velocities ``v`` and accelerations ``a`` (n, 3) (0 at rest)."""
    V, gamma, chi_dot, gamma_dot = (np.ascontiguousarray(x, dtype=float) for x in path_rates(v, a))
    out = np.empty(V.size)
    _demand_fractions(V, gamma, chi_dot, gamma_dot, np.ascontiguousarray(P, dtype=float), out)
    return np.where(V > 1e-6, out, 0.0)


def turning_climb_utilisation(V, gamma, chi_dot, gamma_dot, P) -> np.ndarray:
    """``turning_climb`` at every sample: (n, 10) rows [f, τ_φ, τ_θ, τ_ψ, utilisation, torque fraction,
    residual, v, w, θ] (V, γ, χ̇, γ̇ broadcast to one shape; each from the single-axis start)."""
    V, gamma, chi_dot, gamma_dot = (np.ascontiguousarray(a, dtype=float).ravel()
                                    for a in np.broadcast_arrays(V, gamma, chi_dot, gamma_dot))
    out = np.empty((V.size, 10))
    _turning_climbs(V, gamma, chi_dot, gamma_dot, np.ascontiguousarray(P, dtype=float), out)
    return out


_ACC_CHUNK = 128     # the scan of ``_limits`` stops at the chunk of the first crossing (elementwise: the same bits)


@functools.lru_cache(maxsize=8)
def _limits(P_bytes: bytes) -> VehicleLimits:
    """a_max(V) on a grid of V: the first a (scanning up from straight running) whose steady turn needs
    more than the motors have; the tight spins of the high-yaw-rate branch beyond it, where the
    yaw damping outgrows the Munk moment, are no mission's turns."""
    from .params import P_D, P_DL, P_TMAX

    P = np.frombuffer(P_bytes, dtype=float).copy()
    dq, dl, f = P[P_D], P[P_DL], 4.0 * P[P_TMAX]      # top speed: d_u V² + l_u V = 4 T̄
    speed = math.sqrt(f / dq) if dl == 0.0 else 2.0 * f / (dl + math.sqrt(dl * dl + 4.0 * dq * f))
    speeds = np.linspace(0.0, speed, 163)
    acc = np.linspace(0.0, 5.0, 2001)
    lat = np.full_like(speeds, acc[-1])          # no crossing on the grid: its top
    todo = np.arange(1, speeds.size)
    for lo in range(0, acc.size, _ACC_CHUNK):    # every speed at once, up the grid a chunk at a time
        a = acc[lo:lo + _ACC_CHUNK]
        over = turn_utilisation(speeds[todo, None], a[None, :], P) > 1.0
        hit = over.any(axis=1)
        lat[todo[hit]] = a[np.argmax(over[hit], axis=1)]
        todo = todo[~hit]
        if todo.size == 0:
            break
    lat[0] = lat[-1] = 0.0
    return VehicleLimits(speed=float(speed), speeds=speeds, laterals=lat)


def vehicle_limits(vehicle=None) -> VehicleLimits:
    """The limits of a vehicle (default: the project's), kept per process."""
    return _limits(_packed(vehicle).tobytes())


def _packed(vehicle=None) -> np.ndarray:
    from .params import load_vehicle

    return np.ascontiguousarray((vehicle or load_vehicle()).packed(), dtype=float)


# ----------------------------------------------------------------------------------- the Python side

@dataclass(frozen=True)
class Feasibility:
    """Peaks of a trajectory beside the vehicle's limits: the speed against ``limits.speed``; v²/r
    against a_max at the sample's own speed (the worst ratio over the horizon); and the climbs and
    dives: the pitch torque of the sample's steady motion in the vertical plane against what the
    motors have left after its thrust (``climb_utilisation``; a straight climb's is |ż|/ż_max(V))."""

    peak_speed: float
    peak_lateral: float          # max v²/r (m/s²)
    lateral_fraction: float      # max over samples of (v²/r) / a_max(V)
    worst_speed: float           # V of that sample
    limits: VehicleLimits
    vertical_fraction: float = 0.0   # max over samples of the pitch-torque fraction (climb_utilisation)
    worst_climb_speed: float = 0.0   # V of that sample (m/s)
    worst_climb: float = 0.0         # its flight-path angle (deg, + up)
    peak_climb: float = 0.0          # the steepest flight-path angle over the horizon (deg, either way)
    combined_fraction: float = 0.0   # max over samples of the turning climb's demand fraction (demand_fraction)
    worst_combined_speed: float = 0.0   # V of that sample (m/s)
    worst_combined_climb: float = 0.0   # its flight-path angle (deg, + up)
    worst_combined_turn: float = 0.0    # its horizontal v²/r (m/s², the course rate times the horizontal speed)

    @property
    def speed_fraction(self) -> float:
        return self.peak_speed / self.limits.speed

    @property
    def feasible(self) -> bool:
        return (self.speed_fraction <= 1.0 and self.lateral_fraction <= 1.0 and self.vertical_fraction <= 1.0
                and self.combined_fraction <= 1.0)

    def report(self) -> str:
        verdict = "feasible" if self.feasible else "INFEASIBLE: it will be followed into saturation"
        a_w = float(self.limits.lateral_at(self.worst_speed))
        return (f"peak speed {self.peak_speed:.3f} m/s ({100 * self.speed_fraction:.0f} % of {self.limits.speed:.2f} m/s "
                f"at full thrust), peak v^2/r {self.peak_lateral:.3f} m/s^2; worst turn at {self.worst_speed:.2f} m/s: "
                f"{100 * self.lateral_fraction:.0f} % of the vehicle's {a_w:.3f} m/s^2 at that speed; steepest climb or dive "
                f"{self.peak_climb:.0f} deg, worst at {self.worst_climb_speed:.2f} m/s and {self.worst_climb:+.0f} deg: "
                f"{100 * self.vertical_fraction:.0f} % of the pitch torque left after the thrust; the motors at once "
                f"(thrust, yaw and pitch torque), worst at {self.worst_combined_speed:.2f} m/s, "
                f"{self.worst_combined_climb:+.0f} deg, v^2/r {self.worst_combined_turn:.3f} m/s^2: "
                f"{100 * self.combined_fraction:.0f} % of the turning climb's limit: {verdict}")


def vertical_plane_motion(v, a):
    """(V, flight-path angle γ (rad, + up), a_v) of velocities ``v`` and accelerations ``a`` (n, 3) in NED:
    a_v is the acceleration normal to the path in the vertical plane through it (+ curving up)."""
    V = np.linalg.norm(v, axis=1)
    gamma = np.arctan2(-v[:, 2], np.linalg.norm(v[:, 0:2], axis=1))
    t = v / np.maximum(V, 1e-12)[:, None]
    n = t[:, 2:3] * t                  # up (0, 0, −1) less its part (−t_z) along the path
    n[:, 2] -= 1.0
    n /= np.maximum(np.linalg.norm(n, axis=1), 1e-12)[:, None]
    return V, gamma, np.sum(a * n, axis=1)


@dataclass(frozen=True)
class Trajectory:
    """A named trajectory: its family, parameters, source file, and its kernel description ``d``."""

    name: str
    params: dict
    description: np.ndarray = field(repr=False, compare=False)
    file: str | None = None
    horizon: float = 60.0      # s, the span over which its peaks are taken (a period, or its end)

    def sample(self, t: float):
        out = np.empty(9)
        trajectory_reference(float(t), self.description, out)
        return out[0:3], out[3:6], out[6:9]

    def sample_many(self, ts) -> np.ndarray:
        ts = np.ascontiguousarray(ts, dtype=float)
        out = np.empty((ts.size, 9))
        sample_trajectory(ts, self.description, out)
        return out

    def spec(self) -> str:
        """The CLI form ``NAME[:FILE]`` (parameters apart: ``param_args``)."""
        return self.name + (f":{self.file}" if self.file else "")

    def param_args(self) -> list:
        return [f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in sorted(self.params.items())]

    def metadata(self) -> dict:
        return {"name": self.name, "file": self.file, "params": dict(self.params)}

    def feasibility(self, vehicle=None, n: int = 20001, combined: bool = True, n_combined: int = 1001) -> Feasibility:
        """Its peaks over the horizon (n samples) beside the vehicle's limits (docs/trajectories.md §4); the
        motors at once (``demand_fraction``, the costly one) on n_combined of them, unless not ``combined``."""
        s = self.sample_many(np.linspace(0.0, self.horizon, n))
        v, a = s[:, 3:6], s[:, 6:9]
        sp = np.linalg.norm(v, axis=1)
        lat = np.linalg.norm(np.cross(v, a), axis=1) / np.maximum(sp, 1e-9)
        lim = vehicle_limits(vehicle)
        ratio = np.where(lat > 1e-9, lat / np.maximum(lim.lateral_at(sp), 1e-12), 0.0)
        k = int(np.argmax(ratio))
        V, gamma, a_v = vertical_plane_motion(v, a)
        a_v = np.where(V >= TRIM_SPEED, a_v, 0.0)   # near rest: no steady pull-up, the climb's pitch still counts
        _util, vert = climb_utilisation(V, gamma, a_v, _packed(vehicle))
        vert = np.where(V > 1e-6, vert, 0.0)     # at rest: nothing to hold
        j = int(np.argmax(vert))
        both = (0.0, 0.0, 0.0, 0.0)
        if combined:
            sc = self.sample_many(np.linspace(0.0, self.horizon, n_combined))
            comb = combined_fractions(sc[:, 3:6], sc[:, 6:9], _packed(vehicle))
            i = int(np.argmax(comb))
            Vi, gi, ci, _ = (float(x[i]) for x in path_rates(sc[:, 3:6], sc[:, 6:9]))
            both = (float(comb[i]), Vi, math.degrees(gi), abs(ci) * Vi * math.cos(gi))
        return Feasibility(float(sp.max()), float(lat.max()), float(ratio[k]), float(sp[k]), lim, float(vert[j]),
                           float(V[j]), math.degrees(gamma[j]), math.degrees(float(np.abs(gamma[sp > 1e-6]).max(initial=0.0))),
                           *both)


SPEED_SAMPLES = 20001      # samples over a trajectory's horizon for its RMS speed


def reference_speed(trajectory: Trajectory) -> float:
    """The RMS speed |Ẋ_ref| of a trajectory over its horizon (its period, or to its end), m/s, from
    ``SPEED_SAMPLES`` evenly spaced samples, so the headless runner and the controller node, which build
    the same trajectory, get the same number; the ``path`` trajectory before a Path arrives (at rest) gives
    its cruise ``speed``, the speed any Path will be flown at. The guidance cap of a design for an
    estimate follows it (``hippo_core.design.speed_cap``, docs/sensing.md §3 item 4)."""
    if trajectory.name == "path" and trajectory.description.size == 4 + PIECE_WIDTH:     # hold_trajectory
        return float(trajectory.params["speed"])
    s = trajectory.sample_many(np.linspace(0.0, trajectory.horizon, SPEED_SAMPLES))
    return float(np.sqrt(np.mean(np.sum(s[:, 3:6] ** 2, axis=1))))


DEFAULTS = {
    "infinity": {"ax": PAPER_AX, "ay": PAPER_AY, "z_rate": PAPER_Z_RATE, "period": PAPER_PERIOD},
    "circle": {"radius": 3.0, "speed": 0.8, "direction": 1.0, "depth": 0.0},
    "helix": {"radius": 2.0, "speed": 0.6, "pitch": 0.5, "direction": 1.0, "depth": 0.0},
    "lawnmower": {"legs": 4.0, "leg": 8.0, "spacing": 3.0, "depth": 0.0, "speed": 0.7, "turn_radius": 1.5,
                  "side": 1.0},
    "waypoints": {"speed": 0.7, "accel": 0.3},
    "path": {"speed": 0.7, "accel": 0.3},
}
UNITS = {"ax": "m", "ay": "m", "z_rate": "m/s", "period": "s", "radius": "m", "speed": "m/s", "direction": "+1 right, -1 left",
         "depth": "m (NED z)", "pitch": "m per turn, + down", "legs": "count", "leg": "m (straight part)", "spacing": "m",
         "turn_radius": "m", "side": "+1 east, -1 west", "accel": "m/s^2 (|X_ref''| bound)"}


def _params(name: str, given: dict) -> dict:
    p = dict(DEFAULTS[name])
    for k, v in given.items():
        if k not in p:
            raise TrajectoryError(f"trajectory '{name}' has no parameter '{k}'; its parameters: "
                                  + ", ".join(f"{n} ({UNITS[n]})" for n in p))
        try:
            v = float(v)
        except (TypeError, ValueError):
            raise TrajectoryError(f"trajectory parameter '{k}' must be a number, got {v!r}") from None
        if not math.isfinite(v):
            raise TrajectoryError(f"trajectory parameter '{k}' must be finite, got {v!r}")
        p[k] = v
    return p


def _positive(name, p, *keys):
    for k in keys:
        if not p[k] > 0:
            raise TrajectoryError(f"trajectory '{name}': '{k}' must be > 0 ({UNITS[k]}), got {p[k]!r}")


def _sign(name, p, key):
    if p[key] not in (1.0, -1.0):
        raise TrajectoryError(f"trajectory '{name}': '{key}' must be 1 or -1 ({UNITS[key]}), got {p[key]!r}")


def helix_description(radius, speed, z_rate, direction=1.0, depth=0.0) -> np.ndarray:
    """A circle (ż = 0) or helix starting at (0, 0, depth) heading north, turning to ``direction``."""
    w = direction * speed / radius
    return np.array([KIND_HELIX, radius, w, z_rate, 0.0, direction * radius, depth, -direction * math.pi / 2])


class _Pen:
    """A turtle that lays straight and circular segments at constant speed (the lawnmower's table)."""

    def __init__(self, z, speed):
        self.p = np.array([0.0, 0.0])
        self.h = 0.0
        self.z, self.v, self.t = z, speed, 0.0
        self.rows = []

    def line(self, length):
        if length <= 0.0:
            return
        d = np.array([math.cos(self.h), math.sin(self.h)])
        self.rows.append([self.t, SEG_LINE, self.p[0], self.p[1], self.z, self.v * d[0], self.v * d[1], 0.0])
        self.p = self.p + length * d
        self.t += length / self.v

    def arc(self, radius, angle):
        """Turn by ``angle`` (rad; + toward +y from +x) on a circle of ``radius``."""
        s = 1.0 if angle > 0 else -1.0
        nrm = np.array([-math.sin(self.h), math.cos(self.h)])
        c = self.p + s * radius * nrm
        th0 = math.atan2(self.p[1] - c[1], self.p[0] - c[0])
        w = s * self.v / radius
        self.rows.append([self.t, SEG_ARC, c[0], c[1], self.z, radius, th0, w])
        th1 = th0 + angle
        self.p = c + radius * np.array([math.cos(th1), math.sin(th1)])
        self.h += angle
        self.t += abs(angle) * radius / self.v

    def table(self, tail) -> np.ndarray:
        self.line(tail)        # the last leg goes on: the reference never stops under the vehicle
        rows = np.array(self.rows, dtype=float)
        return np.concatenate([[KIND_SEGMENTS, len(rows), 0.0, self.t], rows.ravel()])


def lawnmower_description(p: dict):
    """Legs along north (alternating), stepping ``side`` by ``spacing``, joined by turns of
    ``turn_radius``: a quarter turn, a straight of spacing − 2r, a quarter turn. Returns (d, t_end)."""
    legs = int(p["legs"])
    r, s = p["turn_radius"], p["spacing"]
    pen = _Pen(p["depth"], p["speed"])
    for i in range(legs):
        pen.line(p["leg"])
        if i == legs - 1:
            break
        sigma = p["side"] * (1.0 if i % 2 == 0 else -1.0)
        pen.arc(r, sigma * math.pi / 2)
        pen.line(s - 2 * r)
        pen.arc(r, sigma * math.pi / 2)
    t_end = pen.t
    return pen.table(1e4 * p["speed"]), t_end


# ------------------------------------------------------------------------------------------ waypoints

def read_waypoints(path: str) -> np.ndarray:
    """Points (n, 3) in map_ned (m) from a YAML list ([[x, y, z], ...] or {waypoints: [...]}, entries also
    {x:, y:, z:}) or a CSV with the header x,y,z. Errors name the file and the entry."""
    if not os.path.isfile(path):
        raise TrajectoryError(f"waypoint file '{path}' does not exist")
    pts = []
    if path.lower().endswith(".csv"):
        with open(path, newline="") as fh:
            rows = list(csv.reader(fh))
        rows = [r for r in rows if any(c.strip() for c in r)]
        if not rows or [c.strip().lower() for c in rows[0]] != ["x", "y", "z"]:
            raise TrajectoryError(f"waypoint file '{path}': a CSV needs the header x,y,z (m, map_ned), got {rows[0] if rows else 'nothing'}")
        for i, r in enumerate(rows[1:], start=2):
            try:
                pts.append([float(c) for c in r])
            except ValueError:
                raise TrajectoryError(f"waypoint file '{path}', line {i}: not three numbers: {','.join(r)}") from None
            if len(r) != 3:
                raise TrajectoryError(f"waypoint file '{path}', line {i}: needs 3 values x,y,z, got {len(r)}")
    else:
        import yaml

        try:
            with open(path) as fh:
                data = yaml.safe_load(fh)
        except yaml.YAMLError as exc:
            raise TrajectoryError(f"waypoint file '{path}' is not valid YAML: {exc}") from None
        if isinstance(data, dict):
            data = data.get("waypoints")
        if not isinstance(data, list):
            raise TrajectoryError(f"waypoint file '{path}': expected a list of [x, y, z] (or 'waypoints:' holding one)")
        for i, e in enumerate(data):
            if isinstance(e, dict):
                e = [e.get(k) for k in ("x", "y", "z")]
            try:
                row = [float(c) for c in e]
            except (TypeError, ValueError):
                raise TrajectoryError(f"waypoint file '{path}', entry {i}: not three numbers x, y, z: {e!r}") from None
            if len(row) != 3:
                raise TrajectoryError(f"waypoint file '{path}', entry {i}: needs 3 values x, y, z, got {len(row)}")
            pts.append(row)
    return check_waypoints(np.array(pts, dtype=float).reshape(-1, 3), path)


def check_waypoints(pts: np.ndarray, source: str, label: str | None = None, entry: str | None = None) -> np.ndarray:
    """Reject fewer than two points, non-finite values and repeated consecutive points (naming the entry).
    ``label``: how the source is named (default: the waypoint file's path), ``entry``: its entries' name."""
    csv_file = source.lower().endswith(".csv") and entry is None
    label = label or f"waypoint file '{source}'"
    entry = entry or ("line" if csv_file else "entry")
    first = 2 if csv_file else 0      # a CSV's first point is on line 2
    if pts.shape[0] < 2:
        raise TrajectoryError(f"{label}: {pts.shape[0]} point(s); a trajectory needs at least 2")
    for i, p in enumerate(pts):
        if not np.all(np.isfinite(p)):
            raise TrajectoryError(f"{label}, {entry} {i + first}: not finite: {p.tolist()}")
    for i in range(1, pts.shape[0]):
        if np.linalg.norm(pts[i] - pts[i - 1]) < 1e-3:
            raise TrajectoryError(f"{label}, {entry} {i + first}: repeats the point before it "
                                  f"({pts[i].tolist()}); consecutive points must be at least 1 mm apart")
    return pts


def spline_description(pts: np.ndarray, speed: float, accel: float, source: str = "waypoints", t0: float = 0.0):
    """The C² cubic spline in time through ``pts`` under |Ẋ| ≤ speed and |Ẍ| ≤ accel (docs §3).

    Closed list (last point = first, within 1 mm): periodic spline, repeating; open: clamped (at rest
    at both ends), holding the last point after its end. Knot times start at chord/speed and each
    piece's duration is stretched by max(v̂/v, √(â/a)) until every piece holds both limits. The
    spline starts at t0 (s; at rest at the first point before it). Returns (d, duration, closed)."""
    from scipy.interpolate import CubicSpline

    closed = pts.shape[0] >= 3 and np.linalg.norm(pts[-1] - pts[0]) < 1e-3
    if closed:
        pts = pts.copy()
        pts[-1] = pts[0]
    elif pts.shape[0] >= 3 and len({tuple(p) for p in pts}) < 2:
        raise TrajectoryError(f"waypoint file '{source}': all points coincide")
    chord = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    dt = chord / speed
    bc = "periodic" if closed else "clamped"
    u = np.linspace(0.0, 1.0, 41)
    for _ in range(200):
        knots = np.concatenate([[0.0], np.cumsum(dt)])
        cs = CubicSpline(knots, pts, bc_type=bc)
        tt = (knots[:-1, None] + u[None, :] * dt[:, None]).ravel()
        vp = np.linalg.norm(cs(tt, 1), axis=1).reshape(dt.size, -1).max(axis=1)
        ap = np.linalg.norm(cs(tt, 2), axis=1).reshape(dt.size, -1).max(axis=1)
        stretch = np.maximum(vp / speed, np.sqrt(ap / accel))
        if np.all(stretch <= 1.0 + 1e-9):
            break
        dt = dt * np.maximum(1.0, np.minimum(stretch, 1.5) * 1.01 ** (stretch > 1.0))
    else:
        raise TrajectoryError(f"waypoint file '{source}': no time parameterisation holds speed {speed} m/s and "
                              f"acceleration {accel} m/s^2 (peak stretch {stretch.max():.3f} left)")
    c = cs.c                                   # (4, pieces, 3), highest power first
    rows = np.empty((dt.size, PIECE_WIDTH))
    rows[:, 0] = knots[:-1] + t0
    for j in range(3):
        for p in range(4):
            rows[:, 1 + 4 * j + p] = c[3 - p, :, j]
    T = float(knots[-1])
    d = np.concatenate([[KIND_SPLINE, dt.size, T if closed else 0.0, T + t0], rows.ravel()])
    return d, T, closed


def _check_limits(p: dict, source: str) -> None:
    """A speed beyond the vehicle's, or an acceleration bound beyond its lateral limit at that speed: an error."""
    lim = vehicle_limits()
    if p["speed"] > lim.speed:
        raise TrajectoryError(f"{source}: speed {p['speed']} m/s is beyond the vehicle's {lim.speed:.2f} m/s at full thrust")
    a_lim = float(lim.lateral_at(p["speed"]))
    if p["accel"] > a_lim:
        raise TrajectoryError(f"{source}: accel {p['accel']} m/s^2 is beyond the vehicle's lateral limit {a_lim:.3f} "
                              f"m/s^2 at speed {p['speed']} m/s (docs/trajectories.md §4)")


def hold_trajectory(point, params: dict) -> Trajectory:
    """The ``path`` trajectory before any Path: at rest at ``point``."""
    row = np.zeros(PIECE_WIDTH)
    row[1], row[5], row[9] = point
    d = np.concatenate([[KIND_SPLINE, 1, 0.0, 0.0], row])
    return Trajectory("path", dict(params), d, None, 1.0)


def path_trajectory(points, pose_stamps_ns, start_ns: int, params=None, source: str = "Path") -> Trajectory:
    """The ``path`` trajectory of a received nav_msgs/Path (docs/trajectories.md §2): its poses' positions
    (map_ned) time-parameterised as a waypoint list, starting at the Path's header stamp ``start_ns``.
    The poses' stamps must not go back (they order the poses; all zero is fine); an error names ``source``
    and the pose."""
    p = _params("path", parse_params(params or {}))
    _positive("path", p, "speed", "accel")
    _check_limits(p, source)
    stamps = [int(s) for s in pose_stamps_ns]
    for i in range(1, len(stamps)):
        if stamps[i] < stamps[i - 1]:
            raise TrajectoryError(f"{source}, pose {i}: its stamp {stamps[i] / 1e9:.9f} s is before pose {i - 1}'s "
                                  f"{stamps[i - 1] / 1e9:.9f} s: the poses' stamps must not go back")
    pts = check_waypoints(np.asarray(points, dtype=float).reshape(-1, 3), source, label=source, entry="pose")
    d, T, _closed = spline_description(pts, p["speed"], p["accel"], source, t0=int(start_ns) / 1e9)
    return Trajectory("path", p, d, None, T)


PATH_FRAMES = ("", WORLD_NED)      # a received Path's frame: map_ned, or empty


def trajectory_from_path(msg, params=None) -> Trajectory:
    """The ``path`` trajectory of a nav_msgs/Path message ``msg`` (docs/trajectories.md §2): its poses'
    positions (map_ned) time-parameterised under ``params``' speed and accel (k=v strings, a dict, or one
    string "k=v,k=v"), from its header stamp (``path_trajectory``). The one builder of the reference node,
    the controller's any-source mode and the bag analysis: ``msg`` is read by its fields only, so an
    rclpy message and one decoded from a bag (mcap_ros2) give the same description."""
    start = int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)
    source = f"Path of stamp {start / 1e9:.3f} s"
    if msg.header.frame_id not in PATH_FRAMES:
        raise TrajectoryError(f"{source}: frame '{msg.header.frame_id}'; a path is given in {PATH_FRAMES[1]}")
    pts = [(p.pose.position.x, p.pose.position.y, p.pose.position.z) for p in msg.poses]
    stamps = [int(p.header.stamp.sec) * 1_000_000_000 + int(p.header.stamp.nanosec) for p in msg.poses]
    if isinstance(params, str):
        params = [q for q in params.split(",") if q.strip()]
    return path_trajectory(pts, stamps, start, parse_params(params), source)


def parse_params(items) -> dict:
    """``["k=v", ...]`` (or a dict) → {k: v}."""
    if isinstance(items, dict):
        return dict(items)
    out = {}
    for it in items or ():
        k, sep, v = str(it).partition("=")
        if not sep or not k.strip():
            raise TrajectoryError(f"a trajectory parameter is written k=v, got {it!r}")
        out[k.strip()] = v.strip()
    return out


def parse_spec(spec: str):
    """``NAME[:FILE]`` → (name, file or None)."""
    name, _, f = str(spec).partition(":")
    return name.strip(), (f.strip() or None)


def make_trajectory(spec: str = "infinity", params=None, file: str | None = None) -> Trajectory:
    """The trajectory of ``NAME[:FILE]`` with parameters (``k=v`` strings or a dict)."""
    name, f = parse_spec(spec)
    file = file or f
    if name not in FAMILIES:
        raise TrajectoryError(f"unknown trajectory '{name}'; families: {', '.join(FAMILIES)} (waypoints:FILE)")
    p = _params(name, parse_params(params))
    if name != "waypoints" and file:
        raise TrajectoryError(f"trajectory '{name}' takes no file (only waypoints:FILE does)")
    if name == "infinity":
        _positive(name, p, "period")
        d = np.array([KIND_INFINITY, p["ax"], p["ay"], p["z_rate"], p["period"]])
        return Trajectory(name, p, d, None, p["period"])
    if name in ("circle", "helix"):
        _positive(name, p, "radius", "speed")
        _sign(name, p, "direction")
        pitch = p.get("pitch", 0.0)
        turn = 2 * math.pi * p["radius"] / p["speed"]
        d = helix_description(p["radius"], p["speed"], pitch / turn, p["direction"], p["depth"])
        return Trajectory(name, p, d, None, turn)
    if name == "lawnmower":
        _positive(name, p, "legs", "leg", "spacing", "speed", "turn_radius")
        _sign(name, p, "side")
        if p["legs"] != int(p["legs"]):
            raise TrajectoryError(f"trajectory 'lawnmower': 'legs' must be a whole number, got {p['legs']!r}")
        if p["spacing"] < 2 * p["turn_radius"] - 1e-9:
            raise TrajectoryError(f"trajectory 'lawnmower': 'spacing' {p['spacing']} m is less than twice 'turn_radius' "
                                  f"{p['turn_radius']} m; its U-turns need spacing >= 2 r")
        d, t_end = lawnmower_description(p)
        return Trajectory(name, p, d, None, t_end)
    if name == "path":
        _positive(name, p, "speed", "accel")
        _check_limits(p, "trajectory 'path'")
        return hold_trajectory(np.zeros(3), p)
    if not file:
        raise TrajectoryError("trajectory 'waypoints' needs a file: waypoints:FILE (YAML list or CSV x,y,z)")
    _positive(name, p, "speed", "accel")
    _check_limits(p, f"waypoint file '{file}'")
    return _waypoints(read_waypoints(file), p, file, file)


def _waypoints(pts, p: dict, source: str, file: str | None) -> Trajectory:
    d, T, _closed = spline_description(pts, p["speed"], p["accel"], source)
    return Trajectory("waypoints", p, d, file, T)


def waypoints_trajectory(points, params=None, source: str = "inline waypoints") -> Trajectory:
    """The ``waypoints`` trajectory of points given as data ((x, y, z), ... in map_ned, m) instead of a
    file, checked as a file's are (a campaign's drawn missions travel to its workers this way)."""
    p = _params("waypoints", parse_params(params or {}))
    _positive("waypoints", p, "speed", "accel")
    _check_limits(p, source)
    pts = check_waypoints(np.asarray(points, dtype=float).reshape(-1, 3), source, label=source, entry="point")
    return _waypoints(pts, p, source, None)



def build_trajectory(spec: str = "infinity", params=None, infinity=None) -> Trajectory:
    """The one builder of the nodes and the headless runner: ``spec`` NAME[:FILE], ``params`` k=v strings,
    a dict, or one string "k=v,k=v"; ``infinity`` = (a_x, a_y, ż, P), the base of the infinity curve's
    parameters (the reference node's ax, ay, z_rate, period), which ``params`` may override."""
    if isinstance(params, str):
        params = [p for p in params.split(",") if p.strip()]
    given = parse_params(params)
    if parse_spec(spec)[0] == "infinity" and infinity is not None:
        base = dict(zip(("ax", "ay", "z_rate", "period"), (float(v) for v in infinity)))
        base.update(given)
        given = base
    return make_trajectory(spec, given)
