"""The navigation estimator (docs/sensing.md §2): an extended Kalman filter of the vehicle model that
fuses the IMU, the depth and delayed pose fixes, with a buffer of the past for the delays.

State (24): p (3, NED), Θ (3, ZYX Euler), ν (3), ω (3), the disturbance accelerations d_ν, d_ω (6,
random walks: they take the paper's d(t) and the model's error), the gyro and accelerometer
biases b_g, b_a (6, random walks), and with a profile's ``estimator_current_walk`` > 0 the water's
current v̂_c (3, NED, a random walk; 27 states): the model is then the plant's in a current, ν the
velocity over ground and n(x) of ν_r = ν − Rᵀv̂_c (docs/sensing.md §2, "A current state"). Time update over a tick: the model (spec §3) under the motor
torques the commands give through the motors' lag the estimator assumes, one RK4 step for the mean
and F = I + A·Ts + (A·Ts)²/2 for the covariance, A = ∂f/∂x by differences. Measurements (batch
updates in Joseph form): gyro ω + b_g; accelerometer ν̇(x) + d_ν + ω × ν − Rᵀ(0, 0, g) + b_a;
depth z from the pressure; a fix of position and yaw (vision) or the whole pose (mocap).

A fix stamped t_j reaches the estimator d ticks later. Every tick's prior (x⁻, P⁻, the motors'
state) and its measurements are kept in a ring of ``BUFFER`` slots; a fix is stored in the slot of
its stamp and the filter is rerun from that slot to now, so the estimate at every tick is the one a
filter with the fix on time would have had, now that it is known. Fixes from the future, older than
the buffer, or not finite are rejected and counted, the estimate unharmed.

One kernel, ``estimator_step``, serves the estimator node and the headless loop (through
``Estimator``, or its arrays); it is numba because the headless loop calls it inside its compiled
loop (docs/sensing.md §2 says why not filterpy).
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from ._jit import kernel_view, njit
from .actuators import C_SIZE, SATURATION_MODES, curve_thrust, saturate, wrench_from_motors
from .model import vehicle_derivative
from .design import MAX_IMU_PER_TICK, assumed_motor_model, design_for_estimate, motor_lag
from .params import P_TMAX, P_VC
from .sensing import GRAVITY, SensingProfile, imu_timing
from .step import STEP_EVALUATED, STEP_REPEATED, STEP_STALE, motor_response, rotor_over

N_X = 24
BUFFER = 128            # ticks of the past kept (1.28 s at 100 Hz): a fix older than that is rejected
I_D, I_BG, I_BA = 12, 18, 21

N_CURRENT = 3           # the world-frame current state v̂_c (NED, m/s), when the profile asks for it
N_X_CURRENT = N_X + N_CURRENT
I_C = N_X               # v̂_c's index: after the biases, so the 24 states of before keep their places


def _options_dtype(n):
    return np.dtype([
        ("period_ns", "i8"), ("saturation", "i8"), ("delay_ticks", "i8"),
        ("model_tau_up", "f8"), ("model_tau_down", "f8"),
        ("q", "f8", (n,)),                   # process noise variance per tick
        ("sigma0", "f8", (n,)),              # initial σ
        ("x0", "f8", (12,)),                 # initial estimate of the vehicle state
        ("gyro_sigma", "f8"), ("accel_sigma", "f8"), ("depth_sigma", "f8"), ("rho_g", "f8"), ("p_atm", "f8"),
        ("fix_sigma_position", "f8"), ("fix_sigma_angle", "f8"),
        ("imu_per_tick", "i8"),              # m > 1: an IMU faster than the tick (its samples split the time update)
        ("allocation", "u1"), ("curve", "f8", (C_SIZE,)),   # the commands invert this curve: its thrusts act
        # with a curve and a lag: the lag on the rotor speed, the thrust the curve's (the controller's model)
        ("rotor_model", "u1"), ("rotor_substeps", "i8"),
    ])


def _state_dtype(n):
    return np.dtype([
        ("x", "f8", (n,)), ("P", "f8", (n, n)), ("motor", "f8", (4,)), ("last_k", "i8"), ("first_k", "i8"),
        ("buf_x", "f8", (BUFFER, n)), ("buf_P", "f8", (BUFFER, n, n)), ("buf_motor", "f8", (BUFFER, 4)),
        ("buf_cmd", "f8", (BUFFER, 4)),
        ("buf_imu", "u1", (BUFFER,)), ("buf_gyro", "f8", (BUFFER, 3)), ("buf_accel", "f8", (BUFFER, 3)),
        # the IMU samples between a tick and the one before (an IMU faster than the tick), oldest first
        ("buf_sub_n", "i8", (BUFFER,)), ("buf_sub_ok", "u1", (BUFFER, MAX_IMU_PER_TICK - 1)),
        ("buf_sub_gyro", "f8", (BUFFER, MAX_IMU_PER_TICK - 1, 3)),
        ("buf_sub_accel", "f8", (BUFFER, MAX_IMU_PER_TICK - 1, 3)),
        ("buf_depth", "u1", (BUFFER,)), ("buf_z", "f8", (BUFFER,)),
        ("buf_fix", "u1", (BUFFER,)), ("buf_fix_full", "u1", (BUFFER,)), ("buf_pose", "f8", (BUFFER, 6)),
        ("fixes_used", "i8"), ("rejected", "i8"), ("replayed", "i8"),
    ])


# the records of the 24-state filter (no current state) and of the 27-state one (with v̂_c): numba
# compiles the kernel once for each, every loop sized by the state's own length
ESTIMATOR_OPTIONS, ESTIMATOR_STATE = _options_dtype(N_X), _state_dtype(N_X)
ESTIMATOR_OPTIONS_CURRENT, ESTIMATOR_STATE_CURRENT = _options_dtype(N_X_CURRENT), _state_dtype(N_X_CURRENT)
ESTIMATOR_OUTPUT = np.dtype([("x", "f8", (12,)), ("cov", "f8", (12, 12)), ("t_ns", "i8")])

# the process noise (σ_a m/s², σ_ḋ m/s³, σ_α rad/s², σ_ḋω rad/s³), docs/sensing.md §2: "nominal" for a
# model that is the plant up to the paper's d(t) (the best tracking and estimate measured), "robust" for a
# plant known to be off the model (mismatch, a motor lag taken wrong): the disturbance states free to
# follow the accelerometer
ESTIMATOR_PROCESS_PRESETS = {"nominal": (0.01, 0.2, 0.01, 0.1), "robust": (0.01, 20.0, 0.01, 50.0)}
ESTIMATOR_PROCESS = ESTIMATOR_PROCESS_PRESETS["nominal"]


def estimator_process(spec) -> tuple:
    """The process noise of a preset name or of four numbers 'A,J,AW,JW' (each > 0)."""
    if isinstance(spec, str) and spec.strip() in ESTIMATOR_PROCESS_PRESETS:
        return ESTIMATOR_PROCESS_PRESETS[spec.strip()]
    try:
        vals = tuple(float(v) for v in (spec.split(",") if isinstance(spec, str) else spec))
    except (TypeError, ValueError):
        vals = ()
    if len(vals) != 4 or not all(math.isfinite(v) and v > 0 for v in vals):
        raise ValueError(f"estimator process noise '{spec}': give {' or '.join(ESTIMATOR_PROCESS_PRESETS)} or four "
                         "numbers 'σa,σj,σα,σjω' > 0 (m/s², m/s³, rad/s², rad/s³)")
    return vals


def estimator_options(profile: SensingProfile, period: float, saturation: str = "clip", delay_ticks: int = 0,
                      model_motor_lag=(0.0, 0.0), process=ESTIMATOR_PROCESS, x0=None,
                      allocation="linear") -> np.ndarray:
    """The estimator's record for a sensing profile (the sensors' σ it assumes), the tick period (s), the
    actuators' saturation and command latency, the motors' lag it assumes and its process noise
    ``process`` = (σ_a m/s², σ_ḋ m/s³, σ_α rad/s², σ_ḋω rad/s³), the robust design's
    ``estimator_process`` convention: per tick (σ·Ts)² on ν, ω and on d. ``allocation``: the controller's
    (a thruster profile: its commands are rotor speeds, and the model takes the thrusts of that curve, as
    the controller step does; docs/hippocampus.md §7)."""
    if saturation not in SATURATION_MODES:
        raise ValueError(f"unknown saturation mode '{saturation}'; valid: {', '.join(SATURATION_MODES)}")
    if profile.ideal:
        raise ValueError("the estimator needs a sensing profile other than 'ideal' (ideal: the odometry itself)")
    profile.validate(1.0 / period)
    current = profile.estimator_current_walk > 0
    n = N_X_CURRENT if current else N_X
    o = np.zeros(1, dtype=ESTIMATOR_OPTIONS_CURRENT if current else ESTIMATOR_OPTIONS).view(np.recarray)
    r = o[0]
    ts = float(period)
    r["period_ns"] = int(round(ts * 1e9))
    r["saturation"] = SATURATION_MODES[saturation]
    r["delay_ticks"] = int(delay_ticks)
    prof = None
    if allocation not in (None, "", "linear"):
        from .thrusters import load_thrusters

        prof = load_thrusters(allocation)
        if not prof.ideal:
            r["allocation"] = 1
            r["curve"][:] = prof.curve_array()
    # the controller's model of its motors (hippo_core.design.controller_options)
    r["model_tau_up"], r["model_tau_down"], rotor_substeps = assumed_motor_model(model_motor_lag, prof, ts)
    if rotor_substeps:
        r["rotor_model"] = 1
        r["rotor_substeps"] = rotor_substeps
    sa, sj, sw, swj = estimator_process(process)
    q = np.zeros(n)
    q[0:3] = 0.0
    q[3:6] = 0.0
    q[6:9] = (sa * ts) ** 2
    q[9:12] = (sw * ts) ** 2
    q[12:15] = (sj * ts) ** 2
    q[15:18] = (swj * ts) ** 2
    q[18:21] = profile.gyro_bias_walk ** 2 * ts
    q[21:24] = profile.accel_bias_walk ** 2 * ts
    if current:
        q[I_C:I_C + N_CURRENT] = profile.estimator_current_walk ** 2 * ts
    r["q"][:] = q
    s0 = np.zeros(n)
    s0[0:3] = 0.5
    s0[3:5] = 0.1
    s0[5] = 0.2
    s0[6:9] = 0.1
    s0[9:12] = 0.1
    s0[12:15] = 0.2
    s0[15:18] = 0.2
    s0[18:21] = max(profile.gyro_bias_initial, 1e-4)
    s0[21:24] = max(profile.accel_bias_initial, 1e-3)
    if current:
        s0[I_C:I_C + N_CURRENT] = max(profile.estimator_current_initial, 1e-4)
    r["sigma0"][:] = s0
    if x0 is not None:
        r["x0"][:] = np.asarray(x0, dtype=float)
    r["gyro_sigma"], r["accel_sigma"] = profile.gyro_noise, profile.accel_noise
    r["imu_per_tick"] = imu_timing(profile, ts)[1]
    r["rho_g"], r["p_atm"] = profile.rho_g, profile.p_atm
    r["depth_sigma"] = max(profile.pressure_noise / profile.rho_g, 1e-4)
    r["fix_sigma_position"] = max(profile.fix_sigma_position, 1e-5)
    r["fix_sigma_angle"] = max(math.radians(profile.fix_sigma_angle), 1e-5)
    for name in ("gyro_sigma", "accel_sigma"):
        r[name] = max(float(r[name]), 1e-6)
    return o


def estimator_state(n: int = N_X) -> np.ndarray:
    """The estimator's state record for ``n`` states (N_X, or N_X_CURRENT with the current state)."""
    s = np.zeros(1, dtype=ESTIMATOR_STATE_CURRENT if n == N_X_CURRENT else ESTIMATOR_STATE).view(np.recarray)
    s[0]["last_k"] = -1
    return s


def estimator_output() -> np.ndarray:
    return np.zeros(1, dtype=ESTIMATOR_OUTPUT).view(np.recarray)


@njit
def _derivative(x, f, tr, tp, ty, P, out):
    """ẋ of the estimator's state: the model (spec §3) on x[0:12] plus d on ν̇, ω̇; d, b (and v̂_c)
    constant. With the current state (27 states, docs/sensing.md §2 item "A current state") the model
    is the plant's own in a current v̂_c: ``vehicle_derivative`` with v̂_c in P's v_c entries, so n(x)
    takes ν_r = ν − Rᵀv̂_c and ν̇ gains −ω × Rᵀv̂_c, exactly as the plant step has it (ν stays the
    velocity over ground: Ẋ = Rν = Rν_r + v̂_c)."""
    n = x.shape[0]
    if n > N_X:
        Pl = P.copy()
        for i in range(N_CURRENT):
            Pl[P_VC + i] = x[I_C + i]
        vehicle_derivative(x[0:12], f, tr, tp, ty, Pl, out[0:12])
    else:
        vehicle_derivative(x[0:12], f, tr, tp, ty, P, out[0:12])
    for i in range(6):
        out[6 + i] += x[I_D + i]
    for i in range(12, n):
        out[i] = 0.0


@njit
def _accel_model(x, f, tr, tp, ty, P, out):
    """The accelerometer reading the estimator predicts: ν̇ + d_ν + ω × ν − Rᵀ(0, 0, g) + b_a."""
    xd = np.empty(x.shape[0])
    _derivative(x, f, tr, tp, ty, P, xd)
    u, v, w, p, q, r = x[6], x[7], x[8], x[9], x[10], x[11]
    phi, theta = x[3], x[4]
    out[0] = xd[6] + (q * w - r * v) + math.sin(theta) * GRAVITY + x[I_BA]
    out[1] = xd[7] + (r * u - p * w) - math.cos(theta) * math.sin(phi) * GRAVITY + x[I_BA + 1]
    out[2] = xd[8] + (p * v - q * u) - math.cos(theta) * math.cos(phi) * GRAVITY + x[I_BA + 2]


@njit
def _propagate(x, Pc, torque, ts, P, q):
    """x, P over one tick under the mean motor torques ``torque`` (4,): RK4 for x, the linearised F for P."""
    f, tr, tp, ty = wrench_from_motors(torque, P)
    # A = ∂f/∂x at x by forward differences (the vehicle states and v̂_c; d enters ν̇, ω̇ with 1, b not
    # at all)
    n = x.shape[0]
    f0 = np.empty(n)
    _derivative(x, f, tr, tp, ty, P, f0)
    A = np.zeros((n, n))
    xp = x.copy()
    fp = np.empty(n)
    for jj in range(12 + n - N_X):
        j = jj if jj < 12 else I_C + jj - 12
        dx = 1e-6 * max(1.0, abs(x[j]))
        xp[j] = x[j] + dx
        _derivative(xp, f, tr, tp, ty, P, fp)
        for i in range(12):
            A[i, j] = (fp[i] - f0[i]) / dx
        xp[j] = x[j]
    for i in range(6):
        A[6 + i, I_D + i] = 1.0
    # the mean: one RK4 step
    k1 = f0
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    xs = np.empty(n)
    for i in range(n):
        xs[i] = x[i] + 0.5 * ts * k1[i]
    _derivative(xs, f, tr, tp, ty, P, k2)
    for i in range(n):
        xs[i] = x[i] + 0.5 * ts * k2[i]
    _derivative(xs, f, tr, tp, ty, P, k3)
    for i in range(n):
        xs[i] = x[i] + ts * k3[i]
    _derivative(xs, f, tr, tp, ty, P, k4)
    for i in range(n):
        x[i] += ts / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    # the covariance: F = I + A Ts + (A Ts)²/2
    At = A * ts
    F = np.eye(n) + At + 0.5 * (At @ At)
    Pn = F @ Pc @ F.T
    for i in range(n):
        for j in range(n):
            Pc[i, j] = 0.5 * (Pn[i, j] + Pn[j, i])
        Pc[i, i] += q[i]


@njit
def _update(x, Pc, H, y, R):
    """The measurement update with innovation y (m,), H (m, n), R diagonal (m,): Joseph form."""
    m = y.shape[0]
    n = x.shape[0]
    PHt = Pc @ H.T
    S = H @ PHt
    for i in range(m):
        S[i, i] += R[i]
    K = PHt @ np.linalg.inv(S)
    dx = K @ y
    for i in range(n):
        x[i] += dx[i]
    IKH = np.eye(n) - K @ H
    KRK = (K * R) @ K.T
    Pn = IKH @ Pc @ IKH.T + KRK
    for i in range(n):
        for j in range(n):
            Pc[i, j] = 0.5 * (Pn[i, j] + Pn[j, i])


@njit
def _wrap(a):
    return a - 2.0 * math.pi * math.floor((a + math.pi) / (2.0 * math.pi))


@njit
def _imu_update(x, Pc, gyro, accel, motor, P, o):
    """The update with one IMU sample (gyro, accel (3,)) under the motors' state ``motor`` at its instant
    (their torques, or with ``o.rotor_model`` the rotor speeds, whose thrusts ``_thrusts`` gives)."""
    n = x.shape[0]
    H = np.zeros((6, n))
    y = np.empty(6)
    R = np.empty(6)
    for i in range(3):
        H[i, 9 + i] = 1.0
        H[i, I_BG + i] = 1.0
        y[i] = gyro[i] - (x[9 + i] + x[I_BG + i])
        R[i] = o.gyro_sigma ** 2
    f, tr, tp, ty = wrench_from_motors(_thrusts(motor, o, P[P_TMAX]), P)
    h0 = np.empty(3)
    _accel_model(x, f, tr, tp, ty, P, h0)
    xp = x.copy()
    hp = np.empty(3)
    for jj in range(12 + n - N_X):         # the vehicle states and v̂_c (ν̇ of ν_r)
        j = jj if jj < 12 else I_C + jj - 12
        dx = 1e-6 * max(1.0, abs(x[j]))
        xp[j] = x[j] + dx
        _accel_model(xp, f, tr, tp, ty, P, hp)
        for i in range(3):
            H[3 + i, j] = (hp[i] - h0[i]) / dx
        xp[j] = x[j]
    for i in range(3):
        H[3 + i, I_D + i] = 1.0
        H[3 + i, I_BA + i] = 1.0
        y[3 + i] = accel[i] - h0[i]
        R[3 + i] = o.accel_sigma ** 2
    _update(x, Pc, H, y, R)


@njit
def _apply_slot(x, Pc, slot, motor, P, o, s):
    """The measurements stored in ``slot`` applied to x, P (the prior of that tick); ``motor``: the
    motors' state at that instant (for the accelerometer's ν̇; ``_imu_update``)."""
    if s.buf_imu[slot]:
        _imu_update(x, Pc, s.buf_gyro[slot], s.buf_accel[slot], motor, P, o)
    if s.buf_depth[slot]:
        H = np.zeros((1, x.shape[0]))
        H[0, 2] = 1.0
        y = np.array([s.buf_z[slot] - x[2]])
        R = np.array([o.depth_sigma ** 2])
        _update(x, Pc, H, y, R)
    if s.buf_fix[slot]:
        full = s.buf_fix_full[slot] != 0
        m = 6 if full else 4
        H = np.zeros((m, x.shape[0]))
        y = np.empty(m)
        R = np.empty(m)
        for i in range(3):
            H[i, i] = 1.0
            y[i] = s.buf_pose[slot, i] - x[i]
            R[i] = o.fix_sigma_position ** 2
        if full:
            for i in range(3):
                H[3 + i, 3 + i] = 1.0
                y[3 + i] = _wrap(s.buf_pose[slot, 3 + i] - x[3 + i])
                R[3 + i] = o.fix_sigma_angle ** 2
        else:
            H[3, 5] = 1.0
            y[3] = _wrap(s.buf_pose[slot, 5] - x[5])
            R[3] = o.fix_sigma_angle ** 2
        _update(x, Pc, H, y, R)


@njit
def _thrusts(motor, o, limit):
    """The thrusts of the motors' state: the torques themselves, or with ``o.rotor_model`` the curve's
    thrusts of the rotor speeds (normalised)."""
    out = np.empty(4)
    for i in range(4):
        out[i] = motor[i] if o.rotor_model == 0 else curve_thrust(motor[i], o.curve, limit)
    return out


@njit
def _motors_over(target, motor, o, h, limit, mean):
    """The motors over h with ``target`` held: ``motor_response`` (the lag on the torque), or with
    ``o.rotor_model`` the controller step's model of the rotors (``rotor_over``: the lag on the normalised
    speed ``target``, the thrust the curve's; docs/hippocampus.md §7). ``mean``: the mean thrust over h."""
    if o.rotor_model == 0:
        motor_response(target, motor, o.model_tau_up, o.model_tau_down, h, mean)
    else:
        rotor_over(target, motor, o, limit, h, mean)


@njit
def _advance(k, P, o, s):
    """From the prior of tick k − 1 with its measurements (in s.x, s.P, s.motor) to the prior of tick k:
    the motors' lag over the tick under the command acting, the time update; stores the prior in slot k
    (its samples stay)."""
    ts = o.period_ns / 1e9
    acting = np.empty(4)
    j = k - 1 - o.delay_ticks
    if j < s.first_k:
        for i in range(4):
            acting[i] = 0.0
    else:
        saturate(s.buf_cmd[j % BUFFER], P, o.saturation, acting)
        if o.rotor_model != 0:             # commands of a curve allocation: the rotor speeds they ask for
            for i in range(4):
                acting[i] = acting[i] / P[P_TMAX]
        elif o.allocation != 0:            # (without a lag: the thrusts they ask for)
            for i in range(4):
                acting[i] = curve_thrust(acting[i] / P[P_TMAX], o.curve, P[P_TMAX])
    mean = np.empty(4)
    slot = k % BUFFER
    n = s.buf_sub_n[slot]
    if n == 0:
        _motors_over(acting, s.motor, o, ts, P[P_TMAX], mean)
        _propagate(s.x, s.P, mean, ts, P, o.q)
    else:
        # an IMU faster than the tick: the time update in n + 1 pieces, each sub-tick sample at its instant
        h = ts / (n + 1)
        qh = o.q / (n + 1)
        for j in range(n + 1):
            _motors_over(acting, s.motor, o, h, P[P_TMAX], mean)
            _propagate(s.x, s.P, mean, h, P, qh)
            if j < n and s.buf_sub_ok[slot, j]:
                _imu_update(s.x, s.P, s.buf_sub_gyro[slot, j], s.buf_sub_accel[slot, j], s.motor, P, o)
    for i in range(s.x.shape[0]):
        s.buf_x[slot, i] = s.x[i]
    s.buf_P[slot] = s.P
    for i in range(4):
        s.buf_motor[slot, i] = s.motor[i]


@njit
def _clear_slot(slot, s):
    s.buf_imu[slot] = 0
    s.buf_sub_n[slot] = 0
    s.buf_depth[slot] = 0
    s.buf_fix[slot] = 0


@njit
def _store_sub_samples(slot, sample, o, s):
    """The tick's sub-tick IMU samples (an IMU faster than the tick) into ``slot``; a non-finite one is
    rejected (counted) and its instant gets no update."""
    r = sample[0]
    n = min(r.n_sub, o.imu_per_tick - 1)
    s.buf_sub_n[slot] = n
    for j in range(n):
        ok = True
        for i in range(3):
            if not (math.isfinite(r.sub_gyro[j, i]) and math.isfinite(r.sub_accel[j, i])):
                ok = False
        s.buf_sub_ok[slot, j] = 1 if ok else 0
        if ok:
            for i in range(3):
                s.buf_sub_gyro[slot, j, i] = r.sub_gyro[j, i]
                s.buf_sub_accel[slot, j, i] = r.sub_accel[j, i]
        else:
            s.rejected += 1


@njit
def _store_tick_samples(slot, sample, o, s):
    r = sample[0]
    if r.imu:
        ok = True
        for i in range(3):
            if not (math.isfinite(r.gyro[i]) and math.isfinite(r.accel[i])):
                ok = False
        if ok:
            s.buf_imu[slot] = 1
            for i in range(3):
                s.buf_gyro[slot, i] = r.gyro[i]
                s.buf_accel[slot, i] = r.accel[i]
        else:
            s.rejected += 1
    if r.has_pressure:
        if math.isfinite(r.pressure):
            s.buf_depth[slot] = 1
            s.buf_z[slot] = (r.pressure - o.p_atm) / o.rho_g
        else:
            s.rejected += 1


@njit
def _take_fix(k, sample, P, o, s):
    """The fix of ``sample`` (if any), delivered at tick k: stored in the slot of its stamp and the filter
    rerun from there to k; rejected (counted) when not finite, from the future or older than the buffer."""
    r = sample[0]
    if r.fix == 0:
        return
    t_ns = k * o.period_ns
    j = r.fix_stamp_ns // o.period_ns
    ok = True
    for i in range(3):
        if not (math.isfinite(r.fix_position[i]) and math.isfinite(r.fix_attitude[i])):
            ok = False
    if not ok or j > k or r.fix_stamp_ns > t_ns or k - j >= BUFFER - 1 or j < s.first_k:
        s.rejected += 1
        return
    js = j % BUFFER
    s.buf_fix[js] = 1
    s.buf_fix_full[js] = r.fix_full
    for i in range(3):
        s.buf_pose[js, i] = r.fix_position[i]
        s.buf_pose[js, 3 + i] = r.fix_attitude[i]
    s.fixes_used += 1
    # rerun from the fix's tick: its prior, all its measurements, then tick by tick to now
    for i in range(s.x.shape[0]):
        s.x[i] = s.buf_x[js, i]
    s.P[:, :] = s.buf_P[js]
    for i in range(4):
        s.motor[i] = s.buf_motor[js, i]
    _apply_slot(s.x, s.P, js, s.motor, P, o, s)
    for kk in range(j + 1, k + 1):
        _advance(kk, P, o, s)
        _apply_slot(s.x, s.P, kk % BUFFER, s.motor, P, o, s)
    s.replayed += k - j


@njit
def _write_output(t_ns, s, out):
    w = out[0]
    for i in range(12):
        w.x[i] = s.x[i]
        for j in range(12):
            w.cov[i, j] = s.P[i, j]
    w.t_ns = t_ns


@njit
def estimator_step(t_ns, sample, command, P, opts, state, out):
    """One tick of the estimator at stamp t_ns: ``sample`` (a SENSOR_SAMPLE record of the tick: IMU,
    pressure, a fix delivered now with the stamp it was taken at), ``command`` (4,): the motor torque
    command published since the last tick (it acts over the tick that ended now). Writes the estimate
    of the tick into ``out``. Returns STEP_EVALUATED, STEP_REPEATED (the tick done last: ``out`` holds
    its answer) or STEP_STALE (older: not evaluated)."""
    o = opts[0]
    s = state[0]
    k = t_ns // o.period_ns
    if s.last_k >= 0 and k == s.last_k:
        # the tick done last: its answer again, or a further fix delivered at it (taken at its own stamp;
        # the same fix twice is stored once, so a retransmission changes nothing)
        if sample[0].fix == 0:
            return STEP_REPEATED
        _take_fix(k, sample, P, o, s)
        _write_output(t_ns, s, out)
        return STEP_EVALUATED
    if s.last_k < 0:
        s.first_k = k
        for i in range(s.x.shape[0]):
            s.x[i] = o.x0[i] if i < 12 else 0.0
            for j in range(s.x.shape[0]):
                s.P[i, j] = 0.0
            s.P[i, i] = o.sigma0[i] ** 2
        for i in range(4):
            s.motor[i] = 0.0
        slot = k % BUFFER
        for i in range(s.x.shape[0]):
            s.buf_x[slot, i] = s.x[i]
        s.buf_P[slot] = s.P
        for i in range(4):
            s.buf_motor[slot, i] = 0.0
        _clear_slot(slot, s)
    else:
        if k < s.last_k:
            return STEP_STALE
        for i in range(4):
            s.buf_cmd[s.last_k % BUFFER, i] = command[i]
        # s.x, s.P hold the posterior of last_k; ticks without samples in between are propagated with the
        # last command held
        for kk in range(s.last_k + 1, k + 1):
            if kk > s.last_k + 1:
                for i in range(4):
                    s.buf_cmd[(kk - 1) % BUFFER, i] = command[i]
            _clear_slot(kk % BUFFER, s)
            if kk == k and o.imu_per_tick > 1:
                _store_sub_samples(kk % BUFFER, sample, o, s)
            _advance(kk, P, o, s)
    slot = k % BUFFER
    _store_tick_samples(slot, sample, o, s)
    _apply_slot(s.x, s.P, slot, s.motor, P, o, s)
    s.last_k = k
    _take_fix(k, sample, P, o, s)
    _write_output(t_ns, s, out)
    return STEP_EVALUATED


class Estimator:
    """The estimator with its state: ``step(t_ns, sample, command)`` once per tick (``estimator_step``)."""

    def __init__(self, profile: SensingProfile, period: float, vehicle=None, saturation: str = "clip",
                 delay_ticks: int = 0, model_motor_lag=(0.0, 0.0), process=ESTIMATOR_PROCESS, x0=None,
                 allocation="linear"):
        from .params import load_vehicle

        self.profile = profile
        self.vehicle = vehicle or load_vehicle()
        self._P = self.vehicle.packed()
        self._opts = estimator_options(profile, period, saturation, delay_ticks, model_motor_lag, process, x0,
                                       allocation)
        self.n_states = int(self._opts[0]["q"].shape[0])
        self._state = estimator_state(self.n_states)
        self._out = estimator_output()
        self._kopts, self._kstate, self._kout = kernel_view(self._opts), kernel_view(self._state), kernel_view(self._out)
        self._period_ns = int(self._opts[0]["period_ns"])

    @property
    def period_ns(self) -> int:
        return self._period_ns

    def kernel_args(self):
        """(P, options, state, out): what ``estimator_step`` takes after (t_ns, sample, command)."""
        return self._P, self._kopts, self._kstate, self._kout

    def step(self, t_ns: int, sample, command) -> int:
        """One tick; ``sample``: a SENSOR_SAMPLE record (``hippo_core.sensing.sensor_sample``),
        ``command`` (4,): the torques commanded since the last tick. Returns the step status."""
        cmd = np.ascontiguousarray(command, dtype=float)
        if cmd.shape != (4,):
            raise ValueError(f"a motor command has 4 torques, got shape {cmd.shape}")
        return int(estimator_step(int(t_ns), kernel_view(sample), cmd, *self.kernel_args()))

    @property
    def x(self) -> np.ndarray:
        """The estimate of the vehicle state (12,) at the last tick."""
        return self._out[0]["x"].copy()

    @property
    def covariance(self) -> np.ndarray:
        """Its covariance (12, 12)."""
        return self._out[0]["cov"].copy()

    @property
    def full_state(self) -> np.ndarray:
        """x̂ (24,) or (27,): the vehicle state, the disturbance accelerations d_ν, d_ω, the biases b_g,
        b_a (and the current v̂_c, with the profile's current state)."""
        return self._state[0]["x"].copy()

    @property
    def current(self) -> np.ndarray:
        """The estimated current v̂_c (3,) NED m/s; zeros without the current state."""
        if self.n_states == N_X:
            return np.zeros(3)
        return self._state[0]["x"][I_C:I_C + N_CURRENT].copy()

    @property
    def current_sigma(self) -> np.ndarray:
        """σ of v̂_c (3,) m/s (zeros without the current state)."""
        if self.n_states == N_X:
            return np.zeros(3)
        return np.sqrt(np.diag(self._state[0]["P"])[I_C:I_C + N_CURRENT])

    @property
    def counts(self) -> dict:
        s = self._state[0]
        return {"fixes_used": int(s["fixes_used"]), "rejected": int(s["rejected"]), "replayed": int(s["replayed"])}

    def restart(self) -> None:
        """Forget everything (a clock that jumped back): the next tick starts from the initial estimate."""
        self._state[0] = estimator_state(self.n_states)[0]




def estimate_quality(profile: SensingProfile, period: float, vehicle=None, duration: float = 20.0,
                     seed: int = 0, process=ESTIMATOR_PROCESS) -> tuple:
    """The σ of the estimate a profile gives (position m, attitude rad, velocity m/s, rate rad/s): the
    filter's own covariance, √(mean of its diagonal) per group, over ``duration`` s of the vehicle at rest
    (sensed by ``hippo_core.sensing.sense``), its first quarter left out, for the filter with the process
    noise ``process`` (``estimator_process``) it is run with. The robust design takes these instead of an
    assumed noise profile (docs/sensing.md §3). Computed once per (profile, period, vehicle, duration,
    seed, process) in a process (the controller node validates every parameter change with it)."""
    from .params import load_vehicle

    vehicle = vehicle or load_vehicle()
    process = estimator_process(process)
    key = (profile, float(period), vehicle.packed().tobytes(), float(duration), int(seed), process)
    if key not in _QUALITY:
        _QUALITY[key] = _estimate_quality(profile, period, vehicle, duration, seed, process)
    return _QUALITY[key]


_QUALITY = {}


def design_for_sensing(design, profile: SensingProfile, period: float, vehicle=None, process=ESTIMATOR_PROCESS,
                       reference=None, allocation="linear"):
    """The controller's design for the output of this estimator (docs/sensing.md §3): ``design_for_estimate``
    with the σ of the filter as it runs (``estimate_quality`` for its process noise), a plant declared
    off the model when that process noise is not the nominal one, and the guidance cap the reference's
    speed allows over that σ (``reference``: the ``hippo_core.trajectories.Trajectory`` flown, through
    ``reference_speed``; None: no such cap). With a curve ``allocation`` and no motor lag of the design's
    own, the lag assumed is the thrusters' (as the controller's rotor model and the estimator assume it,
    docs/hippocampus.md §7), so the cap Q1 ≤ 1/(2τ) follows it. The headless runner and the controller
    node both take their design from here, each with the trajectory it builds from the same description."""
    from .trajectories import reference_speed

    if allocation not in (None, "", "linear") and design.enabled:
        from .thrusters import load_thrusters

        lag = assumed_motor_model(design.model_motor_lag, load_thrusters(allocation))[:2]
        if lag != motor_lag(design.model_motor_lag):
            design = dataclasses.replace(design, model_motor_lag=lag)
    process = estimator_process(process)
    return design_for_estimate(design, estimate_quality(profile, period, vehicle, process=process),
                               off_model=process != ESTIMATOR_PROCESS_PRESETS["nominal"],
                               speed=None if reference is None else reference_speed(reference))


def _estimate_quality(profile, period, vehicle, duration, seed, process):
    from .sensing import sense, sensor_options, sensor_sample, sensor_state

    est = Estimator(profile, period, vehicle=vehicle, process=process)
    P = vehicle.packed()
    so, ss, sample = (kernel_view(a) for a in (sensor_options(profile, period, seed), sensor_state(), sensor_sample()))
    x, motor, cmd = np.zeros(12), np.zeros(4), np.zeros(4)
    sub_x, sub_motor = np.zeros((MAX_IMU_PER_TICK, 12)), np.zeros((MAX_IMU_PER_TICK, 4))     # at rest
    n = int(round(duration / period))
    acc = np.zeros(12)
    count = 0
    for k in range(n):
        t_ns = k * est.period_ns
        sense(t_ns, x, motor, sub_x, sub_motor, P, 0.0, 0, so, ss, sample)
        estimator_step(t_ns, sample, cmd, *est.kernel_args())
        if k >= n // 4:
            acc += np.diag(est._out[0]["cov"])
            count += 1
    var = acc / max(count, 1)
    return tuple(float(np.sqrt(var[3 * g:3 * g + 3].mean())) for g in range(4))


__all__ = ["Estimator", "estimate_quality", "design_for_sensing", "estimator_step", "estimator_options", "estimator_state", "estimator_output", "N_X", "N_X_CURRENT", "I_C", "BUFFER", "ESTIMATOR_PROCESS", "ESTIMATOR_PROCESS_PRESETS", "estimator_process",
           "ESTIMATOR_OPTIONS", "ESTIMATOR_STATE", "ESTIMATOR_OUTPUT",
           "ESTIMATOR_OPTIONS_CURRENT", "ESTIMATOR_STATE_CURRENT"]
