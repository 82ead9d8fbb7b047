"""Infinity-shaped reference, model-spec §6 (paper §V, with the sin the paper's y entry lost).

    X_ref(t) = [a_x sin(4π t/P), a_y sin(2π t/P), ż t],   paper: a_x = 4 m, a_y = 8 m, ż = 0.1 m/s, P = 60 s
(4π/60 = π/15, 2π/60 = π/30). Velocity and acceleration are analytic; the authors' laws use X_ref
only, the reference node publishes all three.
"""
import functools
import math
from dataclasses import dataclass

import numpy as np

from hippo_core._jit import njit

PAPER_AX, PAPER_AY, PAPER_Z_RATE, PAPER_PERIOD = 4.0, 8.0, 0.1, 60.0


@njit
def infinity_reference(t, ax, ay, z_rate, period, out):
    """Write [X_ref(3), Ẋ_ref(3), Ẍ_ref(3)] at time t into ``out`` (9,)."""
    wy = 2.0 * math.pi / period
    wx = 2.0 * wy
    sx, cx = math.sin(wx * t), math.cos(wx * t)
    sy, cy = math.sin(wy * t), math.cos(wy * t)
    out[0] = ax * sx
    out[1] = ay * sy
    out[2] = z_rate * t
    out[3] = ax * wx * cx
    out[4] = ay * wy * cy
    out[5] = z_rate
    out[6] = -ax * wx * wx * sx
    out[7] = -ay * wy * wy * sy
    out[8] = 0.0


@dataclass(frozen=True)
class InfinityReference:
    """Parameters of the infinity reference; ``sample(t)`` returns (position, velocity, acceleration)."""

    ax: float = PAPER_AX
    ay: float = PAPER_AY
    z_rate: float = PAPER_Z_RATE
    period: float = PAPER_PERIOD

    def __post_init__(self):
        for name in ("ax", "ay", "z_rate", "period"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise ValueError(f"reference parameter '{name}' must be a finite number, got {v!r}")
        if self.period <= 0:
            raise ValueError(f"reference parameter 'period' must be positive (s), got {self.period!r}")

    def as_array(self) -> np.ndarray:
        return np.array([self.ax, self.ay, self.z_rate, self.period], dtype=float)

    def sample(self, t: float):
        out = np.empty(9)
        infinity_reference(float(t), self.ax, self.ay, self.z_rate, self.period, out)
        return out[0:3], out[3:6], out[6:9]

    def peak_speed(self, n: int = 20001) -> float:
        """Largest ‖Ẋ_ref‖ over one period (m/s), on ``n`` samples (kept per process: a campaign asks
        it of every job, mostly for the same few references)."""
        return _peak_speed(float(self.ax), float(self.ay), float(self.z_rate), float(self.period), int(n))


@functools.lru_cache(maxsize=256)
def _peak_speed(ax: float, ay: float, z_rate: float, period: float, n: int) -> float:
    ts = np.linspace(0.0, period, n)
    wy = 2 * math.pi / period
    vx = ax * 2 * wy * np.cos(2 * wy * ts)
    vy = ay * wy * np.cos(wy * ts)
    return float(np.max(np.sqrt(vx ** 2 + vy ** 2 + z_rate ** 2)))
