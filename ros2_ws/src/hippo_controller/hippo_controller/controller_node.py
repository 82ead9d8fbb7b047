"""Controller node: runs one of the laws of ``hippo_core.laws`` on every tick.

Subscribes ``odometry`` (nav_msgs/Odometry) and ``setpoint`` (hippo_msgs/TrajectorySetpoint);
publishes ``motor_commands`` (the requested motor torques L⁻¹U, before saturation) and
``controller_state`` (diagnostics). A tick is the odometry of one stamp: the law is evaluated once
the setpoint with the same stamp is there too, at t = the stamp (sim time), so the result does not
depend on the order in which the two arrive. A repeated odometry stamp (a lockstep retransmission)
is answered with the command already computed for it.

Parameters: ``control_law`` ∈ {pd, passive, concave_passive, concave_pd}, switchable at run time;
the gains of every law as ``<law>.<gain>`` double arrays, settable at run time and validated
(defaults from ``gains_file``, else ``gains.yaml``: the paper's; a constant gain is one value per
channel, a concave factor four: k_min, k_max, beta, eta).

Law hand-over: a switch takes effect on the next tick, and the derivative memory (the stored
samples of ν_f2, Θ_d, ω_f) is *reset*, so the new law's first derivatives are 0, exactly as at
t = 0; the samples of the old law's internal signals mean nothing to the new one.

Bad input: odometry with a non-finite value or a zero quaternion never reaches the law (that tick
gets zero torque, a warning, and counts in ``invalid_inputs``); a tick whose setpoint does not come
within ``setpoint_timeout`` (wall) gets zero torque with one warning; when odometry stops for longer
than ``odometry_timeout`` the node commands zero torque once and warns once. Every tick answered,
by the law or with zero torque, is remembered (``answer_memory`` ticks), so a repeated stamp gets
the same answer again whatever path produced it; a stamp older than the last one the law ran for
gets zero torque (its derivatives would go back in time).

Parameters follow the ros2/demos pattern: the on-set callback validates (ranges, every law's gain
table, active or not, entry by entry), the post-set callback applies; a switch or a new design
takes effect on the next tick. The science is ``hippo_core.controller.Controller`` (the one
controller step the headless loop runs too); this node converts messages and handles parameters
and time.
"""
from __future__ import annotations

import math
import time
from collections import OrderedDict

import numpy as np
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from hippo_core.controller import Controller, StaleTick
from hippo_core.conventions import YawUnwrapper, odometry_problem, odometry_values, state_from_odometry
from hippo_core.design import SampledDesign, design_for, noise_sigmas
from hippo_core.gains import (CHANNELS, GainError, channel_spec, channel_values, default_gain_table, gain_table,
                              is_concave_channel, load_gains)
from hippo_core.laws import LAW_IDS
from hippo_core.params import load_vehicle, vehicle_file_problem
from hippo_msgs.msg import ControllerState, MotorCommands, TrajectorySetpoint
from hippo_ros.common import (PUBLISHED, RELIABLE, ParameterSpec, declare_parameters, f64_sequence, ns_from_stamp,
                              run_node, stamp_from_ns)

_DESIGN = SampledDesign()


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


def _design(values) -> SampledDesign:
    d = design_for(not values["sampled_design"], values["saturation_governor"])
    if not d.enabled:
        return d
    return SampledDesign(rate_cap=values["roll_rate_cap"], governor=d.governor,
                         governor_tau_down=values["governor_tau_down"], governor_tau_up=values["governor_tau_up"],
                         guidance=values["guidance"], guidance_gain=values["guidance_gain"],
                         derivative_filter=values["derivative_filter"],
                         estimator_noise=noise_sigmas(values["estimator_noise"]))


def _check_noise(text):
    try:
        noise_sigmas(text)
    except ValueError as exc:
        return str(exc)
    return None


DESIGN_PARAMETERS = ("sampled_design", "control_period", "saturation_governor", "governor_tau_down", "governor_tau_up",
                     "roll_rate_cap", "guidance", "guidance_gain", "derivative_filter", "estimator_noise")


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
            ParameterSpec("odometry_timeout", 1.0, "without odometry for this long, command zero torque",
                          low=1e-3, high=60.0, unit="s (wall)"),
            ParameterSpec("vehicle_file", "", "vehicle parameter YAML the law's model uses ('' = paper's)",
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
            ParameterSpec("roll_rate_cap", _DESIGN.rate_cap, "sampled-data design: cap of a·Ts of the roll-rate loop "
                          "(docs §8; 0: none)", low=0.0, high=100.0),
            ParameterSpec("guidance", _DESIGN.guidance, "sampled-data design, experimental (docs §10): attitude from the "
                          "line of sight, or from the velocity command Xdot_ref - k X_e with an analytic rate",
                          choices=("line_of_sight", "velocity")),
            ParameterSpec("guidance_gain", _DESIGN.guidance_gain, "velocity guidance: cap of Q1 in the velocity command "
                          "(0: none)", low=0.0, high=1000.0, unit="1/s"),
            ParameterSpec("derivative_filter", _DESIGN.derivative_filter, "sampled-data design, experimental: time "
                          "constant of the command filters of the feed-forward derivatives (0: backward differences)",
                          low=0.0, high=10.0, unit="s"),
            ParameterSpec("estimator_noise", "none", "sampled-data design, experimental: the odometry noise the "
                          "controller assumes (none, good, tank, harsh or 'sp,sa_deg,sv,sr_deg'); not none: the "
                          "kinematic Kalman filter of position and attitude", validate=_check_noise),
            ParameterSpec("predict_ticks", 0, "latency compensation: evaluate the law on the state predicted this "
                          "many periods ahead through the commands already queued (set it to the simulator's "
                          "command_delay_ticks; the reference's lookahead_ticks must be at least as large)",
                          low=0, high=100, read_only=True),
            ParameterSpec("control_period", 0.01, "sample period the sampled-data design is made for (the "
                          "simulator's control_period)", low=1e-4, high=1.0, unit="s"),
            ParameterSpec("setpoint_buffer", 100, "setpoints kept for ticks still to come (lockstep: the reference "
                          "publishes ahead)", low=2, high=100000),
            ParameterSpec("answer_memory", 100, "ticks whose answer is kept for a repeated stamp", low=1, high=100000),
        ] + gain_parameters(gf)
        p = declare_parameters(self, specs, validate=self._validate, apply=self._apply)
        self._values = dict(p)
        self._ctrl = Controller(p["control_law"], gains=table_from_params(p["control_law"], p),
                                vehicle=load_vehicle(p["vehicle_file"] or None),
                                sample_period=p["control_period"], design=_design(p),
                                predict_ticks=int(p["predict_ticks"]))
        self._pending_switch = None
        self._pending_design = None
        self._period_warned = False
        self._yaw = YawUnwrapper()
        self._odom = {}              # stamp ns -> (state, wall time)
        self._setpoints = {}         # stamp ns -> position, velocity, acceleration (9,)
        self._answers = OrderedDict()   # stamp ns -> MotorCommands already published (any path)
        self._last_law_ns = None
        self._last_odom_wall = None
        self._odom_stale_sent = False
        self._setpoint_warned = False
        self.ticks = 0
        self.invalid_inputs = 0
        self.compute_times = []
        self._pub_cmd = self.create_publisher(MotorCommands, "motor_commands", PUBLISHED)
        self._pub_state = self.create_publisher(ControllerState, "controller_state", PUBLISHED)
        self.create_subscription(Odometry, "odometry", self._on_odometry, RELIABLE)
        self.create_subscription(TrajectorySetpoint, "setpoint", self._on_setpoint, RELIABLE)
        self.create_timer(0.05, self._watchdog, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f"control law: {self._ctrl.law}"
                               + (f" (sampled-data design, Ts = {p['control_period']:g} s)" if self._ctrl.sampled_design
                                  else " (as published)"))

    @property
    def law(self) -> str:
        return self._ctrl.law

    @property
    def controller(self) -> Controller:
        return self._ctrl

    # ---- parameters ------------------------------------------------------------------------
    def _validate(self, values):
        """Cross-parameter checks of a change (each gain is already checked entry by entry)."""
        try:
            _design(values).validate()
        except ValueError as exc:
            return str(exc)
        return None

    def _apply(self, changes):
        """Apply accepted changes; a law, gain or design change takes effect on the next tick."""
        self._values.update(changes)
        v = self._values
        law = v["control_law"]
        if any(k in changes for k in DESIGN_PARAMETERS):
            self._pending_design = (float(v["control_period"]), _design(v))
        if "control_law" in changes or any(k.startswith(law + ".") for k in changes):
            self._pending_switch = (law, table_from_params(law, v), "control_law" in changes and law != self._ctrl.law)

    # ---- inputs ----------------------------------------------------------------------------
    def _on_odometry(self, msg):
        ns = ns_from_stamp(msg.header.stamp)
        self._last_odom_wall = time.monotonic()
        self._odom_stale_sent = False
        if ns in self._answers:
            self._pub_cmd.publish(self._answers[ns])        # a repeated tick: the same answer
            return
        problem = odometry_problem(odometry_values(msg))
        if problem:
            self.invalid_inputs += 1
            self.get_logger().warning(f"odometry at t = {ns / 1e9:.4f} s is {problem}; it does not reach the "
                                      "control law, commanding zero torque", throttle_duration_sec=1.0)
            self._command(ns, None)
            return
        x = state_from_odometry(msg, self._yaw)
        if ns not in self._odom:          # a retransmission keeps the first arrival time
            self._odom[ns] = (x, time.monotonic())
        self._try(ns)

    def _on_setpoint(self, msg):
        ns = ns_from_stamp(msg.header.stamp)
        pos = np.array([msg.position.x, msg.position.y, msg.position.z, msg.velocity.x, msg.velocity.y,
                        msg.velocity.z, msg.acceleration.x, msg.acceleration.y, msg.acceleration.z])
        if not np.all(np.isfinite(pos)):
            self.invalid_inputs += 1
            self.get_logger().warning(f"setpoint at t = {ns / 1e9:.4f} s is not finite; ignored",
                                      throttle_duration_sec=1.0)
            return
        self._setpoints[ns] = pos
        cap = int(self._values["setpoint_buffer"])
        if len(self._setpoints) > cap:
            for old in sorted(self._setpoints)[:len(self._setpoints) - cap // 2]:
                del self._setpoints[old]
        self._try(ns)

    def _try(self, ns):
        """Evaluate tick ns once its odometry and the setpoint it needs (for t_ns, or for the predicted
        time t_ns + predict_ticks·Ts) are both there; called on every arrival of either."""
        ahead = self._ctrl.predict_ticks * self._ctrl.period_ns
        for k in list(self._odom):
            if k in self._odom and k + ahead in self._setpoints:
                x, _ = self._odom.pop(k)
                self._command(k, x, self._setpoints[k + ahead])
                for old in [j for j in self._odom if j < k]:
                    del self._odom[old]

    # ---- the tick --------------------------------------------------------------------------
    def _apply_switch(self):
        law, table, changed_law = self._pending_switch
        self._pending_switch = None
        self._ctrl.set_law(law, table, reset=changed_law)
        self.get_logger().info(f"control law {'switched to' if changed_law else 'gains updated for'} {law}"
                               + (" (derivative memory reset)" if changed_law else ""))

    def _command(self, ns, x, x_ref=None):
        """Evaluate the law for the tick ``ns`` (or command zero torque when x is None), publish the
        command first (it is on the lockstep's critical path), then the diagnostics."""
        if self._pending_switch is not None:
            self._apply_switch()
        if self._pending_design is not None:
            ts, design = self._pending_design
            self._pending_design = None
            self._ctrl.configure(ts, design, self._ctrl.predict_ticks)
            self.get_logger().info(f"sampled-data design {design.describe()}, Ts = {ts:g} s")
        stamp = stamp_from_ns(ns)
        cmd = MotorCommands()
        cmd.header.stamp = stamp
        out = None
        dt = 0.0
        torque = np.zeros(4)
        if x is not None:
            last = self._ctrl.last_tick_ns
            if (self._ctrl.sampled_design and last is not None and not self._period_warned
                    and ns > last and abs((ns - last) / 1e9 - self._values["control_period"]) > 1e-6):
                self._period_warned = True
                self.get_logger().warning(
                    f"ticks come every {(ns - last) / 1e9:g} s but the sampled-data design is made for "
                    f"control_period = {self._values['control_period']:g} s: set control_period to the simulator's")
            t0 = time.perf_counter()
            try:
                out = self._ctrl.step(ns, x, x_ref)
            except StaleTick as exc:
                self.invalid_inputs += 1
                self.get_logger().warning(f"{exc}: commanding zero torque", throttle_duration_sec=1.0)
            dt = time.perf_counter() - t0
            if out is not None:
                torque = out.torque
                self.compute_times.append(dt)
        cmd.torque = f64_sequence(torque)
        self._pub_cmd.publish(cmd)
        self._remember(ns, cmd)
        self.ticks += 1

        state = ControllerState()
        state.header.stamp = stamp
        state.law = self._ctrl.law
        # float64 numpy arrays of the right size take the generated setters' fast path
        if out is None:
            state.storage = np.full(4, math.nan)
            state.gains = np.full(8, math.nan)
            state.outputs = np.full(8, math.nan)
            state.wrench = np.zeros(4)
            state.valid_input = False
        else:
            state.storage, state.gains, state.outputs = out.storage, out.gains, out.outputs
            state.wrench = out.wrench
            state.valid_input = True
        state.saturating = False if out is None else out.saturated
        state.requested = torque
        state.saturated = np.zeros(4) if out is None else out.torque_sat
        state.compute_time = dt
        self._pub_state.publish(state)

    def _remember(self, ns, cmd):
        """The one record of answered ticks: a repeated stamp gets this answer, whatever path made it."""
        self._answers[ns] = cmd
        self._answers.move_to_end(ns)
        while len(self._answers) > int(self._values["answer_memory"]):
            self._answers.popitem(last=False)

    def _watchdog(self):
        now = time.monotonic()
        timeout = float(self._values["setpoint_timeout"])
        for ns, (_, since) in list(self._odom.items()):
            if now - since > timeout:
                del self._odom[ns]
                if not self._setpoint_warned:
                    self._setpoint_warned = True
                    self.get_logger().warning(f"no setpoint for t = {ns / 1e9:.4f} s within "
                                              f"{timeout:g} s: commanding zero torque")
                self.invalid_inputs += 1
                self._command(ns, None)
        odom_timeout = float(self._values["odometry_timeout"])
        if (self._last_odom_wall is not None and not self._odom_stale_sent
                and now - self._last_odom_wall > odom_timeout):
            self._odom_stale_sent = True
            self.get_logger().warning(f"no odometry for {odom_timeout:g} s: commanding zero torque")
            cmd = MotorCommands()
            # stamped with the last tick answered: a lockstep simulator (stalled, not dead) ignores it
            # when it resumes at the next tick; a realtime one applies the latest command, this zero
            cmd.header.stamp = stamp_from_ns(next(reversed(self._answers), 0))
            cmd.torque = f64_sequence(np.zeros(4))
            self._pub_cmd.publish(cmd)


def main(args=None):
    raise SystemExit(run_node(ControllerNode, args))


if __name__ == "__main__":
    main()
