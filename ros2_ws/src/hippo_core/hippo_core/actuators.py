"""Actuator model, model-spec §4: allocation L, its inverse, per-motor saturation.

    [f, τ_roll, τ_pitch, τ_yaw]ᵀ = L T,   T = L⁻¹ U,
    L = [[1, 1, 1, 1], [−C_d, C_d, −C_d, C_d], [−h_a, −h_a, h_a, h_a], [h_a, −h_a, −h_a, h_a]]

The rows of L are orthogonal, so L⁻¹ = Lᵀ diag(1/4, 1/(4C_d²), 1/(4h_a²), 1/(4h_a²)).
"""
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
