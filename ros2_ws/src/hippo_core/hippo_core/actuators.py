"""Actuator model, model-spec §4: allocation L, its inverse, per-motor saturation; a thruster's thrust
curve and the HippoCampus stack's mixer (docs/hippocampus.md §3).

    [f, τ_roll, τ_pitch, τ_yaw]ᵀ = L T,   T = L⁻¹ U,
    L = [[1, 1, 1, 1], [−C_d, C_d, −C_d, C_d], [−h_a, −h_a, h_a, h_a], [h_a, −h_a, −h_a, h_a]]

The rows of L are orthogonal, so L⁻¹ = Lᵀ diag(1/4, 1/(4C_d²), 1/(4h_a²), 1/(4h_a²)).
"""
import math

import numpy as np

from ._jit import njit
from .params import P_CD, P_HA, P_TMAX

SAT_CLIP = 0    # per-motor clipping to [−T̄, T̄] (the authors' model and the motors)
SAT_SCALE = 1   # direction-preserving: T ← T / max(max_i |T_i| / T̄, 1)
SATURATION_MODES = {"clip": SAT_CLIP, "scale": SAT_SCALE}


@njit
def allocation_matrix(P):
    """L of spec §4 (rows: thrust, roll, pitch, yaw; columns: motors 1..4)."""
    h, c = P[P_HA], P[P_CD]
    return np.array([[1.0, 1.0, 1.0, 1.0],
                     [-c, c, -c, c],
                     [-h, -h, h, h],
                     [h, -h, -h, h]])


@njit
def allocation_inverse(P):
    """L⁻¹ = Lᵀ diag(1/4, 1/(4C_d²), 1/(4h_a²), 1/(4h_a²))."""
    h, c = P[P_HA], P[P_CD]
    L = allocation_matrix(P)
    s = np.array([0.25, 0.25 / (c * c), 0.25 / (h * h), 0.25 / (h * h)])
    Li = np.empty((4, 4))
    for i in range(4):
        for j in range(4):
            Li[i, j] = L[j, i] * s[j]
    return Li


@njit
def motors_from_wrench(f, tr, tp, ty, P, T):
    """T = L⁻¹ [f, τ_roll, τ_pitch, τ_yaw] written into T (4,), e.g. T_1 = f/4 − τ_r/(4C_d) − τ_p/(4h_a) + τ_y/(4h_a)."""
    h, c = P[P_HA], P[P_CD]
    a, b, d = 0.25 * f, 0.25 * tr / c, 0.25 / h
    T[0] = a - b - d * tp + d * ty
    T[1] = a + b - d * tp - d * ty
    T[2] = a - b + d * tp - d * ty
    T[3] = a + b + d * tp + d * ty


@njit
def saturate(T, P, mode, Tsat):
    """Saturate the motor commands T into Tsat; return True when any |T_i| exceeds the limit.

    mode SAT_CLIP: T_i / max(|T_i|/T̄, 1) element-wise (= clipping, spec §4);
    mode SAT_SCALE: all T_i divided by the largest utilisation max_i |T_i|/T̄ when it exceeds 1.
    """
    lim = P[P_TMAX]
    worst = 0.0
    for i in range(4):
        util = abs(T[i]) / lim
        if util > worst:
            worst = util
    if mode == SAT_SCALE:
        s = worst if worst > 1.0 else 1.0
        for i in range(4):
            Tsat[i] = T[i] / s
    else:
        for i in range(4):
            util = abs(T[i]) / lim
            Tsat[i] = T[i] / (util if util > 1.0 else 1.0)
    return worst > 1.0


@njit
def wrench_from_motors(T, P):
    """U = L T → (f, τ_roll, τ_pitch, τ_yaw)."""
    h, c = P[P_HA], P[P_CD]
    f = T[0] + T[1] + T[2] + T[3]
    tr = c * (-T[0] + T[1] - T[2] + T[3])
    tp = h * (-T[0] - T[1] + T[2] + T[3])
    ty = h * (T[0] - T[1] - T[2] + T[3])
    return f, tr, tp, ty


# thrust curve of a thruster (docs/hippocampus.md §3): the layout of a curve array C (6,)
C_A, C_B, C_C, C_NMAX, C_ZERO, C_REVERSE, C_SIZE = 0, 1, 2, 3, 4, 5, 6
# the stack's curve (HippoCampusRobotics/hippo_control config/actuator_mixer/hippocampus_default.yaml:39-44):
# F(n) = a n² + b n + c [N], n in rev/s up to 50; a zero output below 1e-6 N; its mixer is symmetric
HIPPOCAMPUS_CURVE = (3.313e-3, 0.1086, -0.8576, 50.0, 1e-6, 1.0)


@njit
def curve_force(n, C):
    """F(n) = a n² + b n + c of the curve C at the rotor speed n ≥ 0 (rev/s), never below 0 (the dead band)."""
    F = C[C_A] * n * n + C[C_B] * n + C[C_C]
    return F if F > 0.0 else 0.0


@njit
def curve_thrust(u, C, limit):
    """The thrust of a normalised command u ∈ [−1, 1] (rev/s over n_max), scaled so that u = 1 gives
    ``limit``: limit·F(|u| n_max)/F(n_max), times C_REVERSE for u < 0."""
    a = u if u >= 0.0 else -u
    y = limit * curve_force(a * C[C_NMAX], C) / curve_force(C[C_NMAX], C)
    return y if u >= 0.0 else -C[C_REVERSE] * y


@njit
def curve_command(thrust, C, limit):
    """The inverse of ``curve_thrust`` (the stack's mixer): the normalised command of a thrust, 0 below the
    zero threshold (in the curve's N), the rotor speed of F(n) = |thrust| F(n_max)/limit (÷ C_REVERSE for
    thrust < 0) over n_max otherwise. Not clipped: |u| > 1 asks for more than the thruster has."""
    a, b, c = C[C_A], C[C_B], C[C_C]
    F = (thrust if thrust >= 0.0 else -thrust / C[C_REVERSE]) * curve_force(C[C_NMAX], C) / limit
    if F < C[C_ZERO]:
        return 0.0
    if a == 0.0:
        n = (F - c) / b if b != 0.0 else 0.0
    else:
        n = (-b + math.sqrt(b * b - 4.0 * a * (c - F))) / (2.0 * a)
    u = n / C[C_NMAX]
    return u if thrust >= 0.0 else -u


@njit
def mix_commands(T, C, limit, u):
    """The stack's mixer on motor thrusts T (4,): u_i = ``curve_command``(T_i), all four divided by
    max(max_i |u_i|, 1) (scaled down together); writes u, returns whether it scaled."""
    worst = 1.0
    for i in range(4):
        u[i] = curve_command(T[i], C, limit)
        if abs(u[i]) > worst:
            worst = abs(u[i])
    for i in range(4):
        u[i] = u[i] / worst
    return worst > 1.0
