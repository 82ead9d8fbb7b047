"""Ocean currents of the plant (docs/currents.md): a world-frame current v_c (NED, m/s), constant or a
seeded first-order Gauss–Markov process per component, held over each tick.

    v_c,k+1 = v̄ + a (v_c,k − v̄) + σ √(1 − a²) n_k,   a = e^(−μ Ts)

the exact discretisation of v̇_c = −μ (v_c − v̄) + w (Fossen's V̇_c + μV_c = w about a mean) with the
stationary σ per component; n_k = ``step.gaussian(seed, k, stream)``, a function of (seed, tick,
component), so the simulator node and the headless loop draw the same; the first tick draws from
the stationary distribution. The speed ‖v_c‖ is bounded by ``current_max`` (scaled back).
The model's terms that change: ``hippo_core.model.vehicle_derivative`` (relative velocity); the
process itself: ``hippo_core.step.current_update`` (beside the counter-based ``gaussian``).
"""
from __future__ import annotations

import math

import numpy as np

CURRENT_STREAM = 60          # gaussian streams 60..62 (measure: 0..23, sensing: 100..)
DEFAULT_CURRENT_MAX = 1.0    # m/s


def current_vector(spec) -> np.ndarray:
    """v̄ (3,) NED of 'SPEED,HEADING_DEG[,ELEVATION_DEG]': speed in m/s, heading the direction the water
    flows toward (0 north, 90 east), elevation above the horizontal (+ up, i.e. −z); '' or None: zero."""
    if spec is None or (isinstance(spec, str) and not spec.strip()):
        return np.zeros(3)
    try:
        vals = [float(v) for v in (spec.split(",") if isinstance(spec, str) else spec)]
    except (TypeError, ValueError):
        vals = []
    if len(vals) not in (2, 3) or not all(math.isfinite(v) for v in vals) or vals[0] < 0:
        raise ValueError(f"current '{spec}': give SPEED,HEADING_DEG[,ELEVATION_DEG] (m/s >= 0, degrees)")
    speed, hd = vals[0], math.radians(vals[1])
    el = math.radians(vals[2]) if len(vals) == 3 else 0.0
    if abs(vals[2] if len(vals) == 3 else 0.0) > 90.0:
        raise ValueError(f"current '{spec}': the elevation is within [-90, 90] degrees")
    return np.array([speed * math.cos(el) * math.cos(hd), speed * math.cos(el) * math.sin(hd), -speed * math.sin(el)])


def current_walk(spec) -> tuple:
    """(μ 1/s, σ m/s) of 'MU,SIGMA' (μ = 1/correlation time, σ the stationary σ per component); '' or None:
    (0, 0), a constant current."""
    if spec is None or (isinstance(spec, str) and not spec.strip()):
        return 0.0, 0.0
    if not isinstance(spec, str) and len(spec) == 2 and float(spec[0]) == 0.0 and float(spec[1]) == 0.0:
        return 0.0, 0.0
    try:
        vals = [float(v) for v in (spec.split(",") if isinstance(spec, str) else spec)]
    except (TypeError, ValueError):
        vals = []
    if len(vals) != 2 or not all(math.isfinite(v) for v in vals) or vals[0] <= 0 or vals[1] < 0:
        raise ValueError(f"current walk '{spec}': give MU,SIGMA (1/s > 0: one over the correlation time; "
                         "m/s >= 0: the stationary sigma of each component)")
    return vals[0], vals[1]
