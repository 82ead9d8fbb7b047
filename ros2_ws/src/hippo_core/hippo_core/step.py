"""The one controller step and the one plant step (numba kernels).

Every caller runs the science through these two functions: the controller node (through
``hippo_core.controller.Controller``), the simulator node (through ``hippo_core.plant.Plant``) and
the headless sampled loop (``hippo_core.closed_loop.sampled_chunk``, which calls both directly). So
a lockstep ROS run and a headless run of the same scenario are the same computation, and a
mechanism added here (an estimator, a motor model) reaches every path at once.

``controller_step``: measurement in → estimate / prediction → law → allocation L⁻¹ → saturation →
state update (derivative memory, governor λ, prediction queue) → command out.
``plant_step``: held command in → command latency → actuators (saturation, spec §4; the motors'
first-order lag) → L → RK4 substeps of the plant with the disturbance d(t) (spec §3, §5).
``measure``: the odometry the controller sees, the true state plus seeded white noise and random-walk
biases (counter-based random numbers: a function of (seed, tick, component), so the node and the
headless loop, and a retransmitted tick, draw the same).
Options and states are the records of ``hippo_core.design``.
"""
import math

import numpy as np

from ._jit import njit
from .actuators import SAT_SCALE, curve_command, curve_thrust, motors_from_wrench, saturate, wrench_from_motors
from .integrators import rk4_plant_step
from .currents import CURRENT_STREAM
from .laws import LAW_HIPPOCAMPUS, LAW_HIPPOCAMPUS_TUNED, MEM_SIZE, evaluate_law
from .model import euler_rate_matrix, rotation_matrix
from .params import P_TMAX, P_VC

STEP_EVALUATED = 0   # the law ran for this tick
STEP_REPEATED = 1    # the tick the law ran for last: ``out`` still holds its answer
STEP_STALE = 2       # older than the last tick the law ran for: not evaluated


@njit
def advance_plant(t0, x, period, n_sub, f, tr, tp, ty, P, dist_scale, injection, k1, k2, k3, k4, xs):
    """Advance x (in place) from t0 over ``period`` in n_sub RK4 steps with the input held."""
    h = period / n_sub
    for j in range(n_sub):
        rk4_plant_step(t0 + j * h, x, h, f, tr, tp, ty, P, dist_scale, injection, k1, k2, k3, k4, xs)


@njit
def _mix64(z):
    """splitmix64's finaliser: a bijective 64-bit hash (Steele, Lea, Flood 2014)."""
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@njit
def _uniform(seed, k, j):
    """A uniform number in (0, 1) that depends only on (seed, tick k, stream j)."""
    z = _mix64(np.uint64(seed) * np.uint64(0x9E3779B97F4A7C15) + np.uint64(k))
    z = _mix64(z ^ (np.uint64(j) * np.uint64(0xD1B54A32D192ED03) + np.uint64(1)))
    return ((z >> np.uint64(11)) + np.uint64(1)) * (1.0 / 9007199254740993.0)


@njit
def gaussian(seed, k, j):
    """A standard normal number of (seed, tick k, stream j) (Box–Muller on two counter-based uniforms)."""
    u1 = _uniform(seed, k, 2 * j)
    u2 = _uniform(seed, k, 2 * j + 1)
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


@njit
def current_update(k, period_ns, seed, mean, mu, sigma, vmax, first, vc):
    """The current over tick k into ``vc`` (3,), docs/currents.md: the mean (μ = 0 or σ = 0), else one
    Gauss–Markov step from ``vc``, v̄ + a(vc − v̄) + σ√(1 − a²)·n, a = e^(−μTs) (or, ``first``, a draw
    from the stationary distribution, v̄ + σ·n); then ‖vc‖ ≤ vmax (scaled back)."""
    if mu <= 0.0 or sigma <= 0.0:
        for i in range(3):
            vc[i] = mean[i]
    elif first:
        for i in range(3):
            vc[i] = mean[i] + sigma * gaussian(seed, k, CURRENT_STREAM + i)
    else:
        a = math.exp(-mu * period_ns / 1e9)
        b = sigma * math.sqrt(1.0 - a * a)
        for i in range(3):
            vc[i] = mean[i] + a * (vc[i] - mean[i]) + b * gaussian(seed, k, CURRENT_STREAM + i)
    n = math.sqrt(vc[0] * vc[0] + vc[1] * vc[1] + vc[2] * vc[2])
    if n > vmax:
        for i in range(3):
            vc[i] *= vmax / n


@njit
def measure(t_ns, x, opts, state, z):
    """The measured state z (12,) of the true state x at tick stamp t_ns: x + b + σ·n per component
    (σ of position, attitude, velocity, rate: ``o.noise_sigma``), with the random-walk biases b
    advanced by ``o.bias_walk``·√Ts·n' first. Call once per tick (the biases are state)."""
    o = opts[0]
    s = state[0]
    k = t_ns // o.period_ns
    ts = o.period_ns / 1e9
    noisy = False
    for g in range(4):
        if o.noise_sigma[g] > 0.0 or o.bias_walk[g] > 0.0:
            noisy = True
    for i in range(12):
        z[i] = x[i]
    if not noisy:
        return
    for i in range(12):
        g = i // 3
        if o.bias_walk[g] > 0.0:
            s.bias[i] += o.bias_walk[g] * math.sqrt(ts) * gaussian(o.seed, k, 12 + i)
        z[i] = x[i] + s.bias[i] + o.noise_sigma[g] * gaussian(o.seed, k, i)


@njit
def _all_finite(x):
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return False
    return True


@njit
def motor_response(target, motor, tau_up, tau_down, h, mean):
    """The motors' first-order lag over h with the command ``target`` held: each torque moves exactly
    toward it, T(t+h) = T_c + (T − T_c) e^(−h/τ) (τ_up when |T_c| > |T|, else τ_down; 0: at once);
    ``mean`` receives the mean over h, T_c + (T − T_c)(τ/h)(1 − e^(−h/τ)), ``motor`` the new torques."""
    for i in range(4):
        tau = tau_up if abs(target[i]) > abs(motor[i]) else tau_down
        if tau <= 0.0:
            mean[i] = target[i]
            motor[i] = target[i]
        else:
            e = math.exp(-h / tau)
            mean[i] = target[i] + (motor[i] - target[i]) * (tau / h) * (1.0 - e)
            motor[i] = target[i] + (motor[i] - target[i]) * e


@njit
def rotor_response(target, rotor, tau_up, tau_down, h, C, limit, mean, thrust):
    """The rotors over h with the normalised speed command ``target`` held (docs/hippocampus.md §7): each
    speed follows it with the first-order lag (``motor_response`` on the speed: ``rotor`` the new speeds,
    ``mean`` their mean over h), and ``thrust`` receives the thrust of that mean speed through the curve C
    scaled to ``limit`` (``curve_thrust``: 0 in the dead band, × reverse below 0). The plant's thrusters
    and the controller's model of them (``rotor_tick``, the prediction) take this one step."""
    motor_response(target, rotor, tau_up, tau_down, h, mean)
    for i in range(4):
        thrust[i] = curve_thrust(mean[i], C, limit)


@njit
def rotor_tick(u, rotor, o, limit, acting):
    """The controller's model of the rotors over one tick (``o.rotor_model``, docs/hippocampus.md §7):
    ``rotor_over`` the tick period."""
    rotor_over(u, rotor, o, limit, o.period_ns / 1e9, acting)


@njit
def rotor_over(u, rotor, o, limit, span, acting):
    """The model of the rotors over ``span`` s (the controller's and the sensing estimator's): the
    normalised speed command u held, ``o.rotor_substeps`` steps of ``rotor_response`` (the plant's substeps
    over a tick), ``acting`` the mean of their thrusts, ``rotor`` the speeds at its end."""
    ns = o.rotor_substeps
    h = span / ns
    mean = np.empty(4)
    thrust = np.empty(4)
    for i in range(4):
        acting[i] = 0.0
    for m in range(ns):
        rotor_response(u, rotor, o.model_tau_up, o.model_tau_down, h, o.curve, limit, mean, thrust)
        for i in range(4):
            acting[i] += thrust[i] / ns


@njit
def rotor_lead(u_d, u_now, o, limit):
    """The command of one motor across the dead band (docs/hippocampus.md §7): where its rotor, at the
    speed u_now when the command starts to act, must cross the band to give the thrust of u_d (u_now in
    the band, or u_d of the other sign), the speed command whose rotor reaches at the end of the tick the
    speed of T_end = T_d + (T_now − T_d) e^(−Ts/τ) (the thrust a first-order thrust lag would give):
    u_c = (u_end − u_now e^(−Ts/τ)) / (1 − e^(−Ts/τ)), clipped to [−1, 1]. Elsewhere u_d itself (the
    stack's mixer). Without it the band acts as a relay with the lag for hysteresis: a limit cycle."""
    C = o.curve
    if not (u_now * u_d < 0.0 or curve_thrust(u_now, C, limit) == 0.0):
        return u_d
    T_d = curve_thrust(u_d, C, limit)
    T_now = curve_thrust(u_now, C, limit)
    ts = o.period_ns / 1e9
    tau = o.model_tau_up if abs(u_d) > abs(u_now) else o.model_tau_down
    if tau <= 0.0:
        return u_d
    e = math.exp(-ts / tau)
    u_end = curve_command(T_d + (T_now - T_d) * e, C, limit)
    u = (u_end - u_now * e) / (1.0 - e)
    return 1.0 if u > 1.0 else (-1.0 if u < -1.0 else u)


@njit
def estimate(x, o, s, xl):
    """The estimator's measurement update (robust design, docs/sampled-data-design.md §10); writes xl.

    Position and attitude (steady-state gains ``o.estimator_gain``): x̂ moves toward the measurement by
    L from the prediction made at the last tick. Velocities and rates: with ``o.estimator_model`` the
    model-based filter, ν̂ += L_ν e and d̂ += L_d e with e = ν_meas − ν̂ (``o.velocity_gain``; d̂ the
    disturbance acceleration), else the measurement passes through. Without ``o.estimator_model`` the
    prediction to the next tick is made here, kinematically with the measured rates:
    p̂⁺ = p̂ + Ts·R(Θ)ν, Θ̂⁺ = Θ̂ + Ts·T(Θ)ω; with it ``estimate_predict`` makes it after the command."""
    ts = o.period_ns / 1e9
    model = o.estimator_model != 0
    if not s.has_estimate:
        for i in range(12):
            s.x_hat[i] = x[i]
        for i in range(6):
            s.d_hat[i] = 0.0
        s.has_estimate = 1
    else:
        for g in range(2):
            L = o.estimator_gain[g]
            for i in range(3 * g, 3 * g + 3):
                s.x_hat[i] = s.x_hat[i] + L * (x[i] - s.x_hat[i]) if L > 0.0 else x[i]
        if model:
            for g in range(2):
                L1, L2 = o.velocity_gain[g, 0], o.velocity_gain[g, 1]
                for i in range(6 + 3 * g, 9 + 3 * g):
                    e = x[i] - s.x_hat[i]
                    s.x_hat[i] += L1 * e
                    s.d_hat[i - 6] += L2 * e
    for i in range(6):
        xl[i] = s.x_hat[i]
    if model:
        for i in range(6, 12):
            xl[i] = s.x_hat[i]
        return
    # predict to the next tick with the measured rates (the model's kinematics)
    phi, theta, psi = s.x_hat[3], s.x_hat[4], s.x_hat[5]
    R = rotation_matrix(phi, theta, psi)
    T = euler_rate_matrix(phi, theta)
    for i in range(3):
        s.x_hat[i] += ts * (R[i, 0] * x[6] + R[i, 1] * x[7] + R[i, 2] * x[8])
        s.x_hat[3 + i] += ts * (T[i, 0] * x[9] + T[i, 1] * x[10] + T[i, 2] * x[11])


@njit
def estimate_predict(t, acting, P, o, s):
    """The model-based estimator's time update over one tick from t: x̂ through the model (one RK4 step,
    no disturbance) under the torques that act over the tick (``acting``, through the motors' lag the
    controller assumes, ``o.model_tau_up/down``, whose state is ``s.motor``), plus Ts·d̂ on ν and ω.
    With ``o.rotor_model`` ``acting`` holds the normalised speed commands and ``s.motor`` the rotor
    speeds: the mean thrust of ``rotor_tick``."""
    ts = o.period_ns / 1e9
    mean = np.empty(4)
    if o.rotor_model != 0:
        rotor_tick(acting, s.motor, o, P[P_TMAX], mean)
    else:
        motor_response(acting, s.motor, o.model_tau_up, o.model_tau_down, ts, mean)
    f, tr, tp, ty = wrench_from_motors(mean, P)
    k1 = np.empty(12)
    k2 = np.empty(12)
    k3 = np.empty(12)
    k4 = np.empty(12)
    xs = np.empty(12)
    advance_plant(t, s.x_hat, ts, 1, f, tr, tp, ty, P, 0.0, 0, k1, k2, k3, k4, xs)
    for i in range(6):
        s.x_hat[6 + i] += ts * s.d_hat[i]


@njit
def controller_step(t_ns, x, xref, law_id, G, P, opts, state, queue, out):
    """One tick of the controller at stamp ``t_ns`` (integer ns) on the measured state x (12,).

    * estimate: the measurement itself, or with ``o.estimator_gain`` the kinematic Kalman filter of
      position and attitude (``estimate``);
    * prediction (``o.predict_ticks`` = n > 0): the law runs on the state predicted n ticks ahead
      through the n commands already sent (``queue``, oldest at ``s.head``) with the model P and no
      disturbance, at t = t_ns + n·Ts, on the reference ``xref`` of that time;
    * the law (``hippo_core.laws``), L⁻¹, saturation in the mode the controller assumes (the HippoCampus
      law's mixer scales all four down together in the command itself, docs/hippocampus.md §3); with the
      rotor model (``o.rotor_model``) the other laws' commands lead a rotor across the dead band
      (``rotor_lead``, at the rotor speed predicted for when the command acts);
    * state update: derivative memory and governor λ committed, the saturated command queued.

    Returns STEP_EVALUATED, or STEP_REPEATED for the tick it ran for last (``out`` untouched: it
    still holds that tick's answer; a lockstep retransmission), or STEP_STALE for an older tick
    (not evaluated: its derivatives would difference backwards in time).
    """
    o = opts[0]
    s = state[0]
    r = out[0]
    if s.last_ns >= 0:
        if t_ns == s.last_ns:
            return STEP_REPEATED
        if t_ns < s.last_ns:
            return STEP_STALE
    n = o.predict_ticks
    xl = r.x_law
    for i in range(12):
        xl[i] = x[i]
    if o.estimator_gain[0] > 0.0 or o.estimator_gain[1] > 0.0 or o.estimator_model != 0:
        estimate(x, o, s, xl)
    t_law_ns = t_ns
    motor_at = s.motor.copy()
    if n > 0:
        ts = o.period_ns / 1e9
        k1 = np.empty(12)
        k2 = np.empty(12)
        k3 = np.empty(12)
        k4 = np.empty(12)
        xs = np.empty(12)
        lagged = o.model_tau_up > 0.0 or o.model_tau_down > 0.0
        motor = s.motor.copy()
        mean = np.empty(4)
        thrust = np.empty(4)
        hs = ts / o.predict_substeps
        for j in range(n):
            q = queue[(s.head + j) % n]
            if o.rotor_model != 0:          # the rotors substep by substep, as the plant's thrusters
                t0 = (t_ns + j * o.period_ns) / 1e9
                for m in range(o.predict_substeps):
                    rotor_response(q, motor, o.model_tau_up, o.model_tau_down, hs, o.curve, P[P_TMAX], mean, thrust)
                    f, tr, tp, ty = wrench_from_motors(thrust, P)
                    advance_plant(t0 + m * hs, xl, hs, 1, f, tr, tp, ty, P, 0.0, 0, k1, k2, k3, k4, xs)
                continue
            if lagged:
                motor_response(q, motor, o.model_tau_up, o.model_tau_down, ts, mean)
                f, tr, tp, ty = wrench_from_motors(mean, P)
            else:
                f, tr, tp, ty = wrench_from_motors(q, P)
            advance_plant(((t_ns + j * o.period_ns) / 1e9), xl, ts, o.predict_substeps, f, tr, tp, ty, P, 0.0, 0,
                          k1, k2, k3, k4, xs)
        t_law_ns = t_ns + n * o.period_ns
        for i in range(4):
            motor_at[i] = motor[i]
    t = t_law_ns / 1e9
    dnew = np.empty(MEM_SIZE)
    lam = evaluate_law(law_id, t, xl, xref, G, P, o, s, dnew, r.wrench, r.diag)
    for i in range(MEM_SIZE):
        s.mem[i] = dnew[i]
    s.lam = lam
    s.t_mem = t
    s.has_mem = 1
    s.last_ns = t_ns
    r.t_law = t
    U = r.wrench
    motors_from_wrench(U[0], U[1], U[2], U[3], P, r.torque)
    curved = o.allocation != 0
    lim = P[P_TMAX]
    if curved:                             # the inverse of the curve the controller assumes: thrust → command
        for i in range(4):
            r.torque[i] = lim * curve_command(r.torque[i], o.curve, lim)
    r.saturated = saturate(r.torque, P, o.saturation, r.torque_sat)
    if law_id == LAW_HIPPOCAMPUS or law_id == LAW_HIPPOCAMPUS_TUNED:   # the stack's mixer scales all four down together before it sends
        saturate(r.torque, P, SAT_SCALE, r.torque)
        for i in range(4):
            r.torque_sat[i] = r.torque[i]
    if o.rotor_model != 0 and law_id != LAW_HIPPOCAMPUS and law_id != LAW_HIPPOCAMPUS_TUNED:
        for i in range(4):                 # (the stack's laws keep the stack's mixer)
            u = rotor_lead(r.torque_sat[i] / lim, motor_at[i], o, lim)
            r.torque[i] = lim * u
            r.torque_sat[i] = lim * u
    acting = np.empty(4)                   # the thrusts the controller expects of its saturated commands
    for i in range(4):                     # (with the rotor model: the rotor speeds they ask for)
        if o.rotor_model != 0:
            acting[i] = r.torque_sat[i] / lim
        else:
            acting[i] = curve_thrust(r.torque_sat[i] / lim, o.curve, lim) if curved else r.torque_sat[i]
    if o.estimator_model != 0:                            # the torques that act over this tick:
        if n > 0:                                         # the command sent n ticks ago (the queue's
            estimate_predict(t_ns / 1e9, queue[s.head], P, o, s)   # oldest, about to be replaced)
        else:
            estimate_predict(t_ns / 1e9, acting, P, o, s)
    elif n > 0 and o.rotor_model != 0:    # no estimator: the rotors the prediction starts from, still
        rotor_tick(queue[s.head], s.motor, o, lim, np.empty(4))   # advanced by the command now acting
    if n > 0:
        for i in range(4):
            queue[s.head, i] = acting[i]
        s.head = (s.head + 1) % n
    return STEP_EVALUATED


@njit
def plant_step(t_ns, x, command, P, opts, state, queue, k1, k2, k3, k4, xs):
    """Advance the plant state x (12,) in place over one tick [t_ns, t_ns + Ts) under ``command``.

    The requested motor torques act ``o.delay_ticks`` ticks late (zero torque until the queue has
    filled; ``queue`` holds the waiting commands, oldest at ``s.head``), saturated by the actuators
    (``o.saturation``, spec §4), as the wrench L·T_sat held over the tick, with ``o.dist_scale``·d(t)
    (spec §5), the current ``s.current`` of this tick (``current_update``, written into P's v_c entries:
    the plant's own P) and ``o.n_sub`` RK4 substeps. ``s.applied`` receives the torques that acted.
    Thrusters with a curve (``o.thrusters``): ``_curve_thrusters``.
    k1..k4, xs are (12,) work arrays. Returns False when the state became non-finite.
    """
    o = opts[0]
    s = state[0]
    if o.current_on != 0:                 # the current over this tick: P's v_c entries (docs/currents.md)
        current_update(t_ns // o.period_ns, o.period_ns, o.seed, o.current_mean, o.current_mu, o.current_sigma,
                       o.current_max, s.current_drawn == 0, s.current)
        s.current_drawn = 1
        for i in range(3):
            P[P_VC + i] = s.current[i]
    n = o.delay_ticks
    if n > 0:
        for i in range(4):
            held = queue[s.head, i]
            queue[s.head, i] = command[i]
            s.applied[i] = held
        s.head = (s.head + 1) % n
        saturate(s.applied, P, o.saturation, s.applied)
    else:
        saturate(command, P, o.saturation, s.applied)
    if o.thrusters != 0:
        return _curve_thrusters(t_ns, x, P, o, s, k1, k2, k3, k4, xs)
    if o.motor_tau_up <= 0.0 and o.motor_tau_down <= 0.0:
        f, tr, tp, ty = wrench_from_motors(s.applied, P)
        if o.record_every > 0:
            # an IMU faster than the tick: the state at each m-th of it (the same substeps in chunks)
            h = o.period_ns / 1e9 / o.n_sub
            for c in range(o.n_sub // o.record_every):
                advance_plant(t_ns / 1e9 + c * o.record_every * h, x, o.record_every * h, o.record_every,
                              f, tr, tp, ty, P, o.dist_scale, o.injection, k1, k2, k3, k4, xs)
                for i in range(12):
                    s.sub_x[c, i] = x[i]
                for i in range(4):
                    s.sub_motor[c, i] = s.applied[i]
        else:
            advance_plant(t_ns / 1e9, x, o.period_ns / 1e9, o.n_sub, f, tr, tp, ty, P, o.dist_scale, o.injection,
                          k1, k2, k3, k4, xs)
        for i in range(4):
            s.motor[i] = s.applied[i]
        return _all_finite(x)
    # the motors' first-order lag: over each RK4 substep the torque moves exactly toward the saturated
    # command, T(t+h) = T_c + (T − T_c) e^(−h/τ) (τ_up when |T_c| > |T|, else τ_down), and the plant sees its
    # mean over the substep, T_c + (T − T_c)(τ/h)(1 − e^(−h/τ))
    h = o.period_ns / 1e9 / o.n_sub
    target = np.empty(4)
    mean = np.empty(4)
    acted = np.zeros(4)
    for i in range(4):
        target[i] = s.applied[i]
    for j in range(o.n_sub):
        motor_response(target, s.motor, o.motor_tau_up, o.motor_tau_down, h, mean)
        for i in range(4):
            acted[i] += mean[i] / o.n_sub
        f, tr, tp, ty = wrench_from_motors(mean, P)
        rk4_plant_step(t_ns / 1e9 + j * h, x, h, f, tr, tp, ty, P, o.dist_scale, o.injection, k1, k2, k3, k4, xs)
        if o.record_every > 0 and (j + 1) % o.record_every == 0:
            c = (j + 1) // o.record_every - 1
            for i in range(12):
                s.sub_x[c, i] = x[i]
            for i in range(4):
                s.sub_motor[c, i] = s.motor[i]
    for i in range(4):
        s.applied[i] = acted[i]
    return _all_finite(x)


@njit
def _curve_thrusters(t_ns, x, P, o, s, k1, k2, k3, k4, xs):
    """The plant over one tick with thrusters that have a curve (docs/hippocampus.md §7): the saturated
    command is the normalised rotor speed u = T_c/T̄; the rotor speed follows it with the first-order lag
    over each RK4 substep (``motor_response`` on the speed, ``s.rotor``), and the plant sees the thrust of
    the substep's mean speed, T̄ F(|u| n_max)/F(n_max) (0 in the dead band, × reverse for u < 0)."""
    lim = P[P_TMAX]
    h = o.period_ns / 1e9 / o.n_sub
    target = np.empty(4)
    mean = np.empty(4)
    thrust = np.empty(4)
    acted = np.zeros(4)
    for i in range(4):
        target[i] = s.applied[i] / lim
    for j in range(o.n_sub):
        rotor_response(target, s.rotor, o.motor_tau_up, o.motor_tau_down, h, o.curve, lim, mean, thrust)
        for i in range(4):
            acted[i] += thrust[i] / o.n_sub
        f, tr, tp, ty = wrench_from_motors(thrust, P)
        rk4_plant_step(t_ns / 1e9 + j * h, x, h, f, tr, tp, ty, P, o.dist_scale, o.injection, k1, k2, k3, k4, xs)
        if o.record_every > 0 and (j + 1) % o.record_every == 0:    # an IMU faster than the tick
            c = (j + 1) // o.record_every - 1
            for i in range(12):
                s.sub_x[c, i] = x[i]
            for i in range(4):
                s.sub_motor[c, i] = curve_thrust(s.rotor[i], o.curve, lim)
    for i in range(4):
        s.applied[i] = acted[i]
        s.motor[i] = curve_thrust(s.rotor[i], o.curve, lim)
    return _all_finite(x)


__all__ = ["controller_step", "plant_step", "measure", "rotor_response", "rotor_tick", "rotor_lead", "gaussian", "current_update", "advance_plant", "STEP_EVALUATED", "STEP_REPEATED", "STEP_STALE"]
