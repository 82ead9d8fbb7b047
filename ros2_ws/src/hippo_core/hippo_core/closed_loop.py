"""Closed-loop kernels of the headless runner (numba; no rclpy).

* ``paper_chunk``: the authors' continuous-time loop (model-spec §2): ode3 (Bogacki–Shampine, no
  FSAL) at a fixed step h, with reference, control law, saturation, plant and disturbance
  re-evaluated in every stage and the Derivative-block memory stored after the outputs of each
  major step.
* ``sampled_chunk``: a sampled-data controller as the ROS suite runs it: per tick the one
  controller step and the one plant step of ``hippo_core.step``, the very functions the controller
  and simulator nodes call, with the reference of the time the controller evaluates for.

``ref`` is a trajectory description (``hippo_core.trajectories``), evaluated in the loop.

Both work on a range of steps so the Python side can report progress and resume; they log the
tracking error ‖X_ref − X‖ and the saturation flag at every step, and the full state, reference,
commands and diagnostics every ``log_every`` steps. A non-finite state stops the loop and returns
the step index at which it appeared (else −1).
"""
import math

import numpy as np

from ._jit import njit
from .actuators import motors_from_wrench, saturate, wrench_from_motors
from .integrators import ODE3_B1, ODE3_B2, ODE3_B3, ODE3_C2, ODE3_C3, plant_derivative
from .laws import D_SIZE, MEM_SIZE, evaluate_law
from .params import P_VC
from .estimator import I_C, N_X, _wrap, estimator_step
from .sensing import sense
from .step import _all_finite, controller_step, measure, plant_step
from .trajectories import trajectory_reference

LOG_COLUMNS = {"state": 12, "ref": 3, "wrench": 4, "torque": 4, "torque_sat": 4, "diag": D_SIZE}


@njit
def closed_loop_derivative(t, x, law_id, G, P, ref, dist_scale, injection, sat_mode,
                           o, s, xdot, rbuf, U, T, Tsat, dnew, diag):
    """ẋ of the closed loop at (t, x): reference → law → L⁻¹ → saturation → L → plant + d(t).

    Returns whether any motor command exceeded its limit. ``rbuf`` receives the reference.
    """
    trajectory_reference(t, ref, rbuf)
    evaluate_law(law_id, t, x, rbuf, G, P, o, s, dnew, U, diag)
    motors_from_wrench(U[0], U[1], U[2], U[3], P, T)
    sat = saturate(T, P, sat_mode, Tsat)
    f, tr, tp, ty = wrench_from_motors(Tsat, P)
    plant_derivative(t, x, f, tr, tp, ty, P, dist_scale, injection, xdot)
    return sat


@njit
def _error_norm(x, rbuf):
    e0, e1, e2 = rbuf[0] - x[0], rbuf[1] - x[1], rbuf[2] - x[2]
    return math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)


@njit
def _log(j, x, rbuf, U, T, Tsat, diag, Xl, Rl, Ul, Tl, Tsl, Dl):
    for i in range(12):
        Xl[j, i] = x[i]
    for i in range(3):
        Rl[j, i] = rbuf[i]
    for i in range(4):
        Ul[j, i] = U[i]
        Tl[j, i] = T[i]
        Tsl[j, i] = Tsat[i]
    for i in range(D_SIZE):
        Dl[j, i] = diag[i]


@njit
def paper_chunk(k0, k1, n_steps, h, law_id, G, P, ref, dist_scale, injection, sat_mode,
                x, opts, state, log_every, err, satf, Xl, Rl, Ul, Tl, Tsl, Dl):
    """Major steps k0 ≤ k < k1 of the ode3 closed loop (spec §2); x and the controller state are
    updated in place (``opts``/``state``: the records of ``hippo_core.design``, the published law).
    At k = n_steps only the outputs are computed and logged.
    """
    o = opts[0]
    s = state[0]
    n = x.shape[0]
    k1v = x.copy()
    k2v = x.copy()
    k3v = x.copy()
    xs = x.copy()
    rbuf = np.empty(9)
    U = np.empty(4)
    T = np.empty(4)
    Tsat = np.empty(4)
    dnew = np.zeros(MEM_SIZE)
    diag = np.empty(D_SIZE)
    scratch = np.zeros(MEM_SIZE)
    for k in range(k0, k1):
        t = k * h
        # outputs at the major step t_k (its derivative blocks difference against t_{k-1})
        sat = closed_loop_derivative(t, x, law_id, G, P, ref, dist_scale, injection, sat_mode,
                                     o, s, k1v, rbuf, U, T, Tsat, dnew, diag)
        err[k] = _error_norm(x, rbuf)
        satf[k] = sat
        if k % log_every == 0:
            _log(k // log_every, x, rbuf, U, T, Tsat, diag, Xl, Rl, Ul, Tl, Tsl, Dl)
        if k == n_steps:
            break
        # block update: the Derivative blocks store their inputs of the major step
        for i in range(MEM_SIZE):
            s.mem[i] = dnew[i]
        s.t_mem = t
        s.has_mem = 1
        # minor stages (the law is re-evaluated; its derivatives difference against t_k)
        for i in range(n):
            xs[i] = x[i] + ODE3_C2 * h * k1v[i]
        closed_loop_derivative(t + ODE3_C2 * h, xs, law_id, G, P, ref, dist_scale, injection, sat_mode,
                               o, s, k2v, rbuf, U, T, Tsat, scratch, diag)
        for i in range(n):
            xs[i] = x[i] + ODE3_C3 * h * k2v[i]
        closed_loop_derivative(t + ODE3_C3 * h, xs, law_id, G, P, ref, dist_scale, injection, sat_mode,
                               o, s, k3v, rbuf, U, T, Tsat, scratch, diag)
        for i in range(n):
            x[i] += h * (ODE3_B1 * k1v[i] + ODE3_B2 * k2v[i] + ODE3_B3 * k3v[i])
        if not _all_finite(x):
            return k + 1
    return -1


@njit
def _nees(xh, cov, x):
    """(x − x̂)ᵀ P⁻¹ (x − x̂) over the 12 vehicle states (the yaw error wrapped)."""
    e = np.empty(12)
    for i in range(12):
        e[i] = x[i] - xh[i]
    e[5] = _wrap(e[5])
    return float(e @ np.linalg.solve(cov, e))


@njit
def sampled_chunk(k0, k1, n_samples, ref, x, law_id, G, Pc, c_opts, c_state, c_queue, out,
                  Pp, p_opts, p_state, p_queue, s_opts, s_state, sample, e_opts, e_state, e_out, command,
                  log_every, err, satf, Xl, Rl, Ul, Tl, Tsl, Dl, El, nees):
    """Ticks k0 ≤ k < k1 of the sampled-data loop: ``controller_step`` at t_k (with the controller's
    model Pc and the arrays of a ``Controller``), then ``plant_step`` over [t_k, t_{k+1}) (with the
    plant's parameters Pp and the arrays of a ``Plant``), exactly as the controller and simulator
    nodes run them in lockstep. The controller sees the measured state (``measure``: the odometry
    the simulator publishes, noise and biases included); the error and the logs use the true state.

    Time is kept as ROS keeps it, in integer nanoseconds: the tick stamp is k·period_ns and the
    kernels form t = ns/1e9, so the nodes, whose stamps carry k·period_ns, see bit-identical times.
    The reference handed to the controller is the one of the time it evaluates for (t_k, or
    t_{k+n} with an n-tick prediction: the reference node publishes ahead); the logged error uses
    X_ref(t_k). The logged applied torques are those that acted over [t_k, t_{k+1}).

    With a sensing profile (``s_opts`` enabled, docs/sensing.md) the controller sees the estimator's
    output instead: ``sense`` gives the tick's samples of the true state (IMU, pressure, the fixes
    delivered now), ``estimator_step`` fuses them under the command sent last tick (``command``, (4,)),
    and the estimate goes to the controller. ``El`` logs the estimate, ``nees`` its normalised error
    squared (the 12 vehicle states) at every tick. With the estimator's current state the controller's
    model is in the estimated water: v̂_c of the tick in its P (``Controller.step``'s ``current``; the
    laws' ``model_forces``, its filter and prediction; docs/currents.md §3).
    """
    c = c_opts[0]
    period_ns = p_opts[0].period_ns
    ahead_ns = c.predict_ticks * c.period_ns
    r = out[0]
    pst = p_state[0]
    rbuf = np.empty(9)
    xlog = np.empty(12)
    z = np.empty(12)
    k1v = np.empty(12)
    k2v = np.empty(12)
    k3v = np.empty(12)
    k4v = np.empty(12)
    xs = np.empty(12)
    sensed = s_opts[0].enabled != 0
    in_current = sensed and e_state[0].x.shape[0] > N_X
    Pq = Pc.copy()                   # the controller's P: with an estimator's current state, v̂_c in it
    for k in range(k0, k1):
        t_ns = k * period_ns
        trajectory_reference((t_ns + ahead_ns) / 1e9, ref, rbuf)
        if sensed:
            sense(t_ns, x, pst.motor, pst.sub_x, pst.sub_motor, Pp, p_opts[0].dist_scale, p_opts[0].injection,
                  s_opts, s_state, sample)
            estimator_step(t_ns, sample, command, Pc, e_opts, e_state, e_out)
            for i in range(12):
                z[i] = e_out[0].x[i]
            nees[k] = _nees(e_out[0].x, e_out[0].cov, x)
        else:
            measure(t_ns, x, p_opts, p_state, z)
        if in_current:       # the controller's model in the estimated water (docs/currents.md §3)
            for i in range(3):
                Pq[P_VC + i] = e_state[0].x[I_C + i]
        controller_step(t_ns, z, rbuf, law_id, G, Pq, c_opts, c_state, c_queue, out)
        if sensed:
            for i in range(4):
                command[i] = r.torque[i]
            if k % log_every == 0:
                for i in range(12):
                    El[k // log_every, i] = z[i]
        satf[k] = r.saturated
        trajectory_reference(t_ns / 1e9, ref, rbuf)
        err[k] = _error_norm(x, rbuf)
        logged = k % log_every == 0
        if k == n_samples:
            if logged:
                _log(k // log_every, x, rbuf, r.wrench, r.torque, r.torque_sat, r.diag, Xl, Rl, Ul, Tl, Tsl, Dl)
            break
        if logged:
            for i in range(12):
                xlog[i] = x[i]
        ok = plant_step(t_ns, x, r.torque, Pp, p_opts, p_state, p_queue, k1v, k2v, k3v, k4v, xs)
        if logged:
            _log(k // log_every, xlog, rbuf, r.wrench, r.torque, pst.applied, r.diag, Xl, Rl, Ul, Tl, Tsl, Dl)
        if not ok:
            return k + 1
    return -1
