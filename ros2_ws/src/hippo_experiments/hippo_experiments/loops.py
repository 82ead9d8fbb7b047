"""Closed-loop kernels of the headless runner (numba; no rclpy).

* ``paper_chunk``: the authors' continuous-time loop (model-spec §2): ode3 (Bogacki–Shampine, no
  FSAL) at a fixed step h, with reference, control law, saturation, plant and disturbance
  re-evaluated in every stage and the Derivative-block memory stored after the outputs of each
  major step.
* ``sampled_chunk``: a sampled-data controller as a ROS node runs it: the law at the sample
  instants k·Ts only, zero-order hold on the motor commands, the plant integrated over each period
  with RK4 substeps (``hippo_sim.integrators``), derivatives as backward differences over Ts, and
  the law's options ``opt`` (the sampled-data design, ``hippo_controller.laws``).

Both work on a range of steps so the Python side can report progress and resume; they log the
tracking error ‖X_ref − X‖ and the saturation flag at every step, and the full state, reference,
commands and diagnostics every ``log_every`` steps. A non-finite state stops the loop and returns
the step index at which it appeared (else −1).
"""
import math

import numpy as np

from hippo_controller.laws import D_SIZE, MEM_SIZE, O_SIZE, evaluate_law
from hippo_controller.reference import infinity_reference
from hippo_sim._jit import njit
from hippo_sim.actuators import motors_from_wrench, saturate, wrench_from_motors
from hippo_sim.integrators import (ODE3_B1, ODE3_B2, ODE3_B3, ODE3_C2, ODE3_C3, plant_derivative,
                                   rk4_plant_step)

LOG_COLUMNS = {"state": 12, "ref": 3, "wrench": 4, "torque": 4, "torque_sat": 4, "diag": D_SIZE}


@njit
def closed_loop_derivative(t, x, law_id, G, P, ref, dist_scale, injection, sat_mode,
                           mem, t_mem, has_mem, xdot, rbuf, U, T, Tsat, dnew, diag, opt):
    """ẋ of the closed loop at (t, x): reference → law → L⁻¹ → saturation → L → plant + d(t).

    Returns whether any motor command exceeded its limit. ``rbuf`` receives the reference.
    """
    infinity_reference(t, ref[0], ref[1], ref[2], ref[3], rbuf)
    evaluate_law(law_id, t, x, rbuf, G, P, mem, t_mem, has_mem, U, dnew, diag, opt)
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
def _all_finite(x):
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return False
    return True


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
                x, mem, mstate, log_every, err, satf, Xl, Rl, Ul, Tl, Tsl, Dl):
    """Major steps k0 ≤ k < k1 of the ode3 closed loop (spec §2); x, mem, mstate are updated in place.

    mstate = [t_mem, has_mem]. At k = n_steps only the outputs are computed and logged.
    """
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
    opt = np.zeros(O_SIZE)                 # the published, continuous-time law
    for k in range(k0, k1):
        t = k * h
        # outputs at the major step t_k (its derivative blocks difference against t_{k-1})
        sat = closed_loop_derivative(t, x, law_id, G, P, ref, dist_scale, injection, sat_mode,
                                     mem, mstate[0], mstate[1] > 0.5, k1v, rbuf, U, T, Tsat, dnew, diag, opt)
        err[k] = _error_norm(x, rbuf)
        satf[k] = sat
        if k % log_every == 0:
            _log(k // log_every, x, rbuf, U, T, Tsat, diag, Xl, Rl, Ul, Tl, Tsl, Dl)
        if k == n_steps:
            break
        # block update: the Derivative blocks store their inputs of the major step
        for i in range(MEM_SIZE):
            mem[i] = dnew[i]
        mstate[0] = t
        mstate[1] = 1.0
        # minor stages (the law is re-evaluated; its derivatives difference against t_k)
        for i in range(n):
            xs[i] = x[i] + ODE3_C2 * h * k1v[i]
        closed_loop_derivative(t + ODE3_C2 * h, xs, law_id, G, P, ref, dist_scale, injection, sat_mode,
                               mem, t, True, k2v, rbuf, U, T, Tsat, scratch, diag, opt)
        for i in range(n):
            xs[i] = x[i] + ODE3_C3 * h * k2v[i]
        closed_loop_derivative(t + ODE3_C3 * h, xs, law_id, G, P, ref, dist_scale, injection, sat_mode,
                               mem, t, True, k3v, rbuf, U, T, Tsat, scratch, diag, opt)
        for i in range(n):
            x[i] += h * (ODE3_B1 * k1v[i] + ODE3_B2 * k2v[i] + ODE3_B3 * k3v[i])
        if not _all_finite(x):
            return k + 1
    return -1


@njit
def sampled_chunk(k0, k1, n_samples, period_ns, n_sub, law_id, G, P, ref, dist_scale, injection, sat_mode,
                  x, mem, mstate, log_every, err, satf, Xl, Rl, Ul, Tl, Tsl, Dl, opt, delay, predict, queue):
    """Samples k0 ≤ k < k1 of the sampled-data loop: law at t_k, ZOH, RK4 plant substeps.

    Time is kept as ROS keeps it, in integer nanoseconds: t_k = (k·period_ns)/1e9 and Ts =
    period_ns/1e9 (``hippo_sim.integrators.sample_time``), so the ROS nodes, whose stamps carry
    k·period_ns, see bit-identical times.

    ``delay`` > 0: the command computed at sample k acts from sample k + delay on (zero torque
    before), through the FIFO ``queue`` (delay × 4, applied torques, oldest first at index
    k mod delay). With ``predict`` the law is evaluated on the state predicted ``delay`` periods ahead
    through the queued commands with the model (no disturbance) and on the reference at t_{k+delay}:
    the command it computes is then the right one for the time it takes effect.
    """
    Ts = period_ns / 1e9
    xp = x.copy()
    tk1 = x.copy()
    tk2 = x.copy()
    tk3 = x.copy()
    tk4 = x.copy()
    tks = x.copy()
    n = x.shape[0]
    k1v = x.copy()
    k2v = x.copy()
    k3v = x.copy()
    k4v = x.copy()
    xs = x.copy()
    rbuf = np.empty(9)
    U = np.empty(4)
    T = np.empty(4)
    Tsat = np.empty(4)
    dnew = np.zeros(MEM_SIZE)
    diag = np.empty(D_SIZE)
    hs = Ts / n_sub
    applied = np.zeros(4)
    for k in range(k0, k1):
        t = (k * period_ns) / 1e9
        if predict and delay > 0:
            for i in range(n):
                xp[i] = x[i]
            hs0 = Ts / n_sub
            for j in range(delay):
                q = queue[(k + j) % delay]
                fq, trq, tpq, tyq = wrench_from_motors(q, P)
                tj = ((k + j) * period_ns) / 1e9
                for s_ in range(n_sub):
                    rk4_plant_step(tj + s_ * hs0, xp, hs0, fq, trq, tpq, tyq, P, 0.0, injection, tk1, tk2, tk3, tk4, tks)
            t_law = ((k + delay) * period_ns) / 1e9
            infinity_reference(t_law, ref[0], ref[1], ref[2], ref[3], rbuf)
            evaluate_law(law_id, t_law, xp, rbuf, G, P, mem, mstate[0], mstate[1] > 0.5, U, dnew, diag, opt)
            mstate[0] = t_law
        else:
            infinity_reference(t, ref[0], ref[1], ref[2], ref[3], rbuf)
            evaluate_law(law_id, t, x, rbuf, G, P, mem, mstate[0], mstate[1] > 0.5, U, dnew, diag, opt)
            mstate[0] = t
        for i in range(MEM_SIZE):
            mem[i] = dnew[i]
        mstate[1] = 1.0
        motors_from_wrench(U[0], U[1], U[2], U[3], P, T)
        satf[k] = saturate(T, P, sat_mode, Tsat)
        infinity_reference(t, ref[0], ref[1], ref[2], ref[3], rbuf)
        err[k] = _error_norm(x, rbuf)
        if delay > 0:
            slot = k % delay                       # holds the command computed at k − delay
            for i in range(4):
                applied[i] = queue[slot, i] if k >= delay else 0.0
                queue[slot, i] = Tsat[i]
        else:
            for i in range(4):
                applied[i] = Tsat[i]
        if k % log_every == 0:
            _log(k // log_every, x, rbuf, U, T, applied, diag, Xl, Rl, Ul, Tl, Tsl, Dl)
        if k == n_samples:
            break
        f, tr, tp, ty = wrench_from_motors(applied, P)
        for j in range(n_sub):
            rk4_plant_step(t + j * hs, x, hs, f, tr, tp, ty, P, dist_scale, injection, k1v, k2v, k3v, k4v, xs)
        if not _all_finite(x):
            return k + 1
    return -1
