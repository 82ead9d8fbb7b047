"""Disturbance of the paper's simulation, model-spec §5 (paper §V).

    d(t) = [0.2 sin(0.1t+1), 0.1 sin(0.15t+0.9), 0.1 sin(0.1t+0.5),
            0.1 sin(0.05t+1), 0.1 sin(0.1t+2), 0.1 sin(0.15t+3)]   (entries 7..12 of the 12-vector)

Injection ``acceleration`` (the authors' model): d is added to v̇ (m/s², rad/s²), i.e. τ_d = M d.
Injection ``force`` (the paper's text): d is a generalised force τ_d in M v̇ = … + τ_d (N, N m).
"""
import math

from ._jit import njit
from .params import P_M

INJECT_ACCELERATION = 0
INJECT_FORCE = 1
INJECTIONS = {"acceleration": INJECT_ACCELERATION, "force": INJECT_FORCE}

AMPLITUDE = (0.2, 0.1, 0.1, 0.1, 0.1, 0.1)
FREQUENCY = (0.1, 0.15, 0.1, 0.05, 0.1, 0.15)   # rad/s
PHASE = (1.0, 0.9, 0.5, 1.0, 2.0, 3.0)          # rad


@njit
def disturbance_signal(t, i):
    """Entry i (0..5, acting on u, v, w, p, q, r) of d(t)."""
    return AMPLITUDE[i] * math.sin(FREQUENCY[i] * t + PHASE[i])


@njit
def add_disturbance(t, scale, injection, P, xdot):
    """Add scale·d(t) to the velocity derivatives in ``xdot`` (as acceleration, or as force / M)."""
    for i in range(6):
        d = scale * disturbance_signal(t, i)
        if injection == INJECT_FORCE:
            d = d / P[P_M + i]
        xdot[6 + i] += d
