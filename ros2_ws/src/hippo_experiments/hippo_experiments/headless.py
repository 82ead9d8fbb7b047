"""Headless closed-loop runs of the hippo core (no ROS): one scenario, or the paper's comparison.

``run(Scenario(...))`` simulates one law on one scenario in

* mode ``paper``: the authors' continuous-time loop (ode3 at h = 1e-4 s, the law in every stage,
  Simulink Derivative-block semantics, x(0) = 0), model-spec §2; or
* mode ``sampled``: the law at ``rate_hz`` with zero-order hold, the plant integrated with RK4
  substeps of at most ``max_substep`` (default 1 ms), derivatives as backward differences over Ts.

It returns a :class:`RunResult` with the metrics of :mod:`hippo_core.metrics` and the logs.
"""
from __future__ import annotations

import dataclasses
import math
import os
import time
from concurrent.futures import ProcessPoolExecutor
from typing import Callable, Iterable, Optional

import numpy as np

from hippo_core.actuators import SATURATION_MODES
from hippo_core.closed_loop import paper_chunk, sampled_chunk
from hippo_core.controller import Controller
from hippo_core.currents import DEFAULT_CURRENT_MAX, current_vector, current_walk
from hippo_core.design import PUBLISHED, SampledDesign, motor_lag, noise_sigmas, plant_options
from hippo_core.disturbance import INJECTIONS
from hippo_core.gains import check_law
from hippo_core.integrators import DEFAULT_MAX_SUBSTEP, period_ns_for
from hippo_core.laws import D_K, D_SIZE, D_V, D_Y
from hippo_core.metrics import tracking_metrics
from hippo_core.params import VehicleParams, load_vehicle, mismatched
from hippo_core.plant import Plant
from hippo_core.estimator import N_X, Estimator, design_for_sensing, estimator_process
from hippo_core.model import rotation_matrix as _rotation
from hippo_core.trajectories import Trajectory, TrajectoryError, build_trajectory, parse_spec, waypoints_trajectory
from hippo_core.sensing import SensingProfile, load_sensing
from hippo_core.thrusters import load_thrusters

MODES = ("paper", "sampled")
PAPER_STEP = 1e-4
PAPER_LAWS = ("pd", "passive", "concave_passive")


class ScenarioError(ValueError):
    """A scenario setting is invalid; the message names it and the valid values."""


@dataclasses.dataclass(frozen=True)
class Scenario:
    """One closed-loop run. Defaults: the paper's scenario (a_x = 4, a_y = 8, 100 s, x(0) = 0)."""

    law: str = "passive"
    disturbance: bool = False
    mode: str = "paper"
    duration: float = 100.0
    rate_hz: float = 100.0            # sampled mode: control rate
    step: float = PAPER_STEP          # paper mode: ode3 step h
    max_substep: float = DEFAULT_MAX_SUBSTEP   # sampled mode: RK4 plant substep bound
    ax: float = 4.0
    ay: float = 8.0
    z_rate: float = 0.1
    period: float = 60.0
    disturbance_scale: float = 1.0
    injection: str = "acceleration"   # or "force" (spec §5)
    saturation: str = "clip"          # or "scale" (direction-preserving)
    log_rate_hz: Optional[float] = None   # rate of the full logs; None: 1 kHz paper, every sample sampled
    x0: Optional[tuple] = None
    design: SampledDesign = SampledDesign()   # sampled mode: the sampled-data design of Passive/C-Passive
                                              # (PUBLISHED: the laws as published); paper mode: always published
    delay_ticks: int = 0              # sampled mode: a command acts this many periods after it is computed
    predict: bool = False             # sampled mode: evaluate the law on the state predicted through the queue
    # reality (issue 10), sampled mode: what the plant does that the model does not
    odom_noise: str = "none"          # none|good|tank|harsh or "σp,σa_deg,σv,σr_deg": noise of the odometry the law sees
    bias_walk: tuple = (0.0, 0.0, 0.0, 0.0)   # σ per √s of the odometry's random-walk biases (m, rad, m/s, rad/s)
    motor_lag: str = "0"              # the motors' first-order lag τ (s), or "UP,DOWN" spin-up/spin-down
    vehicle_file: Optional[str] = None   # the controller's model: a vehicle file or bundled name (default: the
                                         # paper's; hippo3: the lab's simulation model), the plant's too unless:
    plant_vehicle_file: Optional[str] = None   # the plant's own vehicle file (default: the controller's)
    mismatch: float = 0.0             # F: seeded random factors on the plant's parameters (params.mismatched)
    seed: int = 0                     # seed of the noise and of the mismatch draw
    # the vehicle's own senses (issue 19, docs/sensing.md), sampled mode: ideal (the odometry above) or
    # mocap|vision|a YAML file|a SensingProfile: the controller then sees the estimator's output
    sensing: object = "ideal"
    estimator_process: object = "nominal"   # the estimator's process noise: nominal|robust|'σa,σj,σα,σjω'
    # the mission (issue 22, docs/trajectories.md): NAME[:FILE] of hippo_core.trajectories and its k=v
    # parameters; ``infinity`` takes ax, ay, z_rate, period from the fields above
    trajectory: str = "infinity"
    trajectory_params: tuple = ()
    waypoints: tuple = ()             # trajectory 'waypoints' without FILE: its points ((x, y, z), ...) as data
    # the water's current (issue 22, docs/currents.md), sampled mode: 'SPEED,HEADING_DEG[,ELEVATION_DEG]',
    # a Gauss–Markov walk about it 'MU,SIGMA', the bound on its speed (m/s)
    current: str = ""
    current_walk: str = ""
    current_max: float = DEFAULT_CURRENT_MAX
    # the HippoCampus stack (issue 18, docs/hippocampus.md §7), sampled mode: how the plant's thrusters turn
    # a command into thrust (ideal|hippocampus|a YAML file|a ThrusterProfile), and the curve the
    # controller's allocation inverts (linear: none)
    thrusters: object = "ideal"
    allocation: object = "linear"

    def validate(self) -> None:
        check_law_s(self.law)
        if self.mode not in MODES:
            raise ScenarioError(f"unknown mode '{self.mode}'; valid modes: {', '.join(MODES)}")
        positive = {"duration": self.duration, "rate_hz": self.rate_hz, "step": self.step,
                    "max_substep": self.max_substep}
        if self.log_rate_hz is not None:
            positive["log_rate_hz"] = self.log_rate_hz
        for name, v in positive.items():
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ScenarioError(f"'{name}' must be a positive number, got {v!r}")
        for name in ("ax", "ay", "z_rate", "disturbance_scale"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise ScenarioError(f"'{name}' must be a finite number, got {v!r}")
        if not (math.isfinite(self.period) and self.period > 0):
            raise ScenarioError(f"'period' must be a positive number of seconds, got {self.period!r}")
        if self.injection not in INJECTIONS:
            raise ScenarioError(f"unknown disturbance injection '{self.injection}'; valid: {', '.join(INJECTIONS)}")
        if self.saturation not in SATURATION_MODES:
            raise ScenarioError(f"unknown saturation mode '{self.saturation}'; valid: {', '.join(SATURATION_MODES)}")
        if not (isinstance(self.delay_ticks, int) and 0 <= self.delay_ticks <= 100):
            raise ScenarioError(f"'delay_ticks' must be an integer in [0, 100], got {self.delay_ticks!r}")
        if (self.delay_ticks or self.predict) and self.mode != "sampled":
            raise ScenarioError("'delay_ticks' and 'predict' belong to the sampled mode")
        if self.x0 is not None and (len(self.x0) != 12 or not all(math.isfinite(float(v)) for v in self.x0)):
            raise ScenarioError("'x0' must be 12 finite numbers (x y z φ θ ψ u v w p q r)")
        try:
            self.design.validate()
            noise_sigmas(self.odom_noise)
            motor_lag(self.motor_lag)
        except ValueError as exc:
            raise ScenarioError(str(exc)) from None
        bw = tuple(self.bias_walk)
        if len(bw) != 4 or not all(isinstance(v, (int, float)) and math.isfinite(v) and v >= 0 for v in bw):
            raise ScenarioError(f"'bias_walk' needs 4 numbers >= 0 (m, rad, m/s, rad/s per sqrt(s)), got {self.bias_walk!r}")
        if not (isinstance(self.mismatch, (int, float)) and 0.0 <= self.mismatch < 0.6):
            raise ScenarioError(f"'mismatch' must be a fraction in [0, 0.6), got {self.mismatch!r}")
        if not (isinstance(self.seed, int) and 0 <= self.seed < 2 ** 63):
            raise ScenarioError(f"'seed' must be a whole number >= 0, got {self.seed!r}")
        try:
            prof = self.sensing_profile
            prof.validate(self.rate_hz if self.mode == "sampled" else None)
        except ValueError as exc:
            raise ScenarioError(str(exc)) from None
        try:
            estimator_process(self.estimator_process)
        except ValueError as exc:
            raise ScenarioError(str(exc)) from None
        try:
            self.reference
        except (TrajectoryError, OSError) as exc:
            raise ScenarioError(str(exc)) from None
        try:
            current_vector(self.current)
            current_walk(self.current_walk)
        except ValueError as exc:
            raise ScenarioError(str(exc)) from None
        if self.has_current and self.mode == "paper":
            raise ScenarioError("a current belongs to the sampled mode")
        if not (isinstance(self.current_max, (int, float)) and math.isfinite(self.current_max) and self.current_max > 0):
            raise ScenarioError(f"'current_max' must be a speed > 0 (m/s), got {self.current_max!r}")
        if self.mode == "paper" and not prof.ideal:
            raise ScenarioError("a sensing profile other than 'ideal' belongs to the sampled mode")
        try:
            thr = load_thrusters(self.thrusters)
            alloc = None if self.allocation in (None, "", "linear") else load_thrusters(self.allocation)
            if self.mode == "sampled":
                plant_options(self.sample_period, delay_ticks=self.delay_ticks, thrusters=thr)
        except ValueError as exc:
            raise ScenarioError(str(exc)) from None
        if self.mode == "paper" and (not thr.ideal or alloc is not None):
            raise ScenarioError("thrusters and an allocation curve belong to the sampled mode")
        if self.mode == "paper" and (self.reality or self.plant_vehicle_file):
            raise ScenarioError("odometry noise, motor lag, a plant vehicle and mismatch belong to the sampled mode")
        if self.mode == "paper" and self.design.preset == "robust":
            raise ScenarioError("the robust design belongs to the sampled mode (paper mode runs the law as published)")

    @property
    def reality(self) -> bool:
        """Whether the plant differs from the ideal one (noise, lag, mismatch)."""
        return (any(noise_sigmas(self.odom_noise)) or any(self.bias_walk) or any(motor_lag(self.motor_lag))
                or self.mismatch > 0.0)

    @property
    def has_current(self) -> bool:
        return bool(str(self.current).strip() or str(self.current_walk).strip())

    @property
    def reference(self) -> Trajectory:
        """The trajectory of this scenario (``hippo_core.trajectories``; built once per scenario)."""
        return _trajectory(self.trajectory, tuple(self.trajectory_params), self.ax, self.ay, self.z_rate, self.period,
                           tuple(tuple(float(c) for c in p) for p in self.waypoints))

    @property
    def sensing_profile(self) -> SensingProfile:
        return load_sensing(self.sensing)

    @property
    def uses_design(self) -> bool:
        """Whether the sampled-data design changes this run's controller (sampled mode; a passive law, or
        any law with the design's estimator, which the controller step runs for every law)."""
        d = self.design
        return self.mode == "sampled" and d.enabled and (self.law in ("passive", "concave_passive")
                                                         or any(v > 0.0 for v in d.estimator_noise))

    @property
    def plant_delay_ticks(self) -> int:
        """The plant's whole command latency: ``delay_ticks`` plus the thrusters' transport delay (sampled mode)."""
        if self.mode != "sampled":
            return self.delay_ticks
        return self.delay_ticks + load_thrusters(self.thrusters).delay_ticks(self.sample_period)

    @property
    def period_ns(self) -> int:
        """Sampled mode: the control period in integer ns (as ROS stamps carry it)."""
        return period_ns_for(self.rate_hz)

    @property
    def sample_period(self) -> float:
        return self.step if self.mode == "paper" else self.period_ns / 1e9

    @property
    def n_steps(self) -> int:
        n = self.duration / self.sample_period
        k = int(round(n))
        if abs(n - k) > 1e-6 * max(1.0, n):
            raise ScenarioError(f"duration {self.duration} s is not a whole number of "
                                f"{'steps' if self.mode == 'paper' else 'control periods'} of {self.sample_period} s")
        return k

    @property
    def log_every(self) -> int:
        if self.log_rate_hz is None:
            return max(1, int(round(1e-3 / self.step))) if self.mode == "paper" else 1
        return max(1, int(round(1.0 / (self.log_rate_hz * self.sample_period))))

    def label(self) -> str:
        d = "dist" if self.disturbance else "nodist"
        rate = "" if self.mode == "paper" else f"_{self.rate_hz:g}Hz"
        lat = (f"_delay{self.delay_ticks}" + ("_pred" if self.predict else "")) if self.delay_ticks else ""
        if self.odom_noise != "none":
            lat += f"_noise-{self.odom_noise}"
        if any(motor_lag(self.motor_lag)):
            lat += f"_lag{self.motor_lag}"
        if self.mismatch > 0.0:
            lat += f"_mismatch{self.mismatch:g}"
        if self.has_current:
            lat += "_current" + "-".join(v for v in (str(self.current).replace(",", "_"),
                                                     str(self.current_walk).replace(",", "_")) if v)
        if self.trajectory != "infinity":
            name, f = parse_spec(self.trajectory)
            lat += "_" + name + ("-" + os.path.splitext(os.path.basename(f))[0] if f else "")
        thr = load_thrusters(self.thrusters)
        if not thr.ideal:
            lat += f"_thrusters-{thr.name}"
        if self.allocation not in (None, "", "linear"):
            lat += f"_alloc-{load_thrusters(self.allocation).name}"
        sensing = self.sensing_profile.name
        if sensing != "ideal":
            lat += f"_sensing-{sensing}"
        if self.reality or sensing != "ideal":
            lat += f"_seed{self.seed}"
        pub = "_published" if self.mode == "sampled" and not self.design.enabled and self.law in ("passive", "concave_passive") else ""
        return f"{self.law}_{d}_{self.mode}{rate}{pub}{lat}"


_TRAJECTORIES = {}


def _trajectory(spec, params, ax, ay, z_rate, period, points=()) -> Trajectory:
    """The scenario's trajectory, kept per process (a campaign builds the same few many times)."""
    key = (spec, params, ax, ay, z_rate, period, points)
    if key not in _TRAJECTORIES:
        if points:
            if parse_spec(spec) != ("waypoints", None):
                raise TrajectoryError(f"points given as data belong to the trajectory 'waypoints' without a FILE, "
                                      f"not '{spec}'")
            _TRAJECTORIES[key] = waypoints_trajectory(points, params)
        else:
            _TRAJECTORIES[key] = build_trajectory(spec, params, (ax, ay, z_rate, period))
    return _TRAJECTORIES[key]


def check_law_s(law: str) -> None:
    try:
        check_law(law)
    except ValueError as exc:
        raise ScenarioError(str(exc)) from None


@dataclasses.dataclass
class RunResult:
    scenario: Scenario
    t: np.ndarray              # (n+1,) time of every step/sample
    error: np.ndarray          # (n+1,) ‖X_ref − X‖
    saturated: np.ndarray      # (n+1,) bool
    t_log: np.ndarray          # (m,) times of the full logs
    state: np.ndarray          # (m, 12)
    ref: np.ndarray            # (m, 3)
    wrench: np.ndarray         # (m, 4) requested [f, τ_roll, τ_pitch, τ_yaw]
    torque: np.ndarray         # (m, 4) motor commands before saturation
    torque_sat: np.ndarray     # (m, 4) applied motor torques
    diag: np.ndarray           # (m, 20) V(4), gains(8), outputs(8)
    wall_time: float
    diverged_at: Optional[float] = None   # time at which the state became non-finite
    estimate: Optional[np.ndarray] = None  # (m, 12) the estimator's output (sensing other than ideal)
    nees: Optional[np.ndarray] = None      # (n+1,) its normalised estimation error squared (12 states)
    sensor_counts: Optional[dict] = None   # fixes used, rejected, lost in outages

    def estimator_metrics(self, after: float = 20.0) -> dict:
        """RMS position [m] and velocity [m/s] error of the estimate after ``after`` s, and mean NEES."""
        if self.estimate is None:
            return {}
        keep = self.t_log >= after
        if not keep.any():
            return {}
        e = self.estimate[keep] - self.state[keep]
        R = np.array([_rotation(*a) for a in self.state[keep, 3:6]])
        v_true = np.einsum("kij,kj->ki", R, self.state[keep, 6:9])
        v_est = np.einsum("kij,kj->ki", R, self.estimate[keep, 6:9])
        nk = self.nees[self.t >= after]
        return {"est_position_rms_m": float(np.sqrt(np.mean(np.sum(e[:, 0:3] ** 2, axis=1)))),
                "est_velocity_rms_mps": float(np.sqrt(np.mean(np.sum((v_est - v_true) ** 2, axis=1)))),
                "est_yaw_rms_deg": float(np.degrees(np.sqrt(np.mean(((e[:, 5] + np.pi) % (2 * np.pi) - np.pi) ** 2)))),
                "nees_mean": float(np.nanmean(nk))}

    @property
    def metrics(self) -> dict:
        n = self.t.size if self.diverged_at is None else int(np.searchsorted(self.t, self.diverged_at))
        m = tracking_metrics(self.t[:n], self.error[:n], self.saturated[:n])
        return m

    def summary(self) -> dict:
        s = self.scenario
        out = {"law": s.law, "disturbance": "on" if s.disturbance else "off", "mode": s.mode,
               "rate_hz": (1.0 / s.step) if s.mode == "paper" else float(s.rate_hz),
               "duration_s": float(s.duration)}
        out.update(self.metrics)
        out.update({"ax": s.ax, "ay": s.ay, "z_rate": s.z_rate, "period_s": s.period,
                    "trajectory": {**s.reference.metadata(), **({"points": [list(p) for p in s.waypoints]} if s.waypoints else {})},
                    "current": s.current, "current_walk": s.current_walk,
                    "integrator": (f"ode3 h={s.step:g} s, law in every stage" if s.mode == "paper"
                                   else f"ZOH + RK4 substeps h<={s.max_substep:g} s"),
                    "design": ("published (continuous time)" if s.mode == "paper" else
                               s.design.describe() if s.uses_design else "published"),
                    "model_motor_lag": list(s.design.model_motor_lag) if s.uses_design else [0.0, 0.0],
                    "estimator_noise": list(s.design.estimator_noise) if s.uses_design else [0.0] * 4,
                    "delay_ticks": s.delay_ticks, "predict": bool(s.predict),
                    "odom_noise": s.odom_noise, "bias_walk": list(s.bias_walk), "motor_lag": s.motor_lag,
                    "vehicle": s.vehicle_file, "plant_vehicle": s.plant_vehicle_file,
                    "mismatch": s.mismatch, "seed": s.seed, "sensing": s.sensing_profile.name,
                    "thrusters": load_thrusters(s.thrusters).name,
                    "allocation": "linear" if s.allocation in (None, "", "linear") else load_thrusters(s.allocation).name,
                    "estimator_process": (list(estimator_process(s.estimator_process))
                                          if not s.sensing_profile.ideal else None),
                    "steps": int(self.t.size - 1), "diverged_at_s": self.diverged_at,
                    "wall_time_s": round(self.wall_time, 3)})
        if self.estimate is not None:
            out.update(self.estimator_metrics())
            out.update({f"sensor_{k}": v for k, v in (self.sensor_counts or {}).items()})
            # the mean error of each 5 s (the robustness report compares runs window by window)
            w = int(round(5.0 / s.sample_period))
            e = self.error[:(self.error.size - 1) // w * w].reshape(-1, w)
            out["error_5s"] = [round(float(v), 6) for v in np.mean(e, axis=1)]
        return out

    def series(self) -> dict:
        """The logs as named arrays (for NPZ/CSV output)."""
        d = {"t": self.t_log, "x": self.state[:, 0], "y": self.state[:, 1], "z": self.state[:, 2]}
        names = ["phi", "theta", "psi", "u", "v", "w", "p", "q", "r"]
        for i, n in enumerate(names):
            d[n] = self.state[:, 3 + i]
        for i, n in enumerate(("x_ref", "y_ref", "z_ref")):
            d[n] = self.ref[:, i]
        d["error"] = np.linalg.norm(self.ref - self.state[:, 0:3], axis=1)
        for i, n in enumerate(("f", "tau_roll", "tau_pitch", "tau_yaw")):
            d[n + "_cmd"] = self.wrench[:, i]
        for i in range(4):
            d[f"T{i + 1}_cmd"] = self.torque[:, i]
            d[f"T{i + 1}_applied"] = self.torque_sat[:, i]
        for i in range(4):
            d[f"V{i + 1}"] = self.diag[:, D_V + i]
        for i in range(8):
            d[f"gain{i + 1}"] = self.diag[:, D_K + i]
            d[f"yhat{i + 1}"] = self.diag[:, D_Y + i]
        return d


def build(scenario: Scenario, vehicle: VehicleParams | None = None, gains=None):
    """The ``Controller`` and the ``Plant`` of a scenario: the objects the nodes use, so a headless run
    and a ROS run are built by the same code."""
    vehicle = vehicle or load_vehicle(scenario.vehicle_file)
    plant_vehicle = load_vehicle(scenario.plant_vehicle_file) if scenario.plant_vehicle_file else vehicle
    plant_vehicle = mismatched(plant_vehicle, scenario.mismatch, scenario.seed)
    sampled = scenario.mode == "sampled"
    ctrl = Controller(scenario.law, gains=gains, vehicle=vehicle,
                      sample_period=scenario.sample_period if sampled else 0.0,
                      design=controller_design(scenario, vehicle) if sampled else PUBLISHED,
                      predict_ticks=scenario.plant_delay_ticks if scenario.predict else 0,
                      max_substep=scenario.max_substep, saturation=scenario.saturation,
                      allocation=scenario.allocation if sampled else "linear")
    plant = Plant(scenario.sample_period, vehicle=plant_vehicle, x0=scenario.x0, max_substep=scenario.max_substep,
                  disturbance_scale=float(scenario.disturbance_scale) if scenario.disturbance else 0.0,
                  injection=scenario.injection, saturation=scenario.saturation, delay_ticks=scenario.delay_ticks,
                  motor_lag=scenario.motor_lag, noise=scenario.odom_noise, bias_walk=scenario.bias_walk,
                  seed=scenario.seed, sensing=scenario.sensing_profile if sampled else "ideal",
                  current=scenario.current, current_walk=scenario.current_walk, current_max=scenario.current_max,
                  thrusters=scenario.thrusters if sampled else "ideal")
    return ctrl, plant


def controller_design(scenario: Scenario, vehicle: VehicleParams | None = None) -> SampledDesign:
    """The controller's design of a sampled scenario: the scenario's, made for the estimator's output
    when the vehicle senses for itself (``hippo_core.estimator.design_for_sensing``, for the scenario's
    trajectory: its guidance cap follows the reference's speed)."""
    prof = scenario.sensing_profile
    if prof.ideal:
        return scenario.design
    return design_for_sensing(scenario.design, prof, scenario.sample_period, vehicle, scenario.estimator_process,
                              reference=scenario.reference, allocation=scenario.allocation)


def build_estimator(scenario: Scenario, vehicle: VehicleParams | None = None) -> Optional[Estimator]:
    """The estimator of a scenario with a sensing profile (None for the ideal odometry): the controller's
    model, the actuators' saturation and latency, the motors' lag the design assumes."""
    prof = scenario.sensing_profile
    if prof.ideal or scenario.mode != "sampled":
        return None
    return Estimator(prof, scenario.sample_period, vehicle=vehicle or load_vehicle(scenario.vehicle_file), saturation=scenario.saturation,
                     delay_ticks=scenario.plant_delay_ticks, model_motor_lag=scenario.design.model_motor_lag,
                     process=scenario.estimator_process, x0=scenario.x0, allocation=scenario.allocation)


def fly_sensed(scenario: Scenario, in_water: bool = True):
    """A sensed scenario's closed loop tick by tick through the classes the nodes use (plant → sensors →
    estimator → controller, from ``build`` and ``build_estimator``): yields (t s, the reference sample
    (X_ref, Ẋ_ref, Ẍ_ref), plant, estimator) after each tick's command, before the plant steps. With the
    estimator's current state each tick's v̂_c goes to ``Controller.step``, as the controller node does;
    ``in_water`` False keeps the controller's model in still water (the model of before, docs/currents.md §3)."""
    ctrl, plant = build(scenario)
    est = build_estimator(scenario)
    if est is None:
        raise ScenarioError("fly_sensed needs a sensing profile other than ideal (and the sampled mode)")
    cmd = np.zeros(4)
    for k in range(int(round(scenario.duration / scenario.sample_period)) + 1):
        t_ns = k * plant.period_ns
        est.step(t_ns, plant.sense(t_ns), cmd)
        ref = scenario.reference.sample(t_ns / 1e9)
        vc = est.current if (in_water and est.n_states > N_X) else None
        cmd = ctrl.step(t_ns, est.x, np.concatenate(ref), vc).torque
        yield t_ns / 1e9, ref, plant, est
        plant.step(t_ns, cmd)


def run(scenario: Scenario, vehicle: VehicleParams | None = None, gains=None,
        progress: Optional[Callable[[float], None]] = None, chunks: int = 20) -> RunResult:
    """Simulate one scenario; ``progress(fraction)`` is called after each of ``chunks`` parts."""
    scenario.validate()
    vehicle = vehicle or load_vehicle(scenario.vehicle_file)
    ctrl, plant = build(scenario, vehicle, gains)
    ref = scenario.reference.description
    n = scenario.n_steps
    every = scenario.log_every
    m = n // every + 1
    err = np.full(n + 1, np.nan)
    sat = np.zeros(n + 1, dtype=np.bool_)
    logs = [np.full((m, 12), np.nan), np.full((m, 3), np.nan), np.full((m, 4), np.nan),
            np.full((m, 4), np.nan), np.full((m, 4), np.nan), np.full((m, D_SIZE), np.nan)]
    x = plant.x
    law_id, G, Pc, c_opts, c_state, c_queue, out = ctrl.kernel_args()
    Pp, p_opts, p_state, p_queue = plant.kernel_args()
    est = build_estimator(scenario, vehicle)
    if est is not None:
        _, e_opts, e_state, e_out = est.kernel_args()
        El, nees = np.full((m, 12), np.nan), np.full(n + 1, np.nan)
    else:                               # unused placeholders of the kernel's types
        est0 = _placeholder_estimator()
        _, e_opts, e_state, e_out = est0.kernel_args()
        El, nees = np.empty((1, 12)), np.empty(1)
    s_opts, s_state, sample = plant.sensor_args()
    command = np.zeros(4)
    dist = float(p_opts[0]["dist_scale"])
    Ts = scenario.sample_period
    bounds = np.linspace(0, n + 1, max(1, chunks) + 1).astype(int)
    diverged = -1
    t0 = time.perf_counter()
    for c in range(len(bounds) - 1):
        k0, k1 = int(bounds[c]), int(bounds[c + 1])
        if k1 <= k0:
            continue
        if scenario.mode == "paper":
            diverged = paper_chunk(k0, k1, n, Ts, law_id, G, Pc, ref, dist, int(p_opts[0]["injection"]),
                                   int(p_opts[0]["saturation"]), x, c_opts, c_state, every, err, sat, *logs)
        else:
            diverged = sampled_chunk(k0, k1, n, ref, x, law_id, G, Pc, c_opts, c_state, c_queue, out,
                                     Pp, p_opts, p_state, p_queue, s_opts, s_state, sample, e_opts, e_state, e_out,
                                     command, every, err, sat, *logs, El, nees)
        if progress is not None:
            progress(k1 / (n + 1))
        if diverged >= 0:
            break
    wall = time.perf_counter() - t0
    if scenario.mode == "sampled":
        t = np.arange(n + 1, dtype=np.int64) * scenario.period_ns / 1e9
    else:
        t = np.arange(n + 1) * Ts
    t_log = t[::every]
    extra = {}
    if est is not None:
        extra = dict(estimate=El, nees=nees, sensor_counts=dict(est.counts, lost=plant.fixes_lost))
    return RunResult(scenario, t, err, sat, t_log, *logs, wall_time=wall,
                     diverged_at=(float(diverged * Ts) if diverged >= 0 else None), **extra)


_PLACEHOLDER = []


def _placeholder_estimator() -> Estimator:
    """An estimator never stepped: its arrays give the compiled loop's unused arguments their types."""
    if not _PLACEHOLDER:
        _PLACEHOLDER.append(Estimator(load_sensing("vision"), 0.01))
    return _PLACEHOLDER[0]


def warm_up() -> None:
    """Compile (or load from the numba cache) every kernel with one tiny run of each mode."""
    for mode in MODES:
        for law in ("pd", "passive"):
            run(Scenario(law=law, mode=mode, duration=0.01 if mode == "sampled" else 0.0002), chunks=1)


def _run_one(args):
    scenario, keep, vehicle, gains = args
    res = run(scenario, vehicle=vehicle, gains=gains)
    return res if keep else res.summary()


def run_many(scenarios: Iterable[Scenario], keep_results: bool = False, workers: Optional[int] = None,
             progress: Optional[Callable[[int, int, object], None]] = None,
             vehicle: VehicleParams | None = None, gains: Optional[dict] = None) -> list:
    """Run independent scenarios on every core (fork workers after compiling once in the parent).

    ``gains`` maps law names to gain tables (missing laws use the defaults). Returns summaries
    (dicts), or full :class:`RunResult` objects with ``keep_results``, in the order given. Each
    scenario is an independent job, so another executor (a cluster, a thread pool over the
    nogil kernels) can replace the process pool without touching the science.
    """
    scenarios = list(scenarios)
    for s in scenarios:
        s.validate()
    workers = workers or min(len(scenarios), os.cpu_count() or 1)
    warm_up()
    out = [None] * len(scenarios)
    if workers <= 1 or len(scenarios) == 1:
        for i, s in enumerate(scenarios):
            out[i] = _run_one((s, keep_results, vehicle, (gains or {}).get(s.law)))
            if progress:
                progress(i + 1, len(scenarios), out[i])
        return out
    import multiprocessing as mp

    ctx = mp.get_context("fork")
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
        futs = {pool.submit(_run_one, (s, keep_results, vehicle, (gains or {}).get(s.law))): i
                for i, s in enumerate(scenarios)}
        from concurrent.futures import as_completed

        done = 0
        for fut in as_completed(futs):
            i = futs[fut]
            out[i] = fut.result()
            done += 1
            if progress:
                progress(done, len(scenarios), out[i])
    return out


def paper_comparison(mode: str = "paper", duration: float = 100.0, rate_hz: float = 100.0, **kw) -> list:
    """The paper's six runs: PD, Passive, C-Passive, each without and with disturbance."""
    return [Scenario(law=law, disturbance=d, mode=mode, duration=duration, rate_hz=rate_hz, **kw)
            for d in (False, True) for law in PAPER_LAWS]
