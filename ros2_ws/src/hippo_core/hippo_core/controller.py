"""``Controller``: the one controller step (``hippo_core.step.controller_step``) with its state.

The controller node calls ``step`` on every tick; the headless sampled loop hands the same arrays
(``kernel_args``) to the compiled loop, which calls the same step; the tests call either. The
output is the four motor torque commands T = L⁻¹U (before saturation; the plant's actuators clip
them, spec §4) with the law's diagnostics.
"""
from __future__ import annotations

from dataclasses import dataclass

import math

import numpy as np

from ._jit import kernel_view
from .design import SampledDesign, controller_options, controller_state, step_output
from .gains import resolve_gain_table
from .integrators import DEFAULT_MAX_SUBSTEP
from .laws import D_K, D_V, D_Y, LAW_IDS
from .params import P_VC, VehicleParams, load_vehicle
from .step import STEP_EVALUATED, STEP_REPEATED, STEP_STALE, controller_step


@dataclass
class ControlOutput:
    """Result of one controller step."""

    torque: np.ndarray        # (4,) motor torque commands L⁻¹U, before saturation
    wrench: np.ndarray        # (4,) requested [f, τ_roll, τ_pitch, τ_yaw]
    saturated: bool           # any |torque_i| > motor limit
    torque_sat: np.ndarray    # (4,) the commands after saturation (what the actuators apply)
    storage: np.ndarray       # (4,) V1..V4 (NaN for PD laws)
    gains: np.ndarray         # (8,) gains in use (see hippo_core.laws)
    outputs: np.ndarray       # (8,) ŷ1, ŷ2, ŷ3(3), ŷ4(3) or the PD errors
    repeated: bool = False    # the answer of the tick the law ran for last (a retransmission)


class StaleTick(ValueError):
    """A tick older than the last one the law ran for: not evaluated (its derivatives would go back in time)."""


class Controller:
    """A control law with its state (derivative memory, governor λ, prediction queue, last tick).

    ``step(t_ns, x, x_ref)`` evaluates the law for the tick stamped t_ns (integer ns, as ROS stamps
    carry it) and stores its derivative samples, so the next tick differences against this one:
    called once per period Ts it gives backward differences over Ts. A repeat of the last tick gets
    the same answer again; an older tick raises :class:`StaleTick`.
    """

    def __init__(self, law: str = "passive", gains=None, vehicle: VehicleParams | None = None,
                 sample_period: float = 0.0, design: SampledDesign = SampledDesign(), predict_ticks: int = 0,
                 max_substep: float = DEFAULT_MAX_SUBSTEP, saturation: str = "clip", allocation="linear"):
        """``sample_period`` > 0 with ``design.enabled`` selects the sampled-data design of the passive laws
        for that period (docs/sampled-data-design.md); 0 or ``PUBLISHED``: the law as published.
        ``predict_ticks``: evaluate the law on the state predicted that many periods ahead through the
        commands already queued (for a command that takes effect that many periods late); ``step`` then
        wants the reference at t + predict_ticks·Ts. ``saturation``: the actuator saturation the controller
        assumes (its saturated commands feed the prediction and the governor's flag). ``allocation``:
        "linear" (the commands are the thrusts L⁻¹U) or a thruster profile whose curve the commands invert
        (``hippo_core.thrusters``; the stack's mixer, docs/hippocampus.md §7)."""
        self._vehicle = vehicle or load_vehicle()
        self._P = self._vehicle.packed()
        self._in_current = False         # the water's current in P's v_c entries (``step``'s ``current``)
        self._max_substep = float(max_substep)
        self._saturation = saturation
        self._allocation = allocation
        self._out = step_output()
        # views of the output record's fields, bound once (a record field look-up per tick costs µs)
        out = self._out
        self._views = tuple(out[f][0] for f in ("torque", "wrench", "torque_sat", "diag"))
        self._saturated = out["saturated"]
        self._state = controller_state()
        self._kstate, self._kout = kernel_view(self._state), kernel_view(self._out)
        self._last_ns = self._state["last_ns"].view(np.ndarray)      # a view of the field (no record look-up)
        self.configure(sample_period, design, predict_ticks)
        self.set_law(law, gains)

    # ---- configuration -----------------------------------------------------------------------
    def configure(self, sample_period: float, design: SampledDesign = SampledDesign(), predict_ticks: int = 0) -> None:
        """Set the tick period, the sampled-data design and the latency compensation (one builder:
        ``hippo_core.design.controller_options``). The prediction queue restarts empty."""
        self._opts = controller_options(sample_period, design, predict_ticks, self._max_substep, self._saturation,
                                        self._allocation)
        self._kopts = kernel_view(self._opts)
        self._design, self._sample_period = design, float(sample_period)
        self._queue = np.zeros((max(1, int(predict_ticks)), 4))
        self._state[0]["head"] = 0
        o = self._opts[0]
        self._period_ns, self._predict_ticks, self._sampled = int(o["period_ns"]), int(o["predict_ticks"]), bool(o["ts"] > 0)

    @property
    def options(self) -> np.ndarray:
        return self._opts

    @property
    def design(self) -> SampledDesign:
        return self._design

    @property
    def sampled_design(self) -> bool:
        return self._sampled

    @property
    def predict_ticks(self) -> int:
        return self._predict_ticks

    @property
    def period_ns(self) -> int:
        return self._period_ns

    @property
    def law(self) -> str:
        return self._law

    @property
    def law_id(self) -> int:
        return self._law_id

    @property
    def gain_table(self) -> np.ndarray:
        return self._G.copy()

    @property
    def vehicle(self) -> VehicleParams:
        return self._vehicle

    @property
    def packed_vehicle(self) -> np.ndarray:
        """The vehicle's parameters as the kernels read them (``VehicleParams.packed``, packed once; the
        P_VC entries hold the water of the last ``step``). Read-only for callers."""
        return self._P

    @property
    def last_tick_ns(self):
        """Stamp of the last tick the law ran for (None before the first)."""
        v = int(self._last_ns[0])
        return None if v < 0 else v

    def set_law(self, law: str, gains=None, reset: bool = True) -> None:
        """Switch the law (and its gains: a table, a YAML-style mapping, or None for the defaults)."""
        G = resolve_gain_table(law, gains)
        self._law, self._law_id, self._G = law, LAW_IDS[law], G
        if reset:
            self.reset()

    def reset(self) -> None:
        """Forget the stored Derivative-block inputs (the next derivatives are 0, as at t = 0) and λ;
        the last tick and the queued commands are kept (they are facts about the plant, not the law)."""
        s = self._state[0]
        s["mem"][:] = 0.0
        s["t_mem"], s["has_mem"], s["lam"] = 0.0, 0, 1.0

    def restart(self) -> None:
        """Start over on a new time base (a clock that jumped back, a source that restarted): the state
        of a fresh controller (no last tick, no derivative memory, λ = 1, no estimate, the motors the
        estimator assumes at rest) and an empty prediction queue; the law, gains and design stay."""
        self._state[0] = controller_state()[0]
        self._queue[:] = 0.0

    def kernel_args(self):
        """(law_id, G, P, options, state, queue, out): what ``controller_step`` takes after (t_ns, x, x_ref)."""
        return self._law_id, self._G, self._P, self._kopts, self._kstate, self._queue, self._kout

    # ---- the tick ----------------------------------------------------------------------------
    def step(self, t_ns: int, x, x_ref, current=None) -> ControlOutput:
        """The tick at stamp ``t_ns`` on the state x (12,) toward x_ref (3 or 9); ``current``: the water's
        current the controller's model takes (NED, m/s: an estimator's v̂_c, docs/currents.md §3), None
        for still water."""
        if current is not None or self._in_current:        # (still water on still water: nothing to write)
            try:
                vc = (0.0, 0.0, 0.0) if current is None else tuple(float(v) for v in current)
            except (TypeError, ValueError):
                vc = ()
            if len(vc) != 3 or not all(map(math.isfinite, vc)):
                raise ValueError(f"current must be 3 finite numbers (NED, m/s), got {current!r}")
            self._P[P_VC:P_VC + 3] = vc
            self._in_current = current is not None
        x = np.ascontiguousarray(x, dtype=float)
        x_ref = np.ascontiguousarray(x_ref, dtype=float)
        if x_ref.shape == (3,):                    # position only: velocity and acceleration 0
            x_ref = np.concatenate([x_ref, np.zeros(6)])
        if x.shape != (12,) or x_ref.shape != (9,):
            raise ValueError(f"state must have 12 entries and reference 3 (position) or 9 (position, velocity, "
                             f"acceleration), got {x.shape} and {x_ref.shape}")
        status = controller_step(int(t_ns), x, x_ref, self._law_id, self._G, self._P, self._kopts, self._kstate,
                                 self._queue, self._kout)
        if status == STEP_STALE:
            raise StaleTick(f"tick t = {t_ns / 1e9:.4f} s is older than the last one evaluated "
                            f"({self.last_tick_ns / 1e9:.4f} s)")
        torque, wrench, torque_sat, d = self._views
        return ControlOutput(torque=torque.copy(), wrench=wrench.copy(), saturated=bool(self._saturated[0]),
                             torque_sat=torque_sat.copy(), storage=d[D_V:D_V + 4].copy(),
                             gains=d[D_K:D_K + 8].copy(), outputs=d[D_Y:D_Y + 8].copy(),
                             repeated=status == STEP_REPEATED)

    def compute(self, t: float, x, x_ref) -> ControlOutput:
        """``step`` at t seconds (rounded to the ns a ROS stamp carries)."""
        return self.step(int(round(float(t) * 1e9)), x, x_ref)


__all__ = ["Controller", "ControlOutput", "StaleTick", "STEP_EVALUATED"]
