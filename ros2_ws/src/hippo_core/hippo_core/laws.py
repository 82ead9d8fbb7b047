"""Control-law kernels: PD (spec §10), Passive (spec §8, paper §IV-B eqs. (6)–(10)),
C-Passive (spec §9, paper §IV-D), C-PD (spec §11) and the HippoCampus stack's own cascade
(docs/hippocampus.md).

Every law maps (t, state x, reference position X_ref) to the wrench U = [f, τ_roll, τ_pitch, τ_yaw]
(the motor commands are L⁻¹U, see ``controller``) and fills a diagnostics vector (layout ``D_*``).
Gains come as a table G (rows, 4) with columns [k_min, k_max, β, η] of the slider concave factor
(spec §7). Time derivatives follow the Simulink Derivative block (spec §2) through a memory in the
controller state that the caller commits, so one kernel serves the continuous-time and the sampled
loop. The diagnostics layout, the gain table and the derivative memory in full:
docs/modules.md#hippo_corelaws.
"""
import math

import numpy as np

from ._jit import njit
from .actuators import motors_from_wrench
from .model import model_forces, rotation_matrix
from .params import P_CD, P_D, P_DL, P_HA, P_M, P_TMAX

from .geometry import EPS, TWO_PI, direction, matlab_mod, slider, wrap_to_2pi, wrap_to_pi

LAW_PD = 0
LAW_PASSIVE = 1
LAW_CONCAVE_PASSIVE = 2
LAW_CONCAVE_PD = 3
LAW_HIPPOCAMPUS = 4
LAW_HIPPOCAMPUS_TUNED = 5      # the same cascade with the gains of a search on this reference (docs/hippocampus.md §10)
LAW_IDS = {"pd": LAW_PD, "passive": LAW_PASSIVE, "concave_passive": LAW_CONCAVE_PASSIVE, "concave_pd": LAW_CONCAVE_PD,
           "hippocampus": LAW_HIPPOCAMPUS, "hippocampus_tuned": LAW_HIPPOCAMPUS_TUNED}
LAW_NAMES = {v: k for k, v in LAW_IDS.items()}
LAW_LABELS = {"pd": "PD", "passive": "Passive", "concave_passive": "C-Passive", "concave_pd": "C-PD",
              "hippocampus": "HippoCampus", "hippocampus_tuned": "HC-tuned"}

# diagnostics layout
D_V, D_K, D_Y, D_SIZE = 0, 4, 12, 20
MEM_SIZE = 9            # derivative memory: ν_f2 (3), Θ_d (3), ω_f (3)

# gain table rows
G_Q1, G_Q2, G_Q3, G_Q4, G_PASSIVE_ROWS = 0, 1, 2, 5, 8
G_KPOS, G_KVEL, G_KP, G_KD, G_KOMEGA, G_PD_ROWS = 0, 1, 2, 5, 8, 11
G_HPOS, G_HVEL, G_HFF, G_HKP, G_HKD, G_HIPPO_ROWS = 0, 1, 2, 3, 6, 9
FLT_EPSILON = 1.1920928955078125e-07   # C's FLT_EPSILON: the stack's "no thrust vector" threshold on ‖F_d‖²


@njit
def gain(G, row, rho, concave):
    """Gain of table row ``row``: the slider concave factor of ρ, or the constant k_max."""
    if concave:
        return slider(rho, G[row, 0], G[row, 1], G[row, 2], G[row, 3])
    return G[row, 1]


@njit
def discrete_rate(a, ts):
    """The rate a_d whose forward-Euler pole 1 − a_d·Ts is the exact pole e^(−a·Ts) of ŷ' = −a ŷ.

    a_d = (1 − e^(−a Ts))/Ts: 0 < a_d Ts < 1 for every a > 0 (the discrete loop is stable for any
    gain), a_d → a as Ts → 0, and a_d increases monotonically with a (docs/sampled-data-design.md).
    """
    if ts <= 0.0:
        return a
    return -math.expm1(-a * ts) / ts


@njit
def governed(k, G, row, on, o, lam):
    """The saturation governor (docs §9): k_min + λ (k − k_min) for a governed row (``o.governed``), else k."""
    if on and o.governed[row]:
        return G[row, 0] + lam * (k - G[row, 0])
    return k


@njit
def governor_update(lam, U, P, o):
    """λ of the next sample: down by Ts/τ_down if the command U saturates a motor (|L⁻¹U|_i > T̄,
    spec §4), else up by Ts/τ_up (``o.gov_tau_down``, ``o.gov_tau_up``), within [0, 1]."""
    T = np.empty(4)
    motors_from_wrench(U[0], U[1], U[2], U[3], P, T)
    saturated = np.max(np.abs(T)) > P[P_TMAX]
    lam = lam - o.ts / o.gov_tau_down if saturated else lam + o.ts / o.gov_tau_up
    return 0.0 if lam < 0.0 else (1.0 if lam > 1.0 else lam)


@njit
def any_governed(o):
    for i in range(o.governed.shape[0]):
        if o.governed[i]:
            return True
    return False


@njit
def block_derivative(value, stored, t, t_mem, has_mem):
    """Simulink Derivative block (spec §2): (u(t) − u(t_last))/(t − t_last), 0 before any storage."""
    if not has_mem:
        return 0.0
    return (value - stored) / (t - t_mem)


@njit
def signal_rate(value, stored, t, t_mem, has_mem, tau, ts):
    """(rate, sample to store) of a feed-forward signal: the Derivative block (spec §2), or with a filter
    τ > 0 (sampled design only) the command filter's ``filtered_derivative`` (dynamic surface control:
    the derivative of a first-order low-pass, noise gain 1/τ instead of 1/Ts)."""
    if tau > 0.0 and ts > 0.0:
        return filtered_derivative(value, stored, has_mem, tau, ts)
    return block_derivative(value, stored, t, t_mem, has_mem), value


@njit
def filtered_derivative(value, z, has_mem, tau, ts):
    """(ż, z_next) of the first-order command filter τ ż + z = value sampled at Ts: ż = (value − z)/τ
    and the exact step z_next = z + (1 − e^(−Ts/τ))(value − z); z starts at the first value (ż = 0)."""
    if not has_mem:
        return 0.0, value
    return (value - z) / tau, z - math.expm1(-ts / tau) * (value - z)


@njit
def passive_law(t, x, xref, G, concave, P, o, s, dnew, U, diag):
    """Passive (concave=False, spec §8) or concave-passive (concave=True, spec §9) law.

    Σ1 ŷ1 = Γ1ᵀ Rᵀ X_e, ν* = −Q1 ŷ1, Θ_d = [0, θ_d, ψ_d] (paper §IV-B.1, eq. (6));
    Σ2 f = −(Q2 ŷ2 + Hᵀ M1 Γ)/(e1ᵀ M1 Γ + eps) (eq. (8));
    Σ3 ω_f = T(Θ̄)⁻¹(−Q3 ŷ3 + Θ̇_d) (§IV-B.3);
    Σ4 τ2 = M2⁻¹(−Q4 ŷ4 − M2 O + M2 M2 ω̇_f) (eq. (9)).

    Options ``o`` (the sampled-data design, docs/sampled-data-design.md): with o.ts > 0 the loops
    marked map_* use the discretely exact gain (``discrete_rate`` applied to the loop rate after the
    concave factor), with wrap_yaw the backward difference of ψ_d is wrapped to (−π, π] and V3 uses
    the wrapped yaw error, the Σ4 axes in cap_axes keep a·Ts ≤ rate_cap, and the concave factors of
    the governed gain rows rise above k_min only by the governor's λ (``s.lam``; the next value is
    returned, see ``governor_update``). All-zero options are the published law.
    """
    ts = o.ts
    wrap = o.wrap_yaw != 0
    gov = concave and ts > 0.0 and any_governed(o)
    has_mem = s.has_mem != 0
    t_mem = s.t_mem
    mem = s.mem
    lam = s.lam                                                   # governor: λ of this sample
    phi, theta, psi = x[3], x[4], x[5]
    u, v, w = x[6], x[7], x[8]
    p, q, r = x[9], x[10], x[11]
    m1, m2, m3 = P[P_M], P[P_M + 1], P[P_M + 2]
    j1, j2, j3 = P[P_M + 3], P[P_M + 4], P[P_M + 5]

    # ---- Σ1: position, "velocity command" ------------------------------------------------
    xe0, xe1, xe2 = x[0] - xref[0], x[1] - xref[1], x[2] - xref[2]
    R = rotation_matrix(phi, theta, psi)
    rb0 = R[0, 0] * xe0 + R[1, 0] * xe1 + R[2, 0] * xe2      # Rᵀ X_e
    rb1 = R[0, 1] * xe0 + R[1, 1] * xe1 + R[2, 1] * xe2
    rb2 = R[0, 2] * xe0 + R[1, 2] * xe1 + R[2, 2] * xe2
    ub = 0.5 if u < 0.5 else u                                 # clamp used for the direction only
    g10, g11, g12 = direction(ub, v, w)
    y1 = g10 * rb0 + g11 * rb1 + g12 * rb2
    V1 = 0.5 * (xe0 * xe0 + xe1 * xe1 + xe2 * xe2)
    Q1 = governed(gain(G, G_Q1, V1, concave), G, G_Q1, gov, o, lam)
    if ts > 0.0 and o.map_position:
        Q1 = discrete_rate(Q1, ts)                                # loop rate a1 = Q1
    guided = o.guidance != 0 and ts > 0.0
    if guided:
        # velocity guidance (robust design): the world-frame velocity command D = Ẋ_ref − Q1 X_e sets the speed
        # (its component along Γ1) and the attitude (its direction), so Θ_d stays well conditioned at small
        # errors; Θ̇_d is analytic, from Ḋ = Ẍ_ref − Q1 (R ν − Ẋ_ref) (Q̇1 neglected), not a difference
        kq = Q1 if o.guidance_gain <= 0.0 or Q1 < o.guidance_gain else o.guidance_gain
        # the correction c = −kq X_e, its norm bounded by the approach speed (a sector nonlinearity:
        # X_eᵀ c ≤ 0 still, so Σ1 stays passive); its rate below is that of the bounded vector
        c0, c1, c2 = -kq * xe0, -kq * xe1, -kq * xe2
        cn = math.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
        bounded = o.approach_speed > 0.0 and cn > o.approach_speed
        if bounded:
            sc = o.approach_speed / cn
            c0, c1, c2 = c0 * sc, c1 * sc, c2 * sc
        D0, D1, D2 = xref[3] + c0, xref[4] + c1, xref[5] + c2
        nu_star = g10 * (R[0, 0] * D0 + R[1, 0] * D1 + R[2, 0] * D2) + g11 * (R[0, 1] * D0 + R[1, 1] * D1 + R[2, 1] * D2) \
            + g12 * (R[0, 2] * D0 + R[1, 2] * D1 + R[2, 2] * D2)
        h = math.sqrt(D0 * D0 + D1 * D1)
        theta_d = math.atan2(-D2, h + EPS)
        psi_d = wrap_to_2pi(math.atan2(D1, D0))
        vw0 = R[0, 0] * u + R[0, 1] * v + R[0, 2] * w                # Ẋ = R ν
        vw1 = R[1, 0] * u + R[1, 1] * v + R[1, 2] * w
        vw2 = R[2, 0] * u + R[2, 1] * v + R[2, 2] * w
        ed0, ed1, ed2 = vw0 - xref[3], vw1 - xref[4], vw2 - xref[5]     # Ẋ_e
        if bounded:                       # ċ = −(v̄/|X_e|)(I − n nᵀ) Ẋ_e, n = X_e/|X_e|
            xn = math.sqrt(xe0 * xe0 + xe1 * xe1 + xe2 * xe2)
            nx0, nx1, nx2 = xe0 / xn, xe1 / xn, xe2 / xn
            nd = nx0 * ed0 + nx1 * ed1 + nx2 * ed2
            gq = o.approach_speed / xn
            Dd0 = xref[6] - gq * (ed0 - nd * nx0)
            Dd1 = xref[7] - gq * (ed1 - nd * nx1)
            Dd2 = xref[8] - gq * (ed2 - nd * nx2)
        else:
            Dd0 = xref[6] - kq * ed0
            Dd1 = xref[7] - kq * ed1
            Dd2 = xref[8] - kq * ed2
        hh = D0 * D0 + D1 * D1 + EPS
        hd = (D0 * Dd0 + D1 * Dd1) / (h + EPS)
        psi_rate = (D0 * Dd1 - D1 * Dd0) / hh
        theta_rate = (-Dd2 * h + D2 * hd) / (D2 * D2 + h * h + EPS)
    else:
        nu_star = -Q1 * y1
        theta_d = math.atan2(xe2, math.sqrt(xe0 * xe0 + xe1 * xe1) + EPS)
        psi_d = wrap_to_2pi(math.atan2(-xe1, -xe0))
        psi_rate = theta_rate = 0.0
    nf0, nf1, nf2 = g10 * nu_star, g11 * nu_star, g12 * nu_star   # ν_f2 = Γ1 ν*

    # Derivative blocks: ν̇_f2 and Θ̇_d
    dnew[3], dnew[4], dnew[5] = 0.0, theta_d, psi_d
    nfd0, dnew[0] = signal_rate(nf0, mem[0], t, t_mem, has_mem, o.filter_tau, ts)
    nfd1, dnew[1] = signal_rate(nf1, mem[1], t, t_mem, has_mem, o.filter_tau, ts)
    nfd2, dnew[2] = signal_rate(nf2, mem[2], t, t_mem, has_mem, o.filter_tau, ts)
    thd0 = block_derivative(0.0, mem[3], t, t_mem, has_mem)
    if guided:
        thd1, thd2 = theta_rate, psi_rate
    else:
        thd1 = block_derivative(theta_d, mem[4], t, t_mem, has_mem)
        if wrap and has_mem:
            thd2 = wrap_to_pi(psi_d - mem[5]) / (t - t_mem)           # ψ_d crosses 0/2π on other references
        else:
            thd2 = block_derivative(psi_d, mem[5], t, t_mem, has_mem)

    # ---- Σ2: surge / thrust --------------------------------------------------------------
    g0, g1, g2 = direction(u, v, w)
    gam1 = g0 if g0 > 0.5 else 0.5
    y2 = u / gam1
    yh2 = y2 - nu_star
    n0, n1, n2, o0, o1, o2 = model_forces(x, P)   # the model's n(x) (spec §3; in a current v̂_c, n(x_r))
    if o.disturbance_ff != 0:                                 # + M d̂: the estimator's disturbance (docs §10)
        n0, n1, n2 = n0 + m1 * s.d_hat[0], n1 + m2 * s.d_hat[1], n2 + m3 * s.d_hat[2]
        o0, o1, o2 = o0 + j1 * s.d_hat[3], o1 + j2 * s.d_hat[4], o2 + j3 * s.d_hat[5]
    h0 = n0 - m1 * nfd0                                       # H = (M1ν)×ω − D1ν − M1 ν̇_f2
    h1 = n1 - m2 * nfd1
    h2 = n2 - m3 * nfd2
    mg0, mg1, mg2 = m1 * g0, m2 * g1, m3 * g2                 # M1 Γ
    V2 = 0.5 * yh2 * yh2 * (mg0 * mg0 + mg1 * mg1 + mg2 * mg2)
    Q2 = governed(gain(G, G_Q2, V2, concave), G, G_Q2, gov, o, lam)
    if ts > 0.0 and o.map_surge:
        n2 = mg0 * mg0 + mg1 * mg1 + mg2 * mg2                   # loop rate a2 = Q2/‖M1Γ‖²
        Q2 = n2 * discrete_rate(Q2 / n2, ts)
    f = -(Q2 * yh2 + (h0 * mg0 + h1 * mg1 + h2 * mg2)) / (mg0 + EPS)

    # ---- Σ3: attitude kinematics ---------------------------------------------------------
    thb = theta if theta < 1.0 else 1.0
    thb = thb if thb > -1.0 else -1.0
    e0, e1, e2 = phi, thb - theta_d, psi - psi_d
    V3_unwrapped = 0.5 * (e0 * e0 + e1 * e1 + e2 * e2)
    e2 = wrap_to_pi(e2)
    # V3 of the concave law uses the unwrapped yaw difference in the authors' model (spec §9); with the
    # design's wrap option it is the paper's ½ŷ3ᵀŷ3 of the wrapped error (no (2πn)² after a heading wrap)
    V3 = V3_unwrapped if (concave and not wrap) else 0.5 * (e0 * e0 + e1 * e1 + e2 * e2)
    Q30 = governed(gain(G, G_Q3, V3, concave), G, G_Q3, gov, o, lam)
    Q31 = governed(gain(G, G_Q3 + 1, V3, concave), G, G_Q3 + 1, gov, o, lam)
    Q32 = governed(gain(G, G_Q3 + 2, V3, concave), G, G_Q3 + 2, gov, o, lam)
    if o.attitude_cap > 0.0:                                      # time-scale separation from Σ4 (docs §10)
        Q31 = o.attitude_cap if Q31 > o.attitude_cap else Q31
        Q32 = o.attitude_cap if Q32 > o.attitude_cap else Q32
    if ts > 0.0 and o.map_attitude:                                # loop rates a3 = Q3
        Q30, Q31, Q32 = discrete_rate(Q30, ts), discrete_rate(Q31, ts), discrete_rate(Q32, ts)
    c0, c1, c2 = -Q30 * e0 + thd0, -Q31 * e1 + thd1, -Q32 * e2 + thd2
    cf, sf = math.cos(phi), math.sin(phi)
    cb, sb = math.cos(thb), math.sin(thb)
    wf0 = c0 - sb * c2                                         # T(Θ̄)⁻¹ c
    wf1 = cf * c1 + sf * cb * c2
    wf2 = -sf * c1 + cf * cb * c2
    wfd0, dnew[6] = signal_rate(wf0, mem[6], t, t_mem, has_mem, o.filter_tau, ts)
    wfd1, dnew[7] = signal_rate(wf1, mem[7], t, t_mem, has_mem, o.filter_tau, ts)
    wfd2, dnew[8] = signal_rate(wf2, mem[8], t, t_mem, has_mem, o.filter_tau, ts)

    # ---- Σ4: angular rates ---------------------------------------------------------------
    y40, y41, y42 = p - wf0, q - wf1, r - wf2
    V4 = 0.5 * ((j1 * y40) ** 2 + (j2 * y41) ** 2 + (j3 * y42) ** 2)
    Q40 = governed(gain(G, G_Q4, V4, concave), G, G_Q4, gov, o, lam)
    Q41 = governed(gain(G, G_Q4 + 1, V4, concave), G, G_Q4 + 1, gov, o, lam)
    Q42 = governed(gain(G, G_Q4 + 2, V4, concave), G, G_Q4 + 2, gov, o, lam)
    if ts > 0.0 and o.map_rate:                                   # loop rates a4 = Q4/M2²
        a40, a41, a42 = Q40 / (j1 * j1), Q41 / (j2 * j2), Q42 / (j3 * j3)
        cap = o.rate_cap / ts if o.rate_cap > 0.0 else 0.0
        if cap > 0.0:                                             # feasibility-aware cap of the rate
            if o.cap_axes[0] and a40 > cap:
                a40 = cap
            if o.cap_axes[1] and a41 > cap:
                a41 = cap
            if o.cap_axes[2] and a42 > cap:
                a42 = cap
        Q40 = j1 * j1 * discrete_rate(a40, ts)
        Q41 = j2 * j2 * discrete_rate(a41, ts)
        Q42 = j3 * j3 * discrete_rate(a42, ts)
    U[0] = f                                                      # O = n_4..6 of the model
    U[1] = -Q40 * y40 / j1 - o0 + j1 * wfd0
    U[2] = -Q41 * y41 / j2 - o1 + j2 * wfd1
    U[3] = -Q42 * y42 / j3 - o2 + j3 * wfd2
    lam_next = governor_update(lam, U, P, o) if gov else 1.0

    diag[D_V], diag[D_V + 1], diag[D_V + 2], diag[D_V + 3] = V1, V2, V3, V4
    diag[D_K], diag[D_K + 1] = Q1, Q2
    diag[D_K + 2], diag[D_K + 3], diag[D_K + 4] = Q30, Q31, Q32
    diag[D_K + 5], diag[D_K + 6], diag[D_K + 7] = Q40, Q41, Q42
    diag[D_Y], diag[D_Y + 1] = y1, yh2
    diag[D_Y + 2], diag[D_Y + 3], diag[D_Y + 4] = e0, e1, e2
    diag[D_Y + 5], diag[D_Y + 6], diag[D_Y + 7] = y40, y41, y42
    return lam_next


@njit
def pd_law(x, xref, G, concave, U, diag):
    """PD (concave=False, spec §10) or concave PD (concave=True, spec §11).

    Position: v_des = k_pos‖e‖, f = k_vel (v_des − u), Θ_des = [0, −atan2(e3, ‖e_xy‖), atan2(e2, e1)]
    (yaw command unwrapped to within π of the wrapped yaw). Attitude (geometric, SO(3)):
    e_R = vee(½(R_dᵀR − RᵀR_d)), ω_des = K_ω(Θ_des − Θ_w), τ = −K_p e_R − K_d (ω − ω_des).
    C-PD: the gains are sliders of ‖e‖², 2 v_des, 2 e_R,i and 2 (ω − ω_des)_i, and K_ω = 0.
    """
    phi, theta = x[3], x[4]
    psi_w = matlab_mod(x[5] + math.pi, TWO_PI) - math.pi
    u = x[6]
    e0, e1, e2 = xref[0] - x[0], xref[1] - x[1], xref[2] - x[2]
    ne = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
    k_pos = gain(G, G_KPOS, ne * ne, concave)
    v_des = k_pos * ne
    k_vel = gain(G, G_KVEL, 2.0 * v_des, concave)
    f = k_vel * (v_des - u)
    pitch_des = -math.atan2(e2, math.sqrt(e0 * e0 + e1 * e1))
    yaw_des = math.atan2(e1, e0)
    if yaw_des - psi_w > math.pi:
        yaw_des -= TWO_PI
    elif psi_w - yaw_des > math.pi:
        yaw_des += TWO_PI
    R = rotation_matrix(phi, theta, psi_w)
    Rd = rotation_matrix(0.0, pitch_des, yaw_des)
    A = np.zeros((3, 3))                                       # R_dᵀ R
    for i in range(3):
        for j in range(3):
            for k in range(3):
                A[i, j] += Rd[k, i] * R[k, j]
    # E = ½(A − Aᵀ), e_R = [E32, E13, E21]
    eR0 = 0.5 * (A[2, 1] - A[1, 2])
    eR1 = 0.5 * (A[0, 2] - A[2, 0])
    eR2 = 0.5 * (A[1, 0] - A[0, 1])
    wd0 = G[G_KOMEGA, 1] * (0.0 - phi)
    wd1 = G[G_KOMEGA + 1, 1] * (pitch_des - theta)
    wd2 = G[G_KOMEGA + 2, 1] * (yaw_des - psi_w)
    ew0, ew1, ew2 = x[9] - wd0, x[10] - wd1, x[11] - wd2
    kp0 = gain(G, G_KP, 2.0 * eR0, concave)
    kp1 = gain(G, G_KP + 1, 2.0 * eR1, concave)
    kp2 = gain(G, G_KP + 2, 2.0 * eR2, concave)
    kd0 = gain(G, G_KD, 2.0 * ew0, concave)
    kd1 = gain(G, G_KD + 1, 2.0 * ew1, concave)
    kd2 = gain(G, G_KD + 2, 2.0 * ew2, concave)
    U[0] = f
    U[1] = -kp0 * eR0 - kd0 * ew0
    U[2] = -kp1 * eR1 - kd1 * ew1
    U[3] = -kp2 * eR2 - kd2 * ew2
    for i in range(4):
        diag[D_V + i] = np.nan
    diag[D_K], diag[D_K + 1] = k_pos, k_vel
    diag[D_K + 2], diag[D_K + 3], diag[D_K + 4] = kp0, kp1, kp2
    diag[D_K + 5], diag[D_K + 6], diag[D_K + 7] = kd0, kd1, kd2
    diag[D_Y], diag[D_Y + 1] = ne, v_des - u
    diag[D_Y + 2], diag[D_Y + 3], diag[D_Y + 4] = eR0, eR1, eR2
    diag[D_Y + 5], diag[D_Y + 6], diag[D_Y + 7] = ew0, ew1, ew2


@njit
def thrust_vector(x, xref, G, P, F):
    """The tracking stage (docs/hippocampus.md §1): F_d = k_p (X_ref − X) + k_v (Ẋ_ref − Rν) + F_ff in the
    world frame (NED), with the model feed-forward F_ff = k_ff (M_u Ẍ_ref + (|X_u|u|| ‖Ẋ_ref‖ + |X_u|) Ẋ_ref)
    (|X_u|: the linear surge damping, 0 in the paper's vehicle); writes F."""
    R = rotation_matrix(x[3], x[4], x[5])
    kp, kv, kff = G[G_HPOS, 1], G[G_HVEL, 1], G[G_HFF, 1]
    vr = math.sqrt(xref[3] * xref[3] + xref[4] * xref[4] + xref[5] * xref[5])
    for i in range(3):
        vw = R[i, 0] * x[6] + R[i, 1] * x[7] + R[i, 2] * x[8]          # Ẋ = R ν
        ff = kff * (P[P_M] * xref[6 + i] + (P[P_D] * vr + P[P_DL]) * xref[3 + i])
        F[i] = kp * (xref[i] - x[i]) + kv * (xref[3 + i] - vw) + ff


@njit
def attitude_from_thrust(F, roll, fallback, Rd):
    """R_d = [x_d, y_d, z_d] (NED/FRD) of a thrust vector: x_d = F/‖F‖ (``fallback`` when ‖F‖² < FLT_EPSILON),
    y_d = x_d × z_w/‖·‖ with the world vector z_w = (−sin roll, 0, −cos roll) (the stack's (0, −sin, cos) in
    ENU), z_d = x_d × y_d (docs/hippocampus.md §2). Returns whether F was a valid direction."""
    n2 = F[0] * F[0] + F[1] * F[1] + F[2] * F[2]
    valid = n2 >= FLT_EPSILON
    if valid:
        n = math.sqrt(n2)
        x0, x1, x2 = F[0] / n, F[1] / n, F[2] / n
    else:
        x0, x1, x2 = fallback[0], fallback[1], fallback[2]
    zw0, zw1, zw2 = -math.sin(roll), 0.0, -math.cos(roll)
    y0, y1, y2 = x1 * zw2 - x2 * zw1, x2 * zw0 - x0 * zw2, x0 * zw1 - x1 * zw0
    ny = math.sqrt(y0 * y0 + y1 * y1 + y2 * y2)
    if ny < 1e-9:                     # thrust along z_w: any y_d ⟂ x_d; take the one of the world y axis
        y0, y1, y2 = -x1 * x0, 1.0 - x1 * x1, -x1 * x2              # e_y − (e_y·x_d) x_d
        ny = math.sqrt(y0 * y0 + y1 * y1 + y2 * y2)
    y0, y1, y2 = y0 / ny, y1 / ny, y2 / ny
    Rd[0, 0], Rd[1, 0], Rd[2, 0] = x0, x1, x2
    Rd[0, 1], Rd[1, 1], Rd[2, 1] = y0, y1, y2
    Rd[0, 2], Rd[1, 2], Rd[2, 2] = x1 * y2 - x2 * y1, x2 * y0 - x0 * y2, x0 * y1 - x1 * y0
    return valid


@njit
def so3_error(R, Rd, e):
    """e_R = vee(½(R_dᵀR − RᵀR_d)) (Lee, Leok, McClamroch 2010), written into e (3,)."""
    A = np.zeros((3, 3))                                       # R_dᵀ R
    for i in range(3):
        for j in range(3):
            for k in range(3):
                A[i, j] += Rd[k, i] * R[k, j]
    e[0] = 0.5 * (A[2, 1] - A[1, 2])
    e[1] = 0.5 * (A[0, 2] - A[2, 0])
    e[2] = 0.5 * (A[1, 0] - A[0, 1])


@njit
def hippocampus_law(x, xref, G, P, s, dnew, U, diag):
    """The HippoCampus stack's cascade (docs/hippocampus.md): tracking → thrust vector F_d, body x aimed
    along it with roll 0, thrust f = (R e1)·F_d; geometric attitude control τ_sp = −K_p e_R − K_d ω
    (ω_d = 0); the setpoints in the mixer's units (N of motor thrust), so U = [f, C_d τ_sp,x, h_a τ_sp,y,
    h_a τ_sp,z] and L⁻¹U is the stack's mixer matrix times the setpoints. The last valid x_d is kept in
    the derivative memory (mem[0:3]), the stack's fallback for a vanishing F_d (before any: the body x)."""
    R = rotation_matrix(x[3], x[4], x[5])
    F = np.empty(3)
    thrust_vector(x, xref, G, P, F)
    fb = np.empty(3)
    for i in range(3):
        fb[i] = s.mem[i] if s.has_mem != 0 else R[i, 0]
    Rd = np.empty((3, 3))
    attitude_from_thrust(F, 0.0, fb, Rd)
    for i in range(MEM_SIZE):
        dnew[i] = 0.0
    for i in range(3):
        dnew[i] = Rd[i, 0]
    f = R[0, 0] * F[0] + R[1, 0] * F[1] + R[2, 0] * F[2]
    e = np.empty(3)
    so3_error(R, Rd, e)
    tau = np.empty(3)
    for i in range(3):
        tau[i] = -G[G_HKP + i, 1] * e[i] - G[G_HKD + i, 1] * x[9 + i]
    U[0] = f
    U[1] = P[P_CD] * tau[0]
    U[2] = P[P_HA] * tau[1]
    U[3] = P[P_HA] * tau[2]
    for i in range(4):
        diag[D_V + i] = np.nan
    diag[D_K], diag[D_K + 1] = G[G_HPOS, 1], G[G_HVEL, 1]
    ex, ey, ez = xref[0] - x[0], xref[1] - x[1], xref[2] - x[2]
    diag[D_Y] = math.sqrt(ex * ex + ey * ey + ez * ez)
    diag[D_Y + 1] = math.sqrt(F[0] * F[0] + F[1] * F[1] + F[2] * F[2])
    for i in range(3):
        diag[D_K + 2 + i] = G[G_HKP + i, 1]
        diag[D_K + 5 + i] = G[G_HKD + i, 1]
        diag[D_Y + 2 + i] = e[i]
        diag[D_Y + 5 + i] = x[9 + i]


@njit
def evaluate_law(law_id, t, x, xref, G, P, o, s, dnew, U, diag):
    """Dispatch to the law ``law_id`` (``LAW_*``); see the module docstring for the arguments.

    Returns the governor's λ for the next sample (1 for laws without the governor)."""
    if law_id == LAW_PASSIVE:
        return passive_law(t, x, xref, G, False, P, o, s, dnew, U, diag)
    elif law_id == LAW_CONCAVE_PASSIVE:
        return passive_law(t, x, xref, G, True, P, o, s, dnew, U, diag)
    elif law_id == LAW_CONCAVE_PD:
        pd_law(x, xref, G, True, U, diag)
    elif law_id == LAW_HIPPOCAMPUS or law_id == LAW_HIPPOCAMPUS_TUNED:
        hippocampus_law(x, xref, G, P, s, dnew, U, diag)
    else:
        pd_law(x, xref, G, False, U, diag)
    return 1.0
