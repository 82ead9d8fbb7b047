"""Fixed-step integrators.

* ``ode3`` (Bogacki–Shampine, 3 stages, no FSAL stage) is the solver of the authors' Simulink
  model (model-spec §2). Its closed-loop use, with the control law re-evaluated in every stage, is
  in ``hippo_core.closed_loop``; here are its Butcher coefficients.
* ``rk4`` integrates the plant alone between control samples while a zero-order hold keeps the
  applied input constant (the plant step of ``hippo_core.step``: the sampled loop and the simulator
  node). Between samples the plant is
  smooth (the input is constant, d(t) is analytic, |v|v is C¹), so classical RK4 converges at 4th
  order; its fastest open-loop mode is the roll pendulum (√(W/M_44) ≈ 12.9 rad/s), giving
  (λh)⁵/120 ≈ 3·10⁻¹¹ per 1 ms step.
"""
from ._jit import njit
from .disturbance import add_disturbance
from .model import vehicle_derivative

# ode3 (Bogacki–Shampine) nodes and weights, spec §2
ODE3_C2, ODE3_C3 = 0.5, 0.75
ODE3_B1, ODE3_B2, ODE3_B3 = 2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0

DEFAULT_MAX_SUBSTEP = 1e-3   # s, RK4 plant step bound used between control samples


@njit
def plant_derivative(t, x, f, tr, tp, ty, P, dist_scale, injection, xdot):
    """ẋ of the vehicle under the applied input and scale·d(t) (spec §3 + §5)."""
    vehicle_derivative(x, f, tr, tp, ty, P, xdot)
    if dist_scale != 0.0:
        add_disturbance(t, dist_scale, injection, P, xdot)


@njit
def rk4_plant_step(t, x, h, f, tr, tp, ty, P, dist_scale, injection, k1, k2, k3, k4, xs):
    """One classical RK4 step of the plant, input held constant; x is updated in place."""
    n = x.shape[0]
    plant_derivative(t, x, f, tr, tp, ty, P, dist_scale, injection, k1)
    for i in range(n):
        xs[i] = x[i] + 0.5 * h * k1[i]
    plant_derivative(t + 0.5 * h, xs, f, tr, tp, ty, P, dist_scale, injection, k2)
    for i in range(n):
        xs[i] = x[i] + 0.5 * h * k2[i]
    plant_derivative(t + 0.5 * h, xs, f, tr, tp, ty, P, dist_scale, injection, k3)
    for i in range(n):
        xs[i] = x[i] + h * k3[i]
    plant_derivative(t + h, xs, f, tr, tp, ty, P, dist_scale, injection, k4)
    for i in range(n):
        x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


def period_ns_for(rate_hz: float) -> int:
    """Control period in integer nanoseconds (as ROS time stores it) for a rate in Hz."""
    return int(round(1e9 / rate_hz))


@njit
def sample_time(k, period_ns):
    """t_k = (k·period_ns)/1e9 s: the float seconds of a ROS stamp of k·period_ns nanoseconds."""
    return (k * period_ns) / 1e9


@njit
def substeps_for(period, max_substep):
    """Number of equal RK4 substeps so that each is at most ``max_substep`` (≥ 1)."""
    n = int(period / max_substep)
    if n * max_substep < period * (1.0 - 1e-12):
        n += 1
    return n if n > 0 else 1
