"""6-DOF HippoCampus model, model-spec §3 (paper eq. (1)).

State x (12,), 0-based here: x[0:3] = X = (x, y, z) NED position [m]; x[3:6] = Θ = (φ, θ, ψ) ZYX
Euler angles [rad], ψ unwrapped; x[6:9] = ν = (u, v, w) body linear velocity [m/s];
x[9:12] = ω = (p, q, r) body angular velocity [rad/s].

    Ẋ = R(Θ) ν,   Θ̇ = T(Θ) ω,   M v̇ = τ − C(v) v − D(v) v − g(η)

with the diagonal total inertia M, C(v) from the total M (Fossen Thm 3.2), quadratic damping D(v)
(the paper's, purely quadratic) plus an optional linear part D_l (a vehicle file's ``damping_linear_*``:
0 in the paper's set, the hippo3 model's only damping; docs/hippocampus.md §11) and the restoring
moment of a neutrally buoyant vehicle. All functions are numba
kernels (see ``_jit``) that read the packed parameter array of :mod:`hippo_core.params`.
"""
import math

import numpy as np

from ._jit import njit
from .params import P_D, P_DL, P_M, P_VC, P_W


@njit
def rotation_matrix(phi, theta, psi):
    """R(Θ) = Rz(ψ) Ry(θ) Rx(φ), body → NED (spec §3)."""
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    R = np.empty((3, 3))
    R[0, 0] = cp * ct
    R[0, 1] = cp * st * sf - sp * cf
    R[0, 2] = cp * cf * st + sp * sf
    R[1, 0] = sp * ct
    R[1, 1] = sp * st * sf + cp * cf
    R[1, 2] = sp * cf * st - cp * sf
    R[2, 0] = -st
    R[2, 1] = ct * sf
    R[2, 2] = ct * cf
    return R


@njit
def euler_rate_matrix(phi, theta):
    """T(Θ) with Θ̇ = T(Θ) ω (spec §3); singular at θ = ±π/2."""
    cf, sf = math.cos(phi), math.sin(phi)
    ct, tt = math.cos(theta), math.tan(theta)
    T = np.empty((3, 3))
    T[0, 0] = 1.0
    T[0, 1] = sf * tt
    T[0, 2] = cf * tt
    T[1, 0] = 0.0
    T[1, 1] = cf
    T[1, 2] = -sf
    T[2, 0] = 0.0
    T[2, 1] = sf / ct
    T[2, 2] = cf / ct
    return T


@njit
def euler_rate_matrix_inv(phi, theta):
    """T(Θ)⁻¹ = [[1, 0, −sθ], [0, cφ, sφ cθ], [0, −sφ, cφ cθ]] (spec §8, Σ3)."""
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    Ti = np.empty((3, 3))
    Ti[0, 0] = 1.0
    Ti[0, 1] = 0.0
    Ti[0, 2] = -st
    Ti[1, 0] = 0.0
    Ti[1, 1] = cf
    Ti[1, 2] = sf * ct
    Ti[2, 0] = 0.0
    Ti[2, 1] = -sf
    Ti[2, 2] = cf * ct
    return Ti


@njit
def coriolis_matrix(v, P):
    """C(v) = [[0, −S(M1ν)], [−S(M1ν), −S(M2ω)]] built from the total M (spec §3); skew-symmetric."""
    a0, a1, a2 = P[P_M] * v[0], P[P_M + 1] * v[1], P[P_M + 2] * v[2]
    b0, b1, b2 = P[P_M + 3] * v[3], P[P_M + 4] * v[4], P[P_M + 5] * v[5]
    C = np.zeros((6, 6))
    # -S(a) with S(a) = [[0, -a2, a1], [a2, 0, -a0], [-a1, a0, 0]]
    Sa = np.array([[0.0, a2, -a1], [-a2, 0.0, a0], [a1, -a0, 0.0]])
    Sb = np.array([[0.0, b2, -b1], [-b2, 0.0, b0], [b1, -b0, 0.0]])
    C[0:3, 3:6] = Sa
    C[3:6, 0:3] = Sa
    C[3:6, 3:6] = Sb
    return C


@njit
def damping_forces(v, P):
    """D(v) v = [d_i |v_i| v_i + l_i v_i] (quadratic damping, spec §3, and the linear l_i of P_DL)."""
    out = np.empty(6)
    for i in range(6):
        out[i] = P[P_D + i] * abs(v[i]) * v[i] + P[P_DL + i] * v[i]
    return out


@njit
def restoring_forces(phi, theta, P):
    """g(η) = [0, 0, 0, W cosθ sinφ, W sinθ, 0], W = z_g g m (neutral buoyancy, spec §3)."""
    out = np.zeros(6)
    out[3] = P[P_W] * math.cos(theta) * math.sin(phi)
    out[4] = P[P_W] * math.sin(theta)
    return out


@njit
def body_forces(x, P, f, tau_roll, tau_pitch, tau_yaw):
    """τ + n(x) of M v̇ = τ + n(x), as 6 scalars, with τ = [f, 0, 0, τ_roll, τ_pitch, τ_yaw] and n the
    Coriolis, damping and restoring terms (spec §3):

        n_1..3 = (M1ν)×ω − D1ν,   n_4..6 = (M1ν)×ν + (M2ω)×ω − D2ω − g2(φ, θ)

    (−C(v)v − D(v)v − g(η) with C from the total M). The plant (``vehicle_derivative``) and the
    passive laws' model terms (H of Σ2 and O of Σ4, spec §8: τ = 0) both use this one function; τ
    is added first so that both keep the rounding of the authors' term order.
    """
    phi, theta = x[3], x[4]
    u, v, w = x[6], x[7], x[8]
    p, q, r = x[9], x[10], x[11]
    a0, a1, a2 = P[P_M] * u, P[P_M + 1] * v, P[P_M + 2] * w                # a = M1 ν
    b0, b1, b2 = P[P_M + 3] * p, P[P_M + 4] * q, P[P_M + 5] * r            # b = M2 ω
    W = P[P_W]
    n0 = f + (a1 * r - a2 * q) - P[P_D] * abs(u) * u
    n1 = 0.0 + (a2 * p - a0 * r) - P[P_D + 1] * abs(v) * v
    n2 = 0.0 + (a0 * q - a1 * p) - P[P_D + 2] * abs(w) * w
    n3 = tau_roll + (a1 * w - a2 * v) + (b1 * r - b2 * q) - P[P_D + 3] * abs(p) * p - W * math.cos(theta) * math.sin(phi)
    n4 = tau_pitch + (a2 * u - a0 * w) + (b2 * p - b0 * r) - P[P_D + 4] * abs(q) * q - W * math.sin(theta)
    n5 = tau_yaw + (a0 * v - a1 * u) + (b0 * q - b1 * p) - P[P_D + 5] * abs(r) * r
    if P[P_DL] != 0.0 or P[P_DL + 1] != 0.0 or P[P_DL + 2] != 0.0 or P[P_DL + 3] != 0.0 or P[P_DL + 4] != 0.0 \
            or P[P_DL + 5] != 0.0:
        # linear damping (a vehicle file's damping_linear_*): skipped when zero, so the paper's vehicle
        # keeps its rounding bit for bit
        n0 -= P[P_DL] * u
        n1 -= P[P_DL + 1] * v
        n2 -= P[P_DL + 2] * w
        n3 -= P[P_DL + 3] * p
        n4 -= P[P_DL + 4] * q
        n5 -= P[P_DL + 5] * r
    return n0, n1, n2, n3, n4, n5


@njit
def vehicle_derivative(x, f, tau_roll, tau_pitch, tau_yaw, P, xdot):
    """Write ẋ of the unforced-by-disturbance model into ``xdot`` (spec §3, paper eq. (1)).

    (f, τ_roll, τ_pitch, τ_yaw) is the *applied* (saturated) input; τ = [f, 0, 0, τ_roll, τ_pitch, τ_yaw].
        Ẋ = R(Θ) ν,   Θ̇ = T(Θ) ω,   M v̇ = τ + n(x)   (``body_forces``)
    With a current v_c in P (the plant's, docs/currents.md) n takes the relative velocity ν − Rᵀv_c.
    """
    phi, theta, psi = x[3], x[4], x[5]
    u, v, w = x[6], x[7], x[8]
    p, q, r = x[9], x[10], x[11]
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    # kinematics Ẋ = R ν
    xdot[0] = cp * ct * u + (cp * st * sf - sp * cf) * v + (cp * cf * st + sp * sf) * w
    xdot[1] = sp * ct * u + (sp * st * sf + cp * cf) * v + (sp * cf * st - cp * sf) * w
    xdot[2] = -st * u + ct * sf * v + ct * cf * w
    # Θ̇ = T ω
    tt = st / ct
    xdot[3] = p + sf * tt * q + cf * tt * r
    xdot[4] = cf * q - sf * r
    xdot[5] = (sf * q + cf * r) / ct
    vc0, vc1, vc2 = P[P_VC], P[P_VC + 1], P[P_VC + 2]
    if vc0 != 0.0 or vc1 != 0.0 or vc2 != 0.0:
        # a current (docs/currents.md §1): n(x) of the relative velocity ν_r = ν − Rᵀv_c, and
        # ν̇ = ν̇_r + d/dt(Rᵀv_c) = ν̇_r − ω × Rᵀv_c (v_c held over the tick)
        c0, c1, c2 = _current_in_body(cf, sf, ct, st, cp, sp, vc0, vc1, vc2)
        xr = x.copy()
        xr[6], xr[7], xr[8] = u - c0, v - c1, w - c2
        g0, g1, g2, g3, g4, g5 = body_forces(xr, P, f, tau_roll, tau_pitch, tau_yaw)
        xdot[6] = g0 / P[P_M] - (q * c2 - r * c1)
        xdot[7] = g1 / P[P_M + 1] - (r * c0 - p * c2)
        xdot[8] = g2 / P[P_M + 2] - (p * c1 - q * c0)
        xdot[9] = g3 / P[P_M + 3]
        xdot[10] = g4 / P[P_M + 4]
        xdot[11] = g5 / P[P_M + 5]
        return
    # kinetics M v̇ = τ + n
    g0, g1, g2, g3, g4, g5 = body_forces(x, P, f, tau_roll, tau_pitch, tau_yaw)
    xdot[6] = g0 / P[P_M]
    xdot[7] = g1 / P[P_M + 1]
    xdot[8] = g2 / P[P_M + 2]
    xdot[9] = g3 / P[P_M + 3]
    xdot[10] = g4 / P[P_M + 4]
    xdot[11] = g5 / P[P_M + 5]


@njit
def _current_in_body(cf, sf, ct, st, cp, sp, vc0, vc1, vc2):
    """Rᵀ(Θ) v_c: the current in the body frame (the cosines and sines of φ, θ, ψ)."""
    c0 = cp * ct * vc0 + sp * ct * vc1 - st * vc2
    c1 = (cp * st * sf - sp * cf) * vc0 + (sp * st * sf + cp * cf) * vc1 + ct * sf * vc2
    c2 = (cp * cf * st + sp * sf) * vc0 + (sp * cf * st - cp * sf) * vc1 + ct * cf * vc2
    return c0, c1, c2


@njit
def model_forces(x, P):
    """The laws' model terms n(x) (``body_forces`` at τ = 0, spec §3); with a current v_c in P (the
    controller's: an estimator's v̂_c, docs/currents.md §3) the water-relative ones the plant has,
    M ν̇ = τ + n(x_r) − M (ω × Rᵀv_c) with ν_r = ν − Rᵀv_c (``vehicle_derivative``)."""
    vc0, vc1, vc2 = P[P_VC], P[P_VC + 1], P[P_VC + 2]
    if vc0 == 0.0 and vc1 == 0.0 and vc2 == 0.0:
        return body_forces(x, P, 0.0, 0.0, 0.0, 0.0)
    phi, theta, psi = x[3], x[4], x[5]
    c0, c1, c2 = _current_in_body(math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta),
                                  math.cos(psi), math.sin(psi), vc0, vc1, vc2)
    p, q, r = x[9], x[10], x[11]
    xr = x.copy()
    xr[6], xr[7], xr[8] = x[6] - c0, x[7] - c1, x[8] - c2
    g0, g1, g2, g3, g4, g5 = body_forces(xr, P, 0.0, 0.0, 0.0, 0.0)
    return (g0 - P[P_M] * (q * c2 - r * c1), g1 - P[P_M + 1] * (r * c0 - p * c2),
            g2 - P[P_M + 2] * (p * c1 - q * c0), g3, g4, g5)


@njit
def mechanical_energy(x, P):
    """Kinetic ½ vᵀ M v plus restoring potential W (1 − cosφ cosθ) (∂/∂Θ of it gives g2)."""
    kin = 0.0
    for i in range(6):
        kin += 0.5 * P[P_M + i] * x[6 + i] * x[6 + i]
    return kin + P[P_W] * (1.0 - math.cos(x[3]) * math.cos(x[4]))
