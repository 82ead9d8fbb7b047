"""Controller node: runs one of the laws of ``hippo_core.laws`` on every tick.

Topics, parameters, modes and formats in full: docs/modules.md#controller-node.
"""
from __future__ import annotations

import dataclasses
import math
import time
from collections import OrderedDict

import numpy as np
from geometry_msgs.msg import Vector3Stamped, WrenchStamped
try:                    # the HippoCampus stack's messages (or the vendored stand-in): optional for a controller-only install
    from hippo_control_msgs.msg import ActuatorControls, ActuatorSetpoint
except ImportError:     # pragma: no cover - exercised by tests/test_controller_node.py::test_controller_only_install
    ActuatorControls = ActuatorSetpoint = None
from nav_msgs.msg import Odometry, Path
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from hippo_controller.reference_node import PARAMS as REFERENCE_PARAMS
from hippo_controller.reference_node import trajectory_of
from hippo_core import frames
from hippo_core.actuators import SATURATION_MODES, saturate
from hippo_core.controller import Controller, StaleTick
from hippo_core.conventions import YawUnwrapper, odometry_problem, state_from_values
from hippo_core.design import DESIGN_PRESETS, SampledDesign, make_design, noise_sigmas
from hippo_core.estimator import design_for_sensing, estimator_process
from hippo_ros.sensors import profile_from_params, sensing_parameters
from hippo_core.gains import (CHANNELS, GainError, channel_spec, channel_values, default_gain_table, gain_table,
                              is_concave_channel, load_gains)
from hippo_core.laws import LAW_IDS
from hippo_core.params import P_CD, P_HA, P_TMAX, load_vehicle, vehicle_file_problem
from hippo_core.reference import InfinityReference
from hippo_core.trajectories import Trajectory, TrajectoryError, trajectory_from_path, trajectory_reference
from hippo_msgs.msg import ControllerState, MotorCommands, TrajectorySetpoint
from hippo_ros.common import (LAZY_PUBLISHERS, PUBLISHED, RELIABLE, ParameterSpec, declare_parameters, ns_from_stamp,
                              reason_of, run_node, wanted)
from hippo_ros.cdr import (ActuatorControlsWriter, ActuatorSetpointWriter, CdrError, ControllerStateWriter,
                           MotorCommandsWriter, WrenchWriter, read_odometry, read_setpoint)
from hippo_ros.time_guard import FUTURE, RESTART, STALE, StampGuard, clock_ns, watch_clock

_DESIGN = SampledDesign()
_ZERO4 = np.zeros(4)
_NAN4 = np.full(4, math.nan)
_NAN8 = np.full(8, math.nan)


def _gain_validator(law, name):
    def check(values):
        try:
            channel_spec(law, name, values)
        except GainError as exc:
            return str(exc)
        return None
    return check


def gain_parameters(gains_file: str = ""):
    """One ParameterSpec per law and gain channel, defaults from ``gains_file`` (default: gains.yaml),
    each validated entry by entry when set (active law or not)."""
    tables = load_gains(gains_file or None)
    specs = []
    for law, channels in CHANNELS.items():
        table = tables[law] if law in tables else default_gain_table(law)
        for name, _ in channels:
            what = ("k_min, k_max, beta, eta per channel (slider concave factor)" if is_concave_channel(law, name)
                    else "one constant per channel")
            specs.append(ParameterSpec(f"{law}.{name}", channel_values(law, name, table), f"{law} gain {name}: {what}",
                                       low=0.0, validate=_gain_validator(law, name)))
    return specs


def _allocation_problem(value):
    """Why ``value`` is not an allocation (None when it is): linear or a thruster profile."""
    if value in ("", "linear"):
        return None
    from hippo_core.thrusters import load_thrusters

    try:
        load_thrusters(value)
    except ValueError as exc:
        return str(exc)
    return None


def _check_gains_file(path):
    if not path:
        return None
    try:
        load_gains(path)
    except GainError as exc:
        return str(exc)
    return None


def table_from_params(law, values):
    """The gain table of ``law`` from the node's ``<law>.<gain>`` parameter values."""
    return gain_table(law, {name: channel_spec(law, name, values[f"{law}.{name}"]) for name, _ in CHANNELS[law]})


def _design(values, vehicle=None) -> SampledDesign:
    """The design of the parameters, through ``hippo_core.design.make_design`` (the builder the headless
    command line uses too): ``sampled_design`` false is the law as published; else the preset ``design``
    with the governor settings, the noise and motor lag the controller assumes, and the overrides
    (-1 / '': the preset's value); with a ``sensing`` profile other than ideal the robust design made for
    the estimator's output (``hippo_core.estimator.design_for_sensing``, as the headless runner's
    ``controller_design``), for the estimator's process noise ``estimator_process`` and the trajectory of
    the reference parameters (trajectory, trajectory_params, ax, ay, z_rate, period: the reference node's,
    which the launcher gives both), whose speed bounds the guidance gain as the headless runner's does."""
    if not values["sampled_design"]:
        return make_design(published=True)
    d = _preset_design(values)
    prof = profile_from_params(values)
    if prof.ideal:
        return d
    return design_for_sensing(d, prof, values["control_period"], vehicle, values["estimator_process"],
                              reference=trajectory_of(values), allocation=values["allocation"])


def _preset_design(values) -> SampledDesign:
    d = make_design(values["design"], False, values["saturation_governor"], values["estimator_noise"] or None,
                    tuple(values["model_motor_lag"]),
                    guidance=values["guidance"] or None,
                    guidance_gain=values["guidance_gain"] if values["guidance_gain"] >= 0.0 else None,
                    derivative_filter=values["derivative_filter"] if values["derivative_filter"] >= 0.0 else None)
    cap = values["roll_rate_cap"] if values["roll_rate_cap"] >= 0.0 else d.rate_cap
    return dataclasses.replace(d, rate_cap=cap, governor_tau_down=values["governor_tau_down"],
                               governor_tau_up=values["governor_tau_up"])


SYNC_MODES = ("lockstep", "any_source")
TIME_ORIGINS = ("stamp", "first_odometry")
REFERENCE_NAMES = ("trajectory", "trajectory_params", "ax", "ay", "z_rate", "period")


def reference_parameters():
    """The reference node's ax, ay, z_rate, period (the same names, defaults and ranges), which the
    controller's any_source mode evaluates the curve with."""
    specs = {sp.name: sp for sp in REFERENCE_PARAMS}
    return [dataclasses.replace(specs[n], description="any_source: " + specs[n].description
                                + " (the reference node's parameter of this name: give both the same value)")
            for n in REFERENCE_NAMES]


def _reference(values) -> InfinityReference:
    return InfinityReference(*(float(values[n]) for n in ("ax", "ay", "z_rate", "period")))


DESIGN_PARAMETERS = ("sampled_design", "control_period", "saturation_governor", "governor_tau_down", "governor_tau_up",
                     "roll_rate_cap", "guidance", "guidance_gain", "derivative_filter", "estimator_noise", "design",
                     "model_motor_lag", "estimator_process")


class ControllerNode(Node):
    def __init__(self, **kwargs):
        super().__init__("controller", **kwargs)
        gf = declare_parameters(self, [ParameterSpec(
            "gains_file", "", "gain YAML giving the defaults of the <law>.<gain> parameters ('' = the paper's gains.yaml)",
            read_only=True, validate=_check_gains_file)])["gains_file"]
        specs = [
            ParameterSpec("control_law", "passive", "control law, switchable at run time", choices=tuple(LAW_IDS)),
            ParameterSpec("setpoint_timeout", 5.0, "a tick whose setpoint is this late gets zero torque (long enough "
                          "that a reference stalled for a moment does not change a lockstep run)",
                          low=1e-3, high=60.0, unit="s (wall)"),
            ParameterSpec("setpoint_discovery_timeout", 60.0, "while no setpoint publisher is matched, or none "
                          "has sent a setpoint yet, a tick waits this long instead (discovery and a reference's "
                          "start-up on a loaded machine take seconds; a lockstep run stays the same); so for the "
                          "first estimated_current with a sensing profile's current state",
                          low=1e-3, high=600.0, unit="s (wall)"),
            ParameterSpec("odometry_timeout", 1.0, "without odometry for this long, command zero torque",
                          low=1e-3, high=60.0, unit="s (wall)"),
            ParameterSpec("saturation", "clip", "the actuators' saturation the controller assumes (its allocation, "
                          "its estimator and prediction): per-motor clip (paper) or direction-preserving scale; "
                          "the simulator's saturation", choices=tuple(SATURATION_MODES), read_only=True),
            ParameterSpec("vehicle_file", "", "vehicle parameter YAML the law's model uses ('' = paper's; or a bundled name: hippo3)",
                          read_only=True, validate=vehicle_file_problem),
            ParameterSpec("sampled_design", True, "Passive/C-Passive: the sampled-data design for control_period "
                          "(docs/sampled-data-design.md); false: the law as published (continuous time)"),
            ParameterSpec("saturation_governor", True, "C-Passive, sampled-data design: the concave factor of the "
                          "pitch-attitude gain rises only while the motors have room (docs/sampled-data-design.md "
                          "§9); false: the design without it"),
            ParameterSpec("governor_tau_down", _DESIGN.governor_tau_down, "saturation governor: λ falls by Ts/τ per "
                          "saturated tick", low=1e-3, high=100.0, unit="s"),
            ParameterSpec("governor_tau_up", _DESIGN.governor_tau_up, "saturation governor: λ recovers by Ts/τ per "
                          "tick with room", low=1e-3, high=100.0, unit="s"),
            ParameterSpec("roll_rate_cap", -1.0, "sampled-data design: cap of a·Ts of the roll-rate loop "
                          "(docs §8; 0: none; -1 = the design's: 1.5 for sampled, 0.5 for robust)", low=-1.0, high=100.0),
            ParameterSpec("design", "sampled", "sampled_design: sampled (docs/sampled-data-design.md §3-§9, for the "
                          "paper's ideal scenario) or robust (§10: odometry noise, slow motors, a plant that is not "
                          "the model; what a vehicle needs)", choices=DESIGN_PRESETS),
            ParameterSpec("estimator_noise", "", "the odometry noise the controller assumes (none, good, tank, harsh or "
                          "'sp,sa_deg,sv,sr_deg'; '' = the design's: none for sampled, tank for robust); not none: "
                          "the estimator", validate=lambda v: None if v == "" else reason_of(noise_sigmas)(v)),
            ParameterSpec("estimator_process", "nominal", "with a sensing other than ideal: the process noise of "
                          "the estimator whose odometry this controller is fed (its node's estimator_process; the "
                          "design takes that filter's σ): nominal, robust or 'sa,sj,sw,swj'",
                          validate=reason_of(estimator_process)),
            ParameterSpec("model_motor_lag", [0.0, 0.0], "the motors' lag the controller assumes: spin-up and "
                          "spin-down time constants (the simulator's motor_lag, if known; robust design and "
                          "predict_ticks use it)", length=2, low=0.0, high=10.0, unit="s"),
            ParameterSpec("guidance", "", "override of the design: attitude from the line of sight (sampled) or from "
                          "the velocity command Xdot_ref - k X_e with an analytic rate (robust); '' = the design's",
                          choices=("", "line_of_sight", "velocity")),
            ParameterSpec("guidance_gain", -1.0, "override of the design: velocity guidance's cap of Q1 (0: none; "
                          "-1 = the design's: 10 for robust)", low=-1.0, high=1000.0, unit="1/s"),
            ParameterSpec("derivative_filter", -1.0, "override of the design: time constant of the command filters "
                          "of the feed-forward derivatives (0: backward differences; -1 = the design's: 0.1 s for "
                          "robust)", low=-1.0, high=10.0, unit="s"),
            ParameterSpec("predict_ticks", 0, "latency compensation: evaluate the law on the state predicted this "
                          "many periods ahead through the commands already queued (set it to the simulator's "
                          "command_delay_ticks; the reference's lookahead_ticks must be at least as large)",
                          low=0, high=100, read_only=True),
            ParameterSpec("allocation", "linear", "the allocation: linear (motor_commands are the thrusts L^-1 U) or a "
                          "thruster profile (hippocampus, a YAML file) whose curve the commands invert, the stack's "
                          "mixer (docs/hippocampus.md §7; the simulator's thrusters)", read_only=True,
                          validate=_allocation_problem),
            ParameterSpec("control_period", 0.01, "sample period the sampled-data design is made for (the "
                          "simulator's control_period)", low=1e-4, high=1.0, unit="s"),
            ParameterSpec("setpoint_buffer", 100, "setpoints kept for ticks still to come (lockstep: the reference "
                          "publishes ahead)", low=2, high=100000),
            ParameterSpec("answer_memory", 100, "ticks whose answer is kept for a repeated stamp", low=1, high=100000),
            ParameterSpec("sync", "lockstep", "when the law runs: lockstep: for the odometry of a stamp once the "
                          "setpoint of that stamp is there (the suite's simulator and reference node); any_source: on "
                          "every odometry message, the reference evaluated at its stamp from ax, ay, z_rate, period "
                          "(any odometry source, any rate, jittered stamps)", choices=SYNC_MODES, read_only=True),
            ParameterSpec("frame_convention", "ned_frd", "frames of odometry, setpoint and wrench_setpoint: ned_frd "
                          "(world NED, body FRD, the core's) or enu_flu (REP-103: world ENU, body FLU, converted)",
                          choices=frames.CONVENTIONS, read_only=True),
            ParameterSpec("reference_time_origin", "stamp", "any_source: reference time of an odometry stamp: stamp "
                          "(t = the stamp, as the reference node on sim time) or first_odometry (t = 0 at the first "
                          "valid odometry, for a source stamped with wall-clock time)", choices=TIME_ORIGINS,
                          read_only=True),
            ParameterSpec("future_tolerance", 3, "odometry stamped more than this many control periods ahead of the "
                          "node's clock (/clock with use_sim_time), or of the last tick when that is later, is "
                          "rejected: zero torque, a warning, a count; it never becomes the last tick (setpoints: this "
                          "plus setpoint_buffer periods)", low=0, high=100000, read_only=True),
            ParameterSpec("restart_after", 5, "this many odometry stamps in a row older than the last tick (a source "
                          "on a new time base: a restarted simulator, a replay) make the controller start over on "
                          "them, as a clock that jumps back does", low=1, high=100000, read_only=True),
            ParameterSpec("min_interval", 0.5, "any_source: odometry less than this many control periods after the "
                          "last evaluated tick is answered with the last command instead of evaluated (a difference "
                          "over a short interval amplifies noise; a faster source is decimated)", low=0.0, high=1.0),
            LAZY_PUBLISHERS,
        ] + reference_parameters() + gain_parameters(gf) + sensing_parameters()
        p = declare_parameters(self, specs, validate=self._validate, apply=self._apply)
        self._values = dict(p)
        vehicle = load_vehicle(p["vehicle_file"] or None)
        self._ctrl = Controller(p["control_law"], gains=table_from_params(p["control_law"], p), vehicle=vehicle,
                                sample_period=p["control_period"], design=_design(p, vehicle),
                                predict_ticks=int(p["predict_ticks"]), allocation=p["allocation"],
                                saturation=p["saturation"])
        self._any_source = p["sync"] == "any_source"
        self._lazy = bool(p["lazy_publishers"])
        self._convention = p["frame_convention"]
        self._converts = self._convention != "ned_frd"
        self._body_frame = frames.body_frame_id(self.get_namespace(), self._convention)
        self._reference = _reference(p)
        self._trajectory = trajectory_of(p)
        self._ref_buf = np.empty(9)
        self._first_odometry = p["reference_time_origin"] == "first_odometry"
        self._origin_ns = None if self._first_odometry else 0
        self._last_eval = None          # any_source: (torque, wrench, state) of the last evaluated tick
        self._reference_warned = False
        self._frames_warned = False
        self._frames_checked = False
        self._pending_switch = None
        self._pending_design = None
        self._period_warned = False
        self._yaw = YawUnwrapper()
        self._odom = {}              # stamp ns -> (state, wall time)
        self._setpoints = OrderedDict()  # stamp ns -> [X_ref, Ẋ_ref, Ẍ_ref] (9,), or the reason it was rejected
        # with an estimator's current state (a sensing profile's estimator_current_walk > 0) the model is in
        # the estimated water: stamp ns -> v̂_c (3,) NED, each tick waits for its own (docs/currents.md §3)
        self._in_current = profile_from_params(p).estimator_current_walk > 0
        self._currents = OrderedDict()
        self._current = None             # the newest valid v̂_c (any_source; a tick whose own never came)
        self._current_warned = False
        self._current_seen = False       # before the first v̂_c a tick waits setpoint_discovery_timeout for it
        self._current_given_up = False   # none came within it: still water until one comes
        self.missing_currents = 0
        self._answers = OrderedDict()   # stamp ns -> (torque (4,), wrench (4,) or None) already published
        self._last_stamp = None      # stamp of the last tick the law ran for (the time guard's reference)
        self._guard = StampGuard(self._ctrl.period_ns, int(p["future_tolerance"]), int(p["restart_after"]))
        self._clock = self.get_clock()
        self._last_odom_wall = None
        self._odom_stale_sent = False
        self._setpoint_warned = False
        self._setpoint_unmatched_at = -math.inf     # the watchdog's last sight of no setpoint publisher
        self._setpoint_seen = False                 # a setpoint has come (before it, a tick waits for discovery)
        self.ticks = 0
        self.invalid_inputs = 0
        self.future_stamps = 0
        self.restarts = 0
        self.compute_times = []
        self._pub_cmd = self.create_publisher(MotorCommands, "motor_commands", PUBLISHED)
        self._pub_wrench = self.create_publisher(WrenchStamped, "wrench_setpoint", PUBLISHED)
        self._pub_state = self.create_publisher(ControllerState, "controller_state", PUBLISHED)
        # the HippoCampus stack's interface (docs/hippocampus.md §8): its mixer's inputs
        if ActuatorSetpoint is not None:
            self._pub_thrust = self.create_publisher(ActuatorSetpoint, "thrust_setpoint", PUBLISHED)
            self._pub_torque_sp = self.create_publisher(ActuatorSetpoint, "torque_setpoint", PUBLISHED)
            # and its mixer's output, the vehicle's thruster interface: the saturated commands / T̄
            self._pub_thruster = self.create_publisher(ActuatorControls, "thruster_command", PUBLISHED)
        else:
            self._pub_thrust = self._pub_torque_sp = self._pub_thruster = None
            self.get_logger().info("hippo_control_msgs is not installed: no thrust_setpoint / torque_setpoint / "
                                   "thruster_command (the HippoCampus stack's interface, docs/hippocampus.md §8)")
        # messages filled in place and published (publish serialises at once): no constructors per tick
        self._cmd_writer = MotorCommandsWriter()
        self._wrench_writer = WrenchWriter(self._body_frame)
        self._state_writer = ControllerStateWriter()
        self._setpoint_writer = ActuatorSetpointWriter(self._body_frame)
        self._thruster_writer = ActuatorControlsWriter()
        # raw: the messages of the tick are read from their CDR bytes (hippo_ros.cdr; docs/reliability.md §4)
        self.create_subscription(Odometry, "odometry", self._on_odometry, RELIABLE, raw=True)
        # volatile, so any reliable publisher matches (a transient-local subscription would refuse a volatile
        # one); a setpoint lost before this subscription matched is published again when the simulator
        # retransmits its tick (the reference node answers a repeated /clock)
        sub = self.create_subscription(TrajectorySetpoint, "setpoint", self._on_setpoint, RELIABLE, raw=True)
        self._setpoint_sub = sub
        if self._in_current:
            self.create_subscription(Vector3Stamped, "estimated_current", self._on_current, RELIABLE)
        self.paths, self.rejected_paths = 0, 0      # trajectory 'path': the Path received, as the reference node
        self.create_subscription(Path, "path", self._on_path, RELIABLE)
        self.create_timer(0.05, self._watchdog, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._jump_handle = watch_clock(self._clock, self._guard.tolerance_ns or self._ctrl.period_ns,
                                        self._on_time_jump)
        self.get_logger().info(f"control law: {self._ctrl.law}"
                               + (f" (sampled-data design, Ts = {p['control_period']:g} s)" if self._ctrl.sampled_design
                                  else " (as published)")
                               + (f"; sync {p['sync']}" if self._any_source else "")
                               + (f"; frames {self._convention}" if self._converts else ""))

    @property
    def law(self) -> str:
        return self._ctrl.law

    @property
    def controller(self) -> Controller:
        return self._ctrl

    @property
    def reference(self) -> InfinityReference:
        """The infinity curve of ax, ay, z_rate, period as set (the trajectory's when it is ``infinity``)."""
        return self._reference

    @property
    def trajectory(self) -> Trajectory:
        """any_source: the trajectory the law samples (trajectory, trajectory_params and ax.. as set)."""
        return self._trajectory

    @property
    def frames_mismatch(self) -> bool:
        """It warned that the odometry's frame ids name the other frame convention."""
        return self._frames_warned

    @property
    def reference_mismatch(self) -> bool:
        """any_source: it warned that a setpoint that arrived is not its own curve."""
        return self._reference_warned

    # ---- parameters ------------------------------------------------------------------------
    def _validate(self, values):
        """Cross-parameter checks of a change (each gain is already checked entry by entry)."""
        try:
            _design(values).validate()
            _reference(values)
            trajectory_of(values)
        except (TrajectoryError, ValueError, OSError) as exc:
            return str(exc)
        return None

    def _apply(self, changes):
        """Apply accepted changes; a law, gain or design change takes effect on the next tick."""
        self._values.update(changes)
        v = self._values
        law = v["control_law"]
        self._lazy = bool(v["lazy_publishers"])
        if any(k in changes for k in DESIGN_PARAMETERS) or (any(k in changes for k in REFERENCE_NAMES)
                                                             and not profile_from_params(v).ideal):
            self._pending_design = (float(v["control_period"]), _design(v))
        if any(k in changes for k in REFERENCE_NAMES):
            self._reference = _reference(v)        # any_source: the next tick samples the new curve
            self._trajectory = trajectory_of(v)
            self._reference_warned = False
        if "control_law" in changes or any(k.startswith(law + ".") for k in changes):
            self._pending_switch = (law, table_from_params(law, v), "control_law" in changes and law != self._ctrl.law)

    # ---- time ------------------------------------------------------------------------------
    def _clock_now(self):
        return clock_ns(self._clock)

    def _on_time_jump(self, what):
        """The node's clock jumped back (a /clock that restarted) or ROS time was switched: a new time base."""
        if self._last_stamp is not None or self._answers or self._odom:
            self._restart(f"{what} (now t = {self._clock.now().nanoseconds / 1e9:.4f} s)")

    def _restart(self, why):
        """Start over on a new time base: the controller's state (``Controller.restart``), the answers,
        the waiting ticks, the yaw history and (first_odometry) the reference's time origin; setpoints
        stamped beyond what the new time can ask for are dropped. One warning per restart."""
        self.restarts += 1
        self.get_logger().warning(f"{why}: a new time base; the controller starts over (derivative memory, "
                                  f"estimate and tick memory reset; restart {self.restarts})")
        self._ctrl.restart()
        self._answers.clear()
        self._odom.clear()
        self._currents.clear()
        self._yaw.reset()
        self._last_stamp, self._last_eval = None, None
        self._guard.reset()
        if self._first_odometry:
            self._origin_ns = None
        now = self._clock_now()
        if now is not None:
            horizon = now + self._setpoint_allowance_ns()
            for ns in [k for k in self._setpoints if k > horizon]:
                del self._setpoints[ns]

    def _setpoint_allowance_ns(self):
        """How far ahead of the clock a setpoint may be stamped: the future tolerance plus the setpoint
        buffer (the reference publishes ahead; a setpoint further ahead could not be kept anyway)."""
        return self._guard.tolerance_ns + int(self._values["setpoint_buffer"]) * self._ctrl.period_ns

    # ---- inputs ----------------------------------------------------------------------------
    def _unreadable(self, what, exc):
        self.invalid_inputs += 1
        self.get_logger().warning(f"a {what} message that cannot be read ({exc}); ignored", throttle_duration_sec=1.0)

    def _on_odometry(self, data):
        try:
            ns, frame_id, child_frame_id, values = read_odometry(data, frames=not self._frames_checked)
        except CdrError as exc:
            self._unreadable("nav_msgs/Odometry", exc)
            return
        self._last_odom_wall = time.monotonic()
        self._odom_stale_sent = False
        answer = self._answers.get(ns)
        if answer is not None:
            self._publish_answer(ns, *answer)               # a repeated tick: the same answer
            return
        problem = odometry_problem(values)
        if problem:                          # (one from the future is not remembered: it may yet be due)
            future = self._guard.is_future(ns, self._last_stamp, self._clock_now)
            self.future_stamps += future
            self._refuse(ns, f"odometry at t = {ns / 1e9:.4f} s is {problem}; it does not reach the control law",
                         remember=not future)
            return
        verdict = self._guard.check(ns, self._last_stamp, self._clock_now)
        if verdict == FUTURE:
            self.future_stamps += 1
            self._refuse(ns, f"odometry stamped t = {ns / 1e9:.4f} s is more than future_tolerance = "
                             f"{self._guard.future_ticks} periods ahead of the clock ({self._clock_reading()}); "
                             f"{self.future_stamps} such so far", remember=False)
            return
        if verdict == RESTART:
            self._restart(f"{self._guard.restart_ticks} odometry stamps in a row older than the last tick "
                          f"(now t = {ns / 1e9:.4f} s)")
        elif verdict == STALE:
            self._refuse(ns, f"odometry at t = {ns / 1e9:.4f} s is older than the last tick evaluated "
                             f"({self._last_stamp / 1e9:.4f} s)")
            return
        if not self._frames_checked:                # a source's frame ids: looked at on its first valid odometry
            self._frames_checked = True
            self._check_frames(frame_id, child_frame_id)
        if self._converts:
            values = frames.to_core_odometry(values, self._convention)
        x = state_from_values(values, self._yaw)
        if self._any_source:
            self._tick_any_source(ns, x)
            return
        if ns not in self._odom:          # a retransmission keeps the first arrival time
            self._odom[ns] = (x, time.monotonic())
        self._try(ns)

    def _clock_reading(self):
        now = self._clock_now()
        return "no clock yet" if now is None else f"t = {now / 1e9:.4f} s"

    def _refuse(self, ns, why, remember=True):
        """Zero torque for tick ns, with the reason (a warning, throttled) and a count; ``remember``: a
        repeat of the stamp gets the same answer (not for a stamp from the future, which may yet be due)."""
        self.invalid_inputs += 1
        self.get_logger().warning(f"{why}: commanding zero torque", throttle_duration_sec=1.0)
        self._command(ns, None, remember=remember)

    def _check_frames(self, frame_id, child_frame_id):
        """Warn once when the odometry's frame ids name the other convention: 'ned'/'frd' with enu_flu;
        'enu'/'flu', or REP-103's plain 'map' / 'base_link', with ned_frd."""
        world, body = frame_id.lower(), child_frame_id.lower()
        ids = f"{world} {body}"
        if self._convention == "enu_flu":
            other, seen = "ned_frd", "ned" in ids or "frd" in ids
        else:
            other = "enu_flu"
            seen = "enu" in ids or "flu" in ids or world.split("/")[-1] == "map" or body.split("/")[-1] == "base_link"
        if seen:
            self._frames_warned = True
            self.get_logger().warning(f"odometry frames '{frame_id}' -> '{child_frame_id}' look like "
                                      f"{other}, but frame_convention is {self._convention}")

    def _on_setpoint(self, data):
        try:
            ns, values = read_setpoint(data)
        except CdrError as exc:
            self._unreadable("hippo_msgs/TrajectorySetpoint", exc)
            return
        finite = all(map(math.isfinite, values))
        if self._any_source:
            if finite:
                pos = np.array(values)
                if self._converts:
                    pos = np.array(frames.to_core_setpoint(pos, self._convention))
                self._compare_setpoint(ns, pos)
            return
        if self._guard.is_future(ns, self._last_stamp, self._clock_now, self._setpoint_allowance_ns()):
            self.future_stamps += 1
            self.get_logger().warning(f"setpoint stamped t = {ns / 1e9:.4f} s is further ahead of the clock "
                                      f"({self._clock_reading()}) than the reference may publish (future_tolerance + "
                                      f"setpoint_buffer periods); ignored", throttle_duration_sec=1.0)
            return
        self._setpoint_seen = True
        if not finite:
            self.invalid_inputs += 1
            reason = f"setpoint at t = {ns / 1e9:.4f} s is not finite"
            self.get_logger().warning(f"{reason}; its tick gets zero torque", throttle_duration_sec=1.0)
            entry = reason                               # the tick of this stamp is answered with zero torque
        else:
            entry = frames.to_core_setpoint(values, self._convention) if self._converts else values
        sp = self._setpoints
        sp[ns] = entry                                   # the last word on a stamp counts
        sp.move_to_end(ns)
        cap = int(self._values["setpoint_buffer"])
        while len(sp) > cap:                             # the oldest arrivals go first (a previous time base's)
            sp.popitem(last=False)
        self._try(ns)

    def _on_current(self, msg):
        """The estimator's v̂_c of a tick (geometry_msgs/Vector3Stamped, map_ned, m/s). Not finite: a warning
        and a count, and its tick takes the last valid one at once (a known-bad input does not stall it)."""
        ns = ns_from_stamp(msg.header.stamp)
        vc = (msg.vector.x, msg.vector.y, msg.vector.z)
        self._current_seen, self._current_given_up = True, False
        if all(map(math.isfinite, vc)):
            self._current = vc
        else:
            self.invalid_inputs += 1
            self.get_logger().warning(f"estimated_current at t = {ns / 1e9:.4f} s is not finite; the tick takes "
                                      f"the last valid one", throttle_duration_sec=1.0)
            vc = self._current
        if self._any_source:
            return
        self._currents[ns] = vc
        while len(self._currents) > int(self._values["setpoint_buffer"]):
            self._currents.popitem(last=False)
        self._try(ns)

    def _try(self, ns):
        """Evaluate tick ns once its odometry and the setpoint it needs (for t_ns, or for the predicted
        time t_ns + predict_ticks·Ts) are both there; called on every arrival of either. A tick whose
        setpoint was rejected is answered at once with zero torque."""
        if not self._odom:
            return
        ahead = self._ctrl.predict_ticks * self._ctrl.period_ns
        for k in list(self._odom):
            if k not in self._odom:
                continue
            sp = self._setpoints.get(k + ahead)
            if sp is None or (self._in_current and not self._current_given_up and k not in self._currents):
                continue
            self._evaluate(k, sp, self._currents.pop(k, None))

    def _evaluate(self, k, sp, current):
        """Tick k with its setpoint ``sp`` (or the reason it was rejected) and, in a current, v̂_c."""
        x, _ = self._odom.pop(k)
        if isinstance(sp, str):
            self.invalid_inputs += 1
            self.get_logger().warning(f"tick t = {k / 1e9:.4f} s: {sp}: commanding zero torque",
                                      throttle_duration_sec=1.0)
            self._command(k, None)
        else:
            self._command(k, x, sp, current=current)
        for old in [j for j in self._odom if j < k]:
            del self._odom[old]
        for old in [j for j in self._currents if j < k]:
            del self._currents[old]

    # ---- any_source -------------------------------------------------------------------------
    def _on_path(self, msg):
        """trajectory 'path': the received Path becomes the trajectory the law samples (the reference node's
        builder, so both hold the same); a bad one is warned about and the last valid one kept."""
        if self._values["trajectory"] != "path":
            return
        try:
            self._trajectory = trajectory_from_path(msg, self._values["trajectory_params"])
        except TrajectoryError as exc:
            self.rejected_paths += 1
            self.get_logger().warning(f"{exc}; the trajectory in use is kept")
            return
        self.paths += 1
        self._reference_warned = False

    def _sample_reference(self, t_ns):
        """[X_ref, Ẋ_ref, Ẍ_ref] (9,) at reference time t_ns (the reference node's kernel and float time)."""
        trajectory_reference(t_ns / 1e9, self._trajectory.description, self._ref_buf)
        return self._ref_buf.copy()

    def _compare_setpoint(self, ns, pos):
        """any_source: a setpoint that arrives anyway must be the controller's own curve (warned once)."""
        if self._reference_warned or self._origin_ns is None:
            return
        own = self._sample_reference(ns - self._origin_ns)
        if np.max(np.abs(own[0:3] - pos[0:3])) > 1e-6:
            self._reference_warned = True
            self.get_logger().warning(
                f"setpoint at t = {ns / 1e9:.4f} s is {pos[0:3].round(4).tolist()}, the controller's own reference "
                f"(trajectory, trajectory_params, ax, ay, z_rate, period) gives {own[0:3].round(4).tolist()}: give both nodes the same parameters")

    def _tick_any_source(self, ns, x):
        """Evaluate the law for the odometry of stamp ns with the reference at that stamp (or at
        stamp + predict_ticks·Ts); hold the last command for a tick too close to the last one."""
        if self._origin_ns is None:
            self._origin_ns = ns                    # reference_time_origin = first_odometry
            self.get_logger().info(f"reference time 0 = odometry stamp {ns / 1e9:.6f} s")
        t_ns = ns - self._origin_ns
        last = self._ctrl.last_tick_ns
        if (last is not None and self._last_eval is not None and t_ns > last
                and t_ns - last < float(self._values["min_interval"]) * self._ctrl.period_ns):
            self._command(ns, None, hold=True)
            return
        x_ref = self._sample_reference(t_ns + self._ctrl.predict_ticks * self._ctrl.period_ns)
        self._command(ns, x, x_ref, t_ns=t_ns, current=self._current if self._in_current else None)

    # ---- the tick --------------------------------------------------------------------------
    def _apply_switch(self):
        law, table, changed_law = self._pending_switch
        self._pending_switch = None
        self._ctrl.set_law(law, table, reset=changed_law)
        self.get_logger().info(f"control law {'switched to' if changed_law else 'gains updated for'} {law}"
                               + (" (derivative memory reset)" if changed_law else ""))

    def _command(self, ns, x, x_ref=None, t_ns=None, hold=False, remember=True, current=None):
        """Evaluate the law for the tick ``ns`` (or command zero torque when x is None; or, with ``hold``,
        repeat the last evaluated answer), publish the command first (it is on the lockstep's critical
        path), then the wrench and the diagnostics. ``t_ns``: the law's time of the tick (any_source:
        the stamp less the reference time origin; default the stamp)."""
        if hold:
            torque, wrench, state = self._last_eval
            self._publish(ns, torque, wrench, state, held=True)
            return
        if self._pending_switch is not None:
            self._apply_switch()
        if self._pending_design is not None:
            ts, design = self._pending_design
            self._pending_design = None
            self._ctrl.configure(ts, design, self._ctrl.predict_ticks)
            self._guard.configure(self._ctrl.period_ns, self._guard.future_ticks, self._guard.restart_ticks)
            self.get_logger().info(f"sampled-data design {design.describe()}, Ts = {ts:g} s")
        out = None
        dt = 0.0
        torque = _ZERO4
        if x is not None:
            t_law = ns if t_ns is None else t_ns
            self._check_period(t_law)
            t0 = time.perf_counter()
            try:
                out = self._ctrl.step(t_law, x, x_ref, current)
            except StaleTick as exc:
                self.invalid_inputs += 1
                self.get_logger().warning(f"{exc}: commanding zero torque", throttle_duration_sec=1.0)
            dt = time.perf_counter() - t0
            if out is not None:
                torque = out.torque
                self.compute_times.append(dt)
                self._last_stamp = ns
        state = self._publish(ns, torque, None if out is None else out.wrench, out, dt, remember=remember)
        if out is not None and self._any_source:
            self._last_eval = (torque, out.wrench, state)

    def _check_period(self, t_law):
        """Warn once when the ticks do not come at the period the sampled-data design is made for
        (lockstep: any difference; any_source: slower than 1.5 periods, jitter being expected)."""
        last = self._ctrl.last_tick_ns
        if not self._ctrl.sampled_design or last is None or self._period_warned or t_law <= last:
            return
        gap = (t_law - last) / 1e9
        period = self._values["control_period"]
        if self._any_source:
            if gap > 1.5 * period:
                self._period_warned = True
                self.get_logger().warning(
                    f"odometry came {gap:g} s after the last tick but the sampled-data design is made for "
                    f"control_period = {period:g} s: set control_period to the source's period (or odometry was lost)")
        elif abs(gap - period) > 1e-6:
            self._period_warned = True
            self.get_logger().warning(
                f"ticks come every {gap:g} s but the sampled-data design is made for "
                f"control_period = {period:g} s: set control_period to the simulator's")

    def _publish_answer(self, ns, torque, wrench):
        """Publish the command and the wrench of tick ns (the wrench only while somebody subscribes)."""
        self._pub_cmd.publish(self._cmd_writer.pack(ns, torque))
        if wanted(self._pub_wrench, self._lazy):
            self._pub_wrench.publish(self._wrench_message(ns, wrench))
        if self._pub_thrust is not None and (wanted(self._pub_thrust, self._lazy) or
                                             wanted(self._pub_torque_sp, self._lazy)):
            thrust_sp, torque_sp = self._stack_setpoints(ns, wrench)
            self._pub_thrust.publish(thrust_sp)
            self._pub_torque_sp.publish(torque_sp)
        if self._pub_thruster is not None and wanted(self._pub_thruster, self._lazy):
            self._pub_thruster.publish(self._thruster_command(ns, torque))

    def _thruster_command(self, ns, torque):
        """The stack's ActuatorControls of tick ns (CDR bytes): channels 0-3 (the model's motors 1-4) the
        command saturated as the controller assumes the actuators do, over the motor limit, in [−1, 1];
        4-7 zero."""
        P = self._ctrl.packed_vehicle
        sat = np.empty(4)
        saturate(np.asarray(torque, dtype=float), P, SATURATION_MODES[self._values["saturation"]], sat)
        return self._thruster_writer.pack(ns, [min(1.0, max(-1.0, float(v) / P[P_TMAX])) for v in sat] + [0.0] * 4)

    def _publish(self, ns, torque, wrench, out=None, dt=0.0, held=False, remember=True):
        """Publish (and remember) the answer to tick ns: the command, the wrench (zero when None), the
        diagnostics (with ``held``: ``out`` is the state of the last evaluated tick, restamped); the
        wrench and the diagnostics only while somebody subscribes (lazy publishers, docs/reliability.md
        §3). Returns the tick's state (law, the 32 numbers of ControllerState, saturating, valid)."""
        self._publish_answer(ns, torque, wrench)
        if remember:
            self._remember(ns, torque, wrench)
        self.ticks += 1
        if held:
            if out is not None and wanted(self._pub_state, self._lazy):
                self._pub_state.publish(self._state_writer.pack(ns, *out, 0.0))
            return out
        if out is None:
            state = (self._ctrl.law, np.concatenate([_NAN4, _NAN8, _NAN8, _ZERO4, torque, _ZERO4]), False, False)
        else:
            state = (self._ctrl.law, np.concatenate([out.storage, out.gains, out.outputs, out.wrench, torque,
                                                     out.torque_sat]), out.saturated, True)
        if wanted(self._pub_state, self._lazy):
            self._pub_state.publish(self._state_writer.pack(ns, *state, dt))
        return state

    def _wrench_message(self, ns, wrench):
        """The requested wrench U = [f, τ_roll, τ_pitch, τ_yaw] (before saturation; zero when None) as the
        CDR bytes of a body-frame WrenchStamped in the frame convention."""
        force, torque = frames.wrench_from_core(_ZERO4 if wrench is None else wrench, self._convention)
        return self._wrench_writer.pack(ns, (*force, *torque))

    def _stack_setpoints(self, ns, wrench):
        """The wrench as the HippoCampus stack's mixer inputs (docs/hippocampus.md §8): thrust_setpoint
        x = f [N]; torque_setpoint in the mixer's units (N of motor thrust: τ_roll/C_d, τ_pitch/h_a,
        τ_yaw/h_a, so the stack's ±0.25 mixer rows give L⁻¹U), both in the body frame of the convention,
        as the CDR bytes of two ActuatorSetpoint."""
        U = _ZERO4 if wrench is None else wrench
        P = self._ctrl.packed_vehicle
        force, torque = frames.wrench_from_core((U[0], U[1] / P[P_CD], U[2] / P[P_HA], U[3] / P[P_HA]),
                                                self._convention)
        return self._setpoint_writer.pack(ns, force), self._setpoint_writer.pack(ns, torque)

    def _remember(self, ns, torque, wrench):
        """The one record of answered ticks: a repeated stamp gets this answer, whatever path made it."""
        self._answers[ns] = (torque, wrench)
        self._answers.move_to_end(ns)
        while len(self._answers) > int(self._values["answer_memory"]):
            self._answers.popitem(last=False)

    def _watchdog(self):
        now = time.monotonic()
        timeout = float(self._values["setpoint_timeout"])
        matched = None                         # (asked of the graph only when a tick is late)
        ahead = self._ctrl.predict_ticks * self._ctrl.period_ns
        for ns, (_, since) in list(self._odom.items()):
            if ns not in self._odom:           # (an older tick, dropped by a newer one answered here)
                continue
            if self._in_current and self._setpoints.get(ns + ahead) is not None:
                # its setpoint is there, the estimator's v̂_c of the tick is not: the newest one known after
                # setpoint_timeout (before the first one: setpoint_discovery_timeout, then still water
                # without waiting until one comes: an estimator without the current state publishes none)
                wait = timeout if self._current_seen else float(self._values["setpoint_discovery_timeout"])
                if now - since <= wait:
                    continue
                self.missing_currents += 1
                if not self._current_seen:
                    self._current_given_up = True
                    self.get_logger().warning(f"no estimated_current within {wait:g} s (an estimator without the "
                                              f"current state?): the model stays in still water until one comes")
                elif not self._current_warned:
                    self._current_warned = True
                    self.get_logger().warning(f"no estimated_current for t = {ns / 1e9:.4f} s within {timeout:g} s: "
                                              f"the tick takes the newest one known ({self._current})")
                self._evaluate(ns, self._setpoints[ns + ahead], self._current)
                continue
            if now - since > timeout:
                if matched is None:
                    # writers matched to this reader (DDS endpoint matching), not the graph's count of
                    # publishers on the topic: the graph learns of a publisher before the endpoints match,
                    # and a setpoint published in between is not delivered (a first lockstep run on a
                    # loaded machine lost 29 s of setpoints so; docs/reliability.md)
                    matched = self._setpoint_sub.get_publisher_count() > 0
                    if not matched:
                        self._setpoint_unmatched_at = now
                # before the first setpoint a matched writer may still be starting (a reference busy in its
                # start-up, or a ghost of a reference that has just gone): the discovery wait too
                discovering = not matched or not self._setpoint_seen
                if discovering and now - since <= float(self._values["setpoint_discovery_timeout"]):
                    continue
                if matched and now - self._setpoint_unmatched_at <= timeout:
                    continue                   # just matched: the tick's setpoint is on its way
                del self._odom[ns]
                if not self._setpoint_warned:
                    self._setpoint_warned = True
                    self.get_logger().warning(f"no setpoint for t = {ns / 1e9:.4f} s within "
                                              f"{timeout:g} s: commanding zero torque")
                self.invalid_inputs += 1
                self._command(ns, None)
        odom_timeout = float(self._values["odometry_timeout"])
        # (not while a tick waits for its setpoint: a lockstep simulator is then waiting for this node)
        if (self._last_odom_wall is not None and not self._odom_stale_sent and not self._odom
                and now - self._last_odom_wall > odom_timeout):
            self._odom_stale_sent = True
            self.get_logger().warning(f"no odometry for {odom_timeout:g} s: commanding zero torque")
            if self._answers:
                # stamped with the last tick answered: a lockstep simulator (stalled, not dead) ignores it
                # when it resumes at the next tick; a realtime one applies the latest command, this zero
                # (before any tick was answered nothing was commanded: nothing to cancel)
                self._publish_answer(next(reversed(self._answers)), _ZERO4, None)


def main(args=None):
    raise SystemExit(run_node(ControllerNode, args))


if __name__ == "__main__":
    main()
