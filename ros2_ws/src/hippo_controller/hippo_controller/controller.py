"""One interface for every control law: ``Controller.compute(t, x, x_ref)``.

It returns the four motor torque commands T = L⁻¹ U (before saturation; the actuator model of the
plant clips them, spec §4) together with the law's diagnostics. This is what the controller node and
the tests call; the headless loops call the same kernels directly.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hippo_sim.actuators import SAT_CLIP, motors_from_wrench, saturate, wrench_from_motors
from hippo_sim.integrators import DEFAULT_MAX_SUBSTEP, advance_plant, substeps_for
from hippo_sim.params import VehicleParams, load_vehicle

from .gains import check_law, default_gain_table, gain_table
from .laws import (D_K, D_SIZE, D_V, D_Y, DEFAULT_CAP, DEFAULT_CAP_AXES, DEFAULT_GOV, DEFAULT_MAP, LAW_IDS, MEM_SIZE,
                   O_CAP, O_CAPAX, O_GOV, O_MAP, O_SIZE, O_TS, O_WRAP, evaluate_law)


@dataclass
class ControlOutput:
    """Result of one evaluation of a control law."""

    torque: np.ndarray        # (4,) motor torque commands L⁻¹U, before saturation
    wrench: np.ndarray        # (4,) requested [f, τ_roll, τ_pitch, τ_yaw]
    saturated: bool           # any |torque_i| > motor limit
    torque_sat: np.ndarray    # (4,) the commands after per-motor clipping (what the actuators apply)
    storage: np.ndarray       # (4,) V1..V4 (NaN for PD laws)
    gains: np.ndarray         # (8,) gains in use (see hippo_controller.laws)
    outputs: np.ndarray       # (8,) ŷ1, ŷ2, ŷ3(3), ŷ4(3) or the PD errors


class Controller:
    """A control law with its derivative memory.

    ``compute(t, x, x_ref)`` evaluates the law at time t and, with ``store=True`` (the default), stores
    the Derivative-block inputs, so the next call differences against this one: called once per
    sample period Ts it gives backward differences over Ts (the sampled mode of the headless
    runner and of the controller node).
    """

    def __init__(self, law: str = "passive", gains=None, vehicle: VehicleParams | None = None,
                 sample_period: float = 0.0, sampled_design: bool = True, design_loops: int = DEFAULT_MAP,
                 governor: bool = True):
        """``sample_period`` > 0 with ``sampled_design`` selects the sampled-data design of the passive
        laws for that period (docs/sampled-data-design.md); 0 or False: the law as published. ``governor``:
        the design's saturation governor of the concave factors (docs §9)."""
        self._vehicle = vehicle or load_vehicle()
        self._P = self._vehicle.packed()
        self.configure_design(sample_period, sampled_design, design_loops, governor)
        self.configure_latency(0, sample_period)
        self.set_law(law, gains)

    def configure_latency(self, predict_ticks: int, sample_period: float, max_substep: float = DEFAULT_MAX_SUBSTEP):
        """Evaluate the law on the state predicted ``predict_ticks`` periods ahead through the commands
        already queued (this controller's last ``predict_ticks`` outputs, saturated), with the model and
        no disturbance: for a command that takes effect that many periods late. ``compute`` then wants
        the reference at t + predict_ticks·Ts."""
        self._predict = int(predict_ticks)
        self._pred_ts = float(sample_period)
        self._pred_sub = substeps_for(self._pred_ts, max_substep) if self._predict else 1
        self._queue = [np.zeros(4) for _ in range(self._predict)]

    def configure_design(self, sample_period: float, sampled_design: bool = True, design_loops: int = DEFAULT_MAP,
                         governor: bool = True):
        opt = np.zeros(O_SIZE)
        if sampled_design and sample_period > 0:
            opt[O_TS], opt[O_MAP], opt[O_WRAP] = float(sample_period), float(design_loops), 1.0
            opt[O_CAP], opt[O_CAPAX] = DEFAULT_CAP, float(DEFAULT_CAP_AXES)
            opt[O_GOV] = float(DEFAULT_GOV) if governor else 0.0
        self._opt = opt

    @property
    def sampled_design(self) -> bool:
        return bool(self._opt[O_TS] > 0)

    @property
    def law(self) -> str:
        return self._law

    @property
    def gain_table(self) -> np.ndarray:
        return self._G.copy()

    def set_law(self, law: str, gains=None, reset: bool = True) -> None:
        """Switch the law (and its gains: a table, a YAML-style mapping, or None for the defaults)."""
        check_law(law)
        if gains is None:
            G = default_gain_table(law)
        elif isinstance(gains, np.ndarray):
            G = np.array(gains, dtype=float)
        else:
            G = gain_table(law, gains)
        self._law, self._law_id, self._G = law, LAW_IDS[law], np.ascontiguousarray(G)
        if reset or not hasattr(self, "_mem"):
            self.reset()

    def reset(self) -> None:
        """Forget the stored Derivative-block inputs (the next derivatives are 0, as at t = 0)."""
        self._mem = np.zeros(MEM_SIZE)
        self._t_mem = 0.0
        self._has_mem = False

    def compute(self, t: float, x, x_ref, store: bool = True) -> ControlOutput:
        x = np.ascontiguousarray(x, dtype=float)
        x_ref = np.ascontiguousarray(x_ref, dtype=float)
        if x.shape != (12,) or x_ref.shape != (3,):
            raise ValueError(f"state must have 12 entries and reference 3, got {x.shape} and {x_ref.shape}")
        U = np.empty(4)
        dnew = np.zeros(MEM_SIZE)
        diag = np.empty(D_SIZE)
        if self._predict:
            xp = x.copy()
            for j, q in enumerate(self._queue):
                f, tr, tp, ty = wrench_from_motors(q, self._P)
                advance_plant(float(t) + j * self._pred_ts, xp, self._pred_ts, self._pred_sub, f, tr, tp, ty,
                              self._P, 0.0, 0)
            x = xp
            t = (round(float(t) * 1e9) + self._predict * round(self._pred_ts * 1e9)) / 1e9
        evaluate_law(self._law_id, float(t), x, x_ref, self._G, self._P, self._mem, self._t_mem,
                     self._has_mem, U, dnew, diag, self._opt)
        if store:
            self._mem[:] = dnew
            self._t_mem = float(t)
            self._has_mem = True
        T = np.empty(4)
        motors_from_wrench(U[0], U[1], U[2], U[3], self._P, T)
        Tsat = np.empty(4)
        sat = bool(saturate(T, self._P, SAT_CLIP, Tsat))
        if self._predict and store:
            self._queue.pop(0)
            self._queue.append(Tsat.copy())
        return ControlOutput(torque=T, wrench=U, saturated=sat, torque_sat=Tsat, storage=diag[D_V:D_V + 4].copy(),
                             gains=diag[D_K:D_K + 8].copy(), outputs=diag[D_Y:D_Y + 8].copy())
