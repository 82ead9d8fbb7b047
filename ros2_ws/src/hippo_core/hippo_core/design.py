"""Named option and state records of the controller step and the plant step (``hippo_core.step``).

Topics, parameters, modes and formats in full: docs/modules.md#design-records.
"""
from __future__ import annotations

import dataclasses
import functools
from typing import Tuple

import numpy as np

from .actuators import C_SIZE, SATURATION_MODES
from .currents import DEFAULT_CURRENT_MAX, current_vector
from .currents import current_walk as walk_parameters
from .disturbance import INJECTIONS
from .integrators import DEFAULT_MAX_SUBSTEP, substeps_for
from .laws import G_PASSIVE_ROWS, G_Q3, MEM_SIZE

CONTROLLER_OPTIONS = np.dtype([
    ("ts", "f8"), ("period_ns", "i8"),
    ("map_position", "u1"), ("map_surge", "u1"), ("map_attitude", "u1"), ("map_rate", "u1"),
    ("wrap_yaw", "u1"), ("rate_cap", "f8"), ("cap_axes", "u1", (3,)),
    ("governed", "u1", (G_PASSIVE_ROWS,)), ("gov_tau_down", "f8"), ("gov_tau_up", "f8"),
    ("saturation", "i8"), ("predict_ticks", "i8"), ("predict_substeps", "i8"),
    ("guidance", "u1"), ("guidance_gain", "f8"), ("filter_tau", "f8"),
    ("estimator_gain", "f8", (2,)),
    ("estimator_model", "u1"), ("velocity_gain", "f8", (2, 2)),
    ("model_tau_up", "f8"), ("model_tau_down", "f8"), ("attitude_cap", "f8"), ("approach_speed", "f8"),
    ("disturbance_ff", "u1"),
    ("allocation", "u1"), ("curve", "f8", (C_SIZE,)),
    ("rotor_model", "u1"), ("rotor_substeps", "i8"),
])
CONTROLLER_STATE = np.dtype([
    ("mem", "f8", (MEM_SIZE,)), ("t_mem", "f8"), ("has_mem", "u1"), ("lam", "f8"),
    ("last_ns", "i8"), ("head", "i8"), ("x_hat", "f8", (12,)), ("has_estimate", "u1"),
    ("d_hat", "f8", (6,)), ("motor", "f8", (4,)),
])
PLANT_OPTIONS = np.dtype([
    ("period_ns", "i8"), ("n_sub", "i8"), ("dist_scale", "f8"), ("injection", "i8"), ("saturation", "i8"),
    ("delay_ticks", "i8"), ("motor_tau_up", "f8"), ("motor_tau_down", "f8"),
    ("noise_sigma", "f8", (4,)), ("bias_walk", "f8", (4,)), ("seed", "u8"),
    ("record_every", "i8"),          # > 0: record x and the motors every that many substeps (a sub-tick IMU)
    ("current_on", "i8"), ("current_mean", "f8", (3,)), ("current_mu", "f8"), ("current_sigma", "f8"),
    ("current_max", "f8"),
    ("thrusters", "u1"), ("curve", "f8", (C_SIZE,)),
])
MAX_IMU_PER_TICK = 20   # IMU samples per tick at most (1 kHz at a 50 Hz tick): the plant's sub-tick records
PLANT_STATE = np.dtype([("head", "i8"), ("applied", "f8", (4,)), ("motor", "f8", (4,)), ("bias", "f8", (12,)),
                        ("sub_x", "f8", (MAX_IMU_PER_TICK, 12)), ("sub_motor", "f8", (MAX_IMU_PER_TICK, 4)),
                        ("current", "f8", (3,)), ("current_drawn", "i8"), ("rotor", "f8", (4,))])

# odometry noise profiles (issue 10): σ of position [m], attitude [deg], linear velocity [m/s], rate [deg/s]
NOISE_PROFILES = {
    "none": (0.0, 0.0, 0.0, 0.0),
    "good": (1e-3, 0.1, 5e-3, 0.1),
    "tank": (5e-3, 0.3, 1e-2, 0.3),
    "harsh": (2e-2, 1.0, 3e-2, 1.0),
}


def noise_sigmas(spec: str) -> Tuple[float, float, float, float]:
    """(σ_pos m, σ_att rad, σ_vel m/s, σ_rate rad/s) of a profile name or of 'σp,σa_deg,σv,σr_deg'."""
    text = str(spec).strip()
    if text in NOISE_PROFILES:
        vals = NOISE_PROFILES[text]
    else:
        try:
            vals = tuple(float(v) for v in text.split(","))
        except ValueError:
            vals = ()
        if len(vals) != 4 or not all(np.isfinite(v) and v >= 0.0 for v in vals):
            raise ValueError(f"odometry noise '{spec}': give one of {', '.join(NOISE_PROFILES)} or four numbers "
                             "'σp,σa_deg,σv,σr_deg' >= 0 (m, deg, m/s, deg/s)")
    p, a, v, r = vals
    return float(p), float(np.deg2rad(a)), float(v), float(np.deg2rad(r))


def motor_lag(spec) -> Tuple[float, float]:
    """(τ_up, τ_down) [s] of a motor-lag setting: one number for both, or 'UP,DOWN'; 0: instant."""
    if isinstance(spec, (int, float)):
        vals = (float(spec), float(spec))
    elif isinstance(spec, (tuple, list)):
        vals = tuple(float(v) for v in spec)
    else:
        try:
            vals = tuple(float(v) for v in str(spec).split(","))
        except ValueError:
            vals = ()
        if len(vals) == 1:
            vals = vals * 2
    if len(vals) != 2 or not all(np.isfinite(v) and 0.0 <= v <= 10.0 for v in vals):
        raise ValueError(f"motor lag '{spec}': give one time constant or 'UP,DOWN' in seconds, each in [0, 10]")
    return vals[0], vals[1]


def _record(dtype) -> np.recarray:
    return np.zeros(1, dtype=dtype).view(np.recarray)
STEP_OUTPUT = np.dtype([
    ("wrench", "f8", (4,)), ("torque", "f8", (4,)), ("torque_sat", "f8", (4,)), ("saturated", "u1"),
    ("diag", "f8", (20,)), ("x_law", "f8", (12,)), ("t_law", "f8"),
])

SIGMA_LOOPS = ("position", "surge", "attitude", "rate")      # Σ1..Σ4
RATE_AXES = ("roll", "pitch", "yaw")
GAIN_ROWS = ("Q1", "Q2", "Q3.roll", "Q3.pitch", "Q3.yaw", "Q4.roll", "Q4.pitch", "Q4.yaw")
assert len(GAIN_ROWS) == G_PASSIVE_ROWS and GAIN_ROWS[G_Q3 + 1] == "Q3.pitch"


@dataclasses.dataclass(frozen=True)
class SampledDesign:
    """The sampled-data design of Passive and C-Passive (docs/sampled-data-design.md).

    Defaults are the suite's design: only the angular-rate loop Σ4 maps its rate (§3), the roll-rate
    loop keeps a·Ts ≤ 1.5 (§8), ψ_d is differenced wrapped, and C-Passive's pitch-attitude concave
    factor Q3,θ rises only while the motors have room (the saturation governor, §9), falling at
    Ts/0.1 s per saturated sample and recovering at Ts/1 s. ``enabled=False``: the law as published.
    """

    enabled: bool = True
    preset: str = "sampled"              # the name it was made as (``DESIGN_PRESETS``): reported, not used
    loops: Tuple[str, ...] = ("rate",)
    rate_cap: float = 1.5
    capped_axes: Tuple[str, ...] = ("roll",)
    governor: bool = True
    governed_gains: Tuple[str, ...] = ("Q3.pitch",)
    governor_tau_down: float = 0.1
    governor_tau_up: float = 1.0
    guidance: str = "line_of_sight"      # or "velocity": D = Ẋ_ref − Q1 X_e (experimental, issue 10)
    guidance_gain: float = 0.0           # cap of Q1 in D (0: none)
    derivative_filter: float = 0.0       # τ of the command filters of ν_f2 and ω_f (0: backward differences)
    estimator_noise: Tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)   # σ the controller assumes
    # (position m, attitude rad, velocity m/s, rate rad/s): > 0 turns on the kinematic Kalman filter of
    # position and attitude (``estimator_gains``)
    velocity_estimator: bool = False     # with estimator_noise: also filter ν and ω with the model and the
    # applied torques, each with a disturbance-acceleration state (``velocity_gains``; robust design, issue 10)
    estimator_process: Tuple[float, float, float, float] = (0.5, 2.0, 5.0, 20.0)   # that filter's process noise:
    # σ of the model's linear acceleration error [m/s²] and of its drift [m/s³], same for the angular [rad/s², rad/s³]
    model_motor_lag: Tuple[float, float] = (0.0, 0.0)   # the motors' lag the controller assumes (τ_up, τ_down) [s]
    bandwidth_ratio: float = 0.0         # cap of Σ3's rates: Q3 ≤ ratio/(Ts + τ_motor) (0: none)
    approach_speed: float = 0.0          # velocity guidance: bound of |Q1 X_e| in D [m/s] (0: none)
    disturbance_feedforward: bool = False   # the passive laws add M d̂ (the velocity estimator's
    # disturbance accelerations) to their model terms H and O

    def validate(self) -> None:
        for name, got, valid in (("loops", self.loops, SIGMA_LOOPS), ("capped_axes", self.capped_axes, RATE_AXES),
                                 ("governed_gains", self.governed_gains, GAIN_ROWS)):
            bad = [g for g in got if g not in valid]
            if bad:
                raise ValueError(f"design {name}: unknown {', '.join(map(repr, bad))}; valid: {', '.join(valid)}")
        if not (self.rate_cap >= 0.0 and np.isfinite(self.rate_cap)):
            raise ValueError(f"design rate_cap must be a finite number >= 0 (a·Ts), got {self.rate_cap!r}")
        for name in ("guidance_gain", "derivative_filter", "approach_speed"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0.0):
                raise ValueError(f"design {name} must be a finite number >= 0, got {v!r}")
        if not (np.isfinite(self.bandwidth_ratio) and self.bandwidth_ratio >= 0.0):
            raise ValueError(f"design bandwidth_ratio must be a finite number >= 0, got {self.bandwidth_ratio!r}")
        motor_lag(self.model_motor_lag)
        if len(self.estimator_process) != 4 or not all(np.isfinite(v) and v > 0.0 for v in self.estimator_process):
            raise ValueError(f"design estimator_process needs 4 positive numbers, got {self.estimator_process!r}")
        if self.velocity_estimator and not any(v > 0.0 for v in self.estimator_noise):
            raise ValueError("design velocity_estimator needs estimator_noise (the σ the controller assumes)")
        for name in ("governor_tau_down", "governor_tau_up"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0.0):
                raise ValueError(f"design {name} must be a positive number of seconds, got {v!r}")

    def describe(self) -> str:
        if not self.enabled:
            return "published"
        name = "robust" if self.preset == "robust" else "sampled-data"
        return name + ("" if self.governor else " (no governor)")


PUBLISHED = SampledDesign(enabled=False, preset="published")

# The robust design (docs/sampled-data-design.md §10, issue 10): what ``robust_design`` adds to the
# sampled-data design, with the measured reason for each value in the docs
ROBUST = dict(
    guidance="velocity",            # Θ_d from the velocity command D = Ẋ_ref + c, well conditioned at small errors
    guidance_gain=10.0,             # Q1 ≤ 10 1/s in D: position noise × Q1 stays within the motors
    approach_speed=1.0,             # |c| ≤ 1 m/s: a large error does not ask for an infeasible speed
    derivative_filter=0.1,          # command filters (τ = 0.1 s) instead of differences of measured signals
    velocity_estimator=True,        # model-based filter of ν, ω with disturbance states, fed the applied torques
    estimator_process=(0.1, 0.5, 0.3, 1.0),
    disturbance_feedforward=True,   # the passive laws cancel the estimated disturbance M d̂
    bandwidth_ratio=0.3,            # Q3 ≤ 0.3/(Ts + τ_motor): Σ3 stays slower than Σ4 and the motors
    governed_gains=("Q3.pitch", "Q3.yaw"),
    rate_cap=0.5,                   # the roll-rate loop's a·Ts ≤ 0.5 (§8's 1.5 rings under mismatch and noise)
)
DESIGN_PRESETS = ("sampled", "robust")


def robust_design(noise="tank", model_motor_lag=0.0, **overrides) -> SampledDesign:
    """The robust design for odometry noise ``noise`` (the σ the controller assumes: a profile name or
    four numbers, ``noise_sigmas``; 'none' turns the estimator off) and the motors' lag it assumes
    (``motor_lag``: one time constant or (up, down), s). ``overrides``: any other SampledDesign field."""
    sig = noise_sigmas(noise) if isinstance(noise, str) else tuple(float(v) for v in noise)
    kw = dict(ROBUST, preset="robust", estimator_noise=sig, model_motor_lag=motor_lag(model_motor_lag))
    if not any(v > 0.0 for v in sig):
        kw["velocity_estimator"] = False
        kw["disturbance_feedforward"] = False
    kw.update(overrides)
    d = SampledDesign(**kw)
    d.validate()
    return d


def make_design(preset: str = "sampled", published: bool = False, governor: bool = True, estimator_noise=None,
                model_motor_lag=0.0, **overrides) -> SampledDesign:
    """The design a command line or the controller node's parameters select (one builder for both):
    ``published`` wins; else the preset ("sampled": §3–§9, "robust": §10) with the assumed noise
    (None: the preset's, none for "sampled", tank for "robust"), motor lag and overrides."""
    if published:
        return PUBLISHED
    if preset not in DESIGN_PRESETS:
        raise ValueError(f"unknown design '{preset}'; valid: {', '.join(DESIGN_PRESETS)}")
    overrides = {k: v for k, v in overrides.items() if v is not None}
    if preset == "robust":
        return robust_design("tank" if estimator_noise in (None, "") else estimator_noise, model_motor_lag,
                             governor=governor, **overrides)
    sig = noise_sigmas("none" if estimator_noise in (None, "") else estimator_noise) \
        if not isinstance(estimator_noise, (tuple, list)) else tuple(estimator_noise)
    d = SampledDesign(governor=governor, estimator_noise=sig, model_motor_lag=motor_lag(model_motor_lag), **overrides)
    d.validate()
    return d


@functools.lru_cache(maxsize=1)
def guidance_top() -> float:
    """The top of the published Σ1 gain range: the largest k_max of Q1 in the default gain tables
    (``data/gains.yaml``; C-Passive's 50 1/s). A guidance cap at or above it cannot bind on those gains."""
    from .gains import default_gain_table

    return max(float(default_gain_table(law)[0, 1]) for law in ("passive", "concave_passive"))


def speed_cap(speed, sigma_p: float) -> float:
    """The guidance cap the reference's speed allows over the estimate's position σ (docs/sensing.md §3,
    item 4): Q̄1 = V_ref/σ_p (1/s), ``speed`` the RMS speed of the reference (m/s,
    ``hippo_core.trajectories.reference_speed``), ``sigma_p`` the estimate's position σ per axis (m).
    Below it the noise part Q1·n of the velocity command D = Ẋ_ref − Q1 (X_e + n) carries less power than
    the reference's part Ẋ_ref, so D's direction, which sets Θ_d, is the reference's, not the noise's.
    0 (no cap) for a reference at rest or at or above the published gain range (``guidance_top``)."""
    v, s = float(speed), float(sigma_p)
    if not (np.isfinite(v) and v >= 0.0):
        raise ValueError(f"a reference speed must be a finite number >= 0 (m/s), got {speed!r}")
    if not (np.isfinite(s) and s > 0.0):
        raise ValueError(f"an estimate's position σ must be a positive number (m), got {sigma_p!r}")
    if v == 0.0:
        return 0.0
    cap = v / s
    return cap if cap < guidance_top() else 0.0


def design_for_estimate(design: SampledDesign, sigma, off_model: bool = False, speed=None) -> SampledDesign:
    """The robust design made for an estimator's output (docs/sensing.md §3): its filter assumes the
    estimate's σ (``hippo_core.estimator.estimate_quality``: position m, attitude rad, velocity m/s,
    rate rad/s) instead of a noise profile, and the guidance gain's cap follows the motors' lag the
    design assumes, Q1 ≤ 1/(2τ) (uncapped without a lag: the cap Q1 ≤ 10 1/s was set against white
    odometry noise, an estimate's error is slow and small; with slow motors an uncapped guidance
    saturates them: measured in docs/sensing.md §3). ``off_model``: the plant is declared off the
    model (the estimator's robust process noise), the lag assumed may be wrong too, and the robust
    design's own cap (``ROBUST``, 10 1/s) bounds Q1 as well. ``speed``: the RMS speed of the reference
    flown (m/s, ``hippo_core.trajectories.reference_speed``; None: not known, no such bound); a slow
    reference bounds Q1 by ``speed_cap`` = V_ref/σ_p as well (§3 item 4). Any other design is returned
    unchanged."""
    if not design.enabled or design.preset != "robust":
        return design
    sig = tuple(float(v) for v in sigma)
    if len(sig) != 4 or not all(np.isfinite(v) and v > 0.0 for v in sig):
        raise ValueError(f"an estimate's σ needs 4 positive numbers (m, rad, m/s, rad/s), got {sigma!r}")
    tau = max(motor_lag(design.model_motor_lag))
    cap = 0.5 / tau if tau > 0.0 else 0.0
    if off_model:
        cap = min(cap, ROBUST["guidance_gain"]) if cap > 0.0 else ROBUST["guidance_gain"]
    by_speed = speed_cap(speed, sig[0]) if speed is not None else 0.0
    if by_speed > 0.0:
        cap = min(cap, by_speed) if cap > 0.0 else by_speed
    d = dataclasses.replace(design, estimator_noise=sig, guidance_gain=cap)
    d.validate()
    return d


def design_for(published: bool = False, governor: bool = True) -> SampledDesign:
    """The design a command line or a node parameter set selects (``--published``, ``--no-governor``)."""
    return PUBLISHED if published else SampledDesign(governor=governor)


def estimator_gains(sigma, ts: float):
    """Steady-state Kalman gains (position, attitude) of the kinematic filter p̂⁺ = p̂ + Ts·ṗ_meas +
    L (p_meas − p̂): a random walk driven by the integrated rate noise (q = (σ_rate·Ts)²) measured with
    noise r = σ², per component; the scalar discrete algebraic Riccati equation, solved with scipy."""
    sp, sa, sv, sr = (float(v) for v in sigma)
    out = []
    for s_meas, s_rate in ((sp, sv), (sa, sr)):
        if s_meas <= 0.0:
            out.append(0.0)
            continue
        from scipy.linalg import solve_discrete_are

        q, r = max(s_rate * ts, 1e-12) ** 2, s_meas ** 2
        P = float(solve_discrete_are(np.array([[1.0]]), np.array([[1.0]]), np.array([[q]]), np.array([[r]]))[0, 0])
        out.append(P / (P + r))
    return out


def velocity_gains(sigma, process, ts: float):
    """Steady-state Kalman gains [[L_ν, L_d], [L_ω, L_dω]] of the model-based filter of one velocity
    component and its disturbance acceleration: ν⁺ = ν + Ts (a_model + d), d⁺ = d, measured ν with
    noise σ; process noise (σ_a Ts)² on ν and (σ_j Ts)² on d (``estimator_process``). The 2×2 discrete
    algebraic Riccati equation of the filter (the dual of the regulator's), solved with scipy."""
    from scipy.linalg import solve_discrete_are

    out = np.zeros((2, 2))
    for g, (s_meas, s_a, s_j) in enumerate(((sigma[2], process[0], process[1]), (sigma[3], process[2], process[3]))):
        if s_meas <= 0.0:
            continue
        A = np.array([[1.0, ts], [0.0, 1.0]])
        C = np.array([[1.0, 0.0]])
        Q = np.diag([(s_a * ts) ** 2, (s_j * ts) ** 2])
        R = np.array([[s_meas ** 2]])
        Pp = solve_discrete_are(A.T, C.T, Q, R)            # prior covariance
        K = Pp @ C.T @ np.linalg.inv(C @ Pp @ C.T + R)
        out[g] = K[:, 0]
    return out


def assumed_motor_model(model_lag, allocation_profile=None, period: float = 0.0,
                        max_substep: float = DEFAULT_MAX_SUBSTEP):
    """The motors' model a controller assumes, and the sensing estimator with it (docs/hippocampus.md §7):
    (τ_up, τ_down, rotor_substeps). ``model_lag``: the lag given (a ``motor_lag`` setting); with a curve
    ``allocation_profile`` (``hippo_core.thrusters``) and no lag given, the profile's own; with a curve and
    a lag, the rotor model: the lag on the rotor speed, in ``rotor_substeps`` steps per tick of ``period``
    (0: the lag on the torque, ``motor_response``)."""
    up, down = motor_lag(model_lag)
    if allocation_profile is None or allocation_profile.ideal:
        return up, down, 0
    if up == 0.0 and down == 0.0:
        up = down = float(allocation_profile.lag)
    return up, down, (substeps_for(period, max_substep) if (up > 0.0 or down > 0.0) else 0)


def controller_options(sample_period: float = 0.0, design: SampledDesign = SampledDesign(), predict_ticks: int = 0,
                       max_substep: float = DEFAULT_MAX_SUBSTEP, saturation: str = "clip",
                       allocation="linear") -> np.ndarray:
    """The controller step's options for a tick period (s; 0: continuous time, the paper loop).

    The design applies only with a positive period (a continuous-time loop has no Ts to design for).
    ``allocation``: "linear" (the commands are the thrusts L⁻¹U) or a thruster profile
    (``hippo_core.thrusters.load_thrusters``) whose curve the controller inverts (the stack's mixer).
    With a profile and a lag (the design's ``model_motor_lag``, or else the profile's own ``lag``) the
    controller's model of its motors is that of the rotors (``rotor_model``, docs/hippocampus.md §7): the
    lag acts on the rotor speed, the thrust is the curve's of it, in the prediction and the estimator.
    """
    design.validate()
    if saturation not in SATURATION_MODES:
        raise ValueError(f"unknown saturation mode '{saturation}'; valid: {', '.join(SATURATION_MODES)}")
    if not (isinstance(predict_ticks, (int, np.integer)) and 0 <= predict_ticks <= 100):
        raise ValueError(f"predict_ticks must be an integer in [0, 100], got {predict_ticks!r}")
    if predict_ticks and sample_period <= 0:
        raise ValueError("predict_ticks needs a positive sample period")
    o = _record(CONTROLLER_OPTIONS)
    r = o[0]
    period_ns = int(round(sample_period * 1e9)) if sample_period > 0 else 0
    r["period_ns"] = period_ns
    r["saturation"] = SATURATION_MODES[saturation]
    r["predict_ticks"] = int(predict_ticks)
    r["predict_substeps"] = substeps_for(period_ns / 1e9, max_substep) if predict_ticks else 1
    prof = None
    if allocation not in (None, "", "linear"):
        from .thrusters import load_thrusters

        prof = load_thrusters(allocation)
        if not prof.ideal:
            r["allocation"] = 1
            r["curve"][:] = prof.curve_array()
        else:
            prof = None
    r["gov_tau_down"], r["gov_tau_up"] = design.governor_tau_down, design.governor_tau_up
    if design.enabled and period_ns > 0:
        r["ts"] = period_ns / 1e9
        for name in design.loops:
            r["map_" + name] = 1
        r["wrap_yaw"] = 1
        r["rate_cap"] = design.rate_cap
        for i, axis in enumerate(RATE_AXES):
            r["cap_axes"][i] = axis in design.capped_axes
        if design.governor:
            for i, row in enumerate(GAIN_ROWS):
                r["governed"][i] = row in design.governed_gains
        r["estimator_gain"][:] = estimator_gains(design.estimator_noise, period_ns / 1e9)
        if design.velocity_estimator:
            r["estimator_model"] = 1
            r["velocity_gain"][:] = velocity_gains(design.estimator_noise, design.estimator_process, period_ns / 1e9)
        up, down, rotor_substeps = assumed_motor_model(design.model_motor_lag, prof, period_ns / 1e9, max_substep)
        r["model_tau_up"], r["model_tau_down"] = up, down
        if rotor_substeps:
            r["rotor_model"] = 1                                     # the lag on the rotor speed, thrust by the curve
            r["rotor_substeps"] = rotor_substeps
        if design.bandwidth_ratio > 0.0:
            r["attitude_cap"] = design.bandwidth_ratio / (period_ns / 1e9 + max(r["model_tau_up"], r["model_tau_down"]))
        r["guidance"] = 1 if design.guidance == "velocity" else 0
        r["guidance_gain"] = design.guidance_gain
        r["filter_tau"] = design.derivative_filter
        r["approach_speed"] = design.approach_speed
        r["disturbance_ff"] = 1 if (design.disturbance_feedforward and design.velocity_estimator) else 0
    return o


def controller_state() -> np.ndarray:
    """A fresh controller state: no stored derivative samples (the next derivatives are 0, as at
    t = 0), λ = 1, no tick yet, an empty prediction queue."""
    s = _record(CONTROLLER_STATE)
    s[0]["lam"] = 1.0
    s[0]["last_ns"] = -1
    return s


def plant_options(period: float, max_substep: float = DEFAULT_MAX_SUBSTEP, disturbance_scale: float = 0.0,
                  injection: str = "acceleration", saturation: str = "clip", delay_ticks: int = 0,
                  lag=(0.0, 0.0), noise="none", bias_walk=(0.0, 0.0, 0.0, 0.0), seed: int = 0,
                  imu_per_tick: int = 1, current=None, current_walk=None,
                  current_max: float = DEFAULT_CURRENT_MAX, thrusters="ideal") -> np.ndarray:
    """The plant step's options: tick period (s), RK4 substep bound, scale of d(t) (0: off), its
    injection (spec §5), the actuators' saturation (spec §4), the command latency in ticks, the
    motors' lag (``motor_lag``), the odometry noise (``noise_sigmas``: a profile or four σ), the
    random-walk biases' σ per √s (position m, attitude rad, velocity m/s, rate rad/s) and the seed.
    ``imu_per_tick`` m > 1 (an IMU faster than the tick, docs/sensing.md §1): the substeps become a
    multiple of m and the step records the state at each m-th of the tick for the IMU's samples.
    The water's current (``hippo_core.currents``, docs/currents.md): 'SPEED,HEADING_DEG[,ELEVATION_DEG]'
    or a NED vector, the Gauss–Markov 'MU,SIGMA', the bound on its speed in m/s. The thrusters
    (``hippo_core.thrusters.load_thrusters``; docs/hippocampus.md §7): a profile with a curve adds its
    transport delay to the command latency and lags the rotor speed with its own time constant unless
    ``lag`` gives one."""
    if injection not in INJECTIONS:
        raise ValueError(f"unknown disturbance injection '{injection}'; valid: {', '.join(INJECTIONS)}")
    if saturation not in SATURATION_MODES:
        raise ValueError(f"unknown saturation mode '{saturation}'; valid: {', '.join(SATURATION_MODES)}")
    if not (isinstance(delay_ticks, (int, np.integer)) and 0 <= delay_ticks <= 100):
        raise ValueError(f"delay_ticks must be an integer in [0, 100], got {delay_ticks!r}")
    o = _record(PLANT_OPTIONS)
    r = o[0]
    r["period_ns"] = int(round(period * 1e9))
    r["n_sub"] = substeps_for(r["period_ns"] / 1e9, max_substep)
    m = int(imu_per_tick)
    if not 1 <= m <= MAX_IMU_PER_TICK:
        raise ValueError(f"imu_per_tick must be in [1, {MAX_IMU_PER_TICK}], got {imu_per_tick!r}")
    if m > 1:
        r["n_sub"] = -(-int(r["n_sub"]) // m) * m
        r["record_every"] = int(r["n_sub"]) // m
    r["dist_scale"] = float(disturbance_scale)
    r["injection"] = INJECTIONS[injection]
    r["saturation"] = SATURATION_MODES[saturation]
    r["delay_ticks"] = int(delay_ticks)
    r["motor_tau_up"], r["motor_tau_down"] = motor_lag(lag)
    from .thrusters import load_thrusters

    prof = load_thrusters(thrusters)
    if not prof.ideal:
        r["thrusters"] = 1
        r["curve"][:] = prof.curve_array()
        r["delay_ticks"] = int(delay_ticks) + prof.delay_ticks(r["period_ns"] / 1e9)
        if r["delay_ticks"] > 100:
            raise ValueError(f"the command latency and the thrusters' delay make {r['delay_ticks']} ticks; at most 100")
        if r["motor_tau_up"] == 0.0 and r["motor_tau_down"] == 0.0:
            r["motor_tau_up"] = r["motor_tau_down"] = prof.lag
    r["noise_sigma"][:] = noise_sigmas(noise)
    bw = [float(v) for v in bias_walk]
    if len(bw) != 4 or not all(np.isfinite(v) and v >= 0.0 for v in bw):
        raise ValueError(f"bias_walk needs 4 numbers >= 0 (m, rad, m/s, rad/s per sqrt(s)), got {bias_walk!r}")
    r["bias_walk"][:] = bw
    if not (isinstance(seed, (int, np.integer)) and 0 <= int(seed) < 2 ** 63):
        raise ValueError(f"seed must be a whole number in [0, 2^63), got {seed!r}")
    r["seed"] = int(seed)
    mean = np.asarray(current, dtype=float) if isinstance(current, np.ndarray) else current_vector(current)
    mu, sigma = walk_parameters(current_walk)
    if not (np.isfinite(current_max) and current_max > 0.0):
        raise ValueError(f"current_max must be a speed > 0 (m/s), got {current_max!r}")
    if np.linalg.norm(mean) > current_max:
        raise ValueError(f"current speed {np.linalg.norm(mean):.3f} m/s is above current_max {current_max} m/s")
    r["current_mean"][:] = mean
    r["current_mu"], r["current_sigma"], r["current_max"] = mu, sigma, float(current_max)
    r["current_on"] = int(bool(np.any(mean != 0.0) or sigma > 0.0))
    return o


def plant_state() -> np.ndarray:
    return _record(PLANT_STATE)


def step_output() -> np.ndarray:
    out = _record(STEP_OUTPUT)
    out[0]["diag"][:] = np.nan
    return out


__all__ = ["CONTROLLER_OPTIONS", "CONTROLLER_STATE", "PLANT_OPTIONS", "PLANT_STATE", "MAX_IMU_PER_TICK", "STEP_OUTPUT", "SampledDesign",
           "PUBLISHED", "design_for", "design_for_estimate", "speed_cap", "guidance_top", "robust_design", "make_design", "DESIGN_PRESETS", "ROBUST", "controller_options", "velocity_gains", "estimator_gains", "NOISE_PROFILES", "noise_sigmas", "motor_lag", "controller_state", "plant_options", "plant_state", "step_output",
           "SIGMA_LOOPS", "RATE_AXES", "GAIN_ROWS"]
