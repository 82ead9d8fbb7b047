"""Controller node: runs one of the laws of ``hippo_controller.laws`` on every tick.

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

Bad input: odometry with a non-finite value never reaches the law (that tick gets zero torque, a
warning, and counts in ``invalid_inputs``); a tick whose setpoint does not come within
``setpoint_timeout`` (wall) gets zero torque with one warning; when odometry stops for longer than
``odometry_timeout`` the node commands zero torque once and warns once.
"""
from __future__ import annotations

import math
import time

import numpy as np
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from hippo_msgs.msg import ControllerState, MotorCommands, TrajectorySetpoint
from hippo_sim.conventions import YawUnwrapper, euler_from_quaternion
from hippo_sim.ros_common import (PUBLISHED, RELIABLE, ParameterSpec, declare_parameters, f64_sequence, ns_from_stamp,
                                  run_node, seconds_from_ns, stamp_from_ns)

from .controller import Controller
from .gains import CHANNELS, CONCAVE_LAWS, GainError, default_gain_table, gain_table, load_gains
from .laws import LAW_IDS


def gain_parameters(gains_file: str = ""):
    """One ParameterSpec per law and gain channel, defaults from ``gains_file`` (default: gains.yaml)."""
    tables = load_gains(gains_file or None)
    specs = []
    for law, channels in CHANNELS.items():
        table = tables[law] if law in tables else default_gain_table(law)
        row = 0
        for name, n in channels:
            concave = law in CONCAVE_LAWS and name != "K_omega"
            default = ([float(v) for v in table[row:row + n].reshape(-1)] if concave
                       else [float(v) for v in table[row:row + n, 1]])
            what = ("k_min, k_max, beta, eta per channel (slider concave factor)" if concave
                    else "one constant per channel")
            specs.append(ParameterSpec(f"{law}.{name}", default, f"{law} gain {name}: {what}",
                                       length=4 * n if concave else n, low=0.0))
            row += n
    return specs


def _check_gains_file(path):
    if not path:
        return None
    try:
        load_gains(path)
    except GainError as exc:
        return str(exc)
    return None


def _table_from_params(law, values):
    spec = {}
    for name, n in CHANNELS[law]:
        v = list(values[f"{law}.{name}"])
        if law in CONCAVE_LAWS and name != "K_omega":
            spec[name] = [dict(zip(("k_min", "k_max", "beta", "eta"), v[4 * i:4 * i + 4])) for i in range(n)]
        else:
            spec[name] = v
    return gain_table(law, spec)


class ControllerNode(Node):
    def __init__(self, **kwargs):
        super().__init__("controller", **kwargs)
        gf = declare_parameters(self, [ParameterSpec(
            "gains_file", "", "gain YAML giving the defaults of the <law>.<gain> parameters ('' = the paper's gains.yaml)",
            read_only=True, validate=_check_gains_file)])["gains_file"]
        self._gain_specs = gain_parameters(gf)
        specs = [
            ParameterSpec("control_law", "passive", "control law, switchable at run time", choices=tuple(LAW_IDS)),
            ParameterSpec("setpoint_timeout", 0.5, "a tick whose setpoint is this late gets zero torque",
                          low=1e-3, high=60.0, unit="s (wall)"),
            ParameterSpec("odometry_timeout", 1.0, "without odometry for this long, command zero torque",
                          low=1e-3, high=60.0, unit="s (wall)"),
            ParameterSpec("vehicle_file", "", "vehicle parameter YAML the law's model uses ('' = paper's)", read_only=True),
            ParameterSpec("sampled_design", True, "Passive/C-Passive: the sampled-data design for control_period "
                          "(docs/sampled-data-design.md); false: the law as published (continuous time)"),
            ParameterSpec("saturation_governor", True, "C-Passive, sampled-data design: the concave factor of the "
                          "pitch-attitude gain rises only while the motors have room (docs/sampled-data-design.md "
                          "§9); false: the design without it"),
            ParameterSpec("predict_ticks", 0, "latency compensation: evaluate the law on the state predicted this "
                          "many periods ahead through the commands already queued (set it to the simulator's "
                          "command_delay_ticks; the reference's lookahead_ticks must be at least as large)",
                          low=0, high=100, read_only=True),
            ParameterSpec("control_period", 0.01, "sample period the sampled-data design is made for (the "
                          "simulator's control_period)", low=1e-4, high=1.0, unit="s"),
        ] + self._gain_specs
        p = declare_parameters(self, specs, on_change=self._on_change)
        self._values = dict(p)
        from hippo_sim.params import load_vehicle

        self._ctrl = Controller(p["control_law"], gains=_table_from_params(p["control_law"], p),
                                vehicle=load_vehicle(p["vehicle_file"] or None),
                                sample_period=p["control_period"], sampled_design=p["sampled_design"],
                                governor=p["saturation_governor"])
        self._predict = int(p["predict_ticks"])
        self._ctrl.configure_latency(self._predict, p["control_period"])
        self._pending_switch = None
        self._pending_design = None
        self._period_warned = False
        self._setpoint_timeout = float(p["setpoint_timeout"])
        self._odom_timeout = float(p["odometry_timeout"])
        self._yaw = YawUnwrapper()
        self._odom = {}              # stamp ns -> (state, wall time)
        self._setpoints = {}         # stamp ns -> position (3,)
        self._last_ns = None
        self._last_cmd = None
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
                               + (f" (sampled-data design, Ts = {p['control_period']:g} s)" if p["sampled_design"] else " (as published)"))

    @property
    def law(self) -> str:
        return self._ctrl.law

    # ---- parameters ------------------------------------------------------------------------
    def _on_change(self, changes):
        merged = dict(self._values)
        merged.update(changes)
        law = merged["control_law"]
        try:
            table = _table_from_params(law, merged)
        except GainError as exc:
            return str(exc)
        self._values = merged
        if "setpoint_timeout" in changes:
            self._setpoint_timeout = float(changes["setpoint_timeout"])
        if "odometry_timeout" in changes:
            self._odom_timeout = float(changes["odometry_timeout"])
        if any(k in changes for k in ("sampled_design", "control_period", "saturation_governor")):
            self._pending_design = (float(merged["control_period"]), bool(merged["sampled_design"]),
                                    bool(merged["saturation_governor"]))
        if "control_law" in changes or any(k.startswith(law + ".") for k in changes):
            self._pending_switch = (law, table, "control_law" in changes and law != self._ctrl.law)
        return None

    # ---- inputs ----------------------------------------------------------------------------
    def _on_odometry(self, msg):
        ns = ns_from_stamp(msg.header.stamp)
        self._last_odom_wall = time.monotonic()
        self._odom_stale_sent = False
        if ns == self._last_ns and self._last_cmd is not None:
            self._pub_cmd.publish(self._last_cmd)        # retransmitted tick: same answer
            return
        p, q, tw = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist
        raw = [p.x, p.y, p.z, q.x, q.y, q.z, q.w, tw.linear.x, tw.linear.y, tw.linear.z,
               tw.angular.x, tw.angular.y, tw.angular.z]
        if not all(math.isfinite(v) for v in raw) or (q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w) < 1e-12:
            self.invalid_inputs += 1
            self.get_logger().warning(f"odometry at t = {ns / 1e9:.4f} s is not finite; it does not reach the "
                                      "control law, commanding zero torque", throttle_duration_sec=1.0)
            self._command(ns, None)
            return
        phi, theta, psi = euler_from_quaternion(q.x, q.y, q.z, q.w)
        x = np.array([p.x, p.y, p.z, phi, theta, self._yaw(psi), tw.linear.x, tw.linear.y, tw.linear.z,
                      tw.angular.x, tw.angular.y, tw.angular.z])
        if ns not in self._odom:          # a retransmission keeps the first arrival time
            self._odom[ns] = (x, time.monotonic())
        self._try(ns)

    def _on_setpoint(self, msg):
        ns = ns_from_stamp(msg.header.stamp)
        pos = np.array([msg.position.x, msg.position.y, msg.position.z])
        if not np.all(np.isfinite(pos)):
            self.invalid_inputs += 1
            self.get_logger().warning(f"setpoint at t = {ns / 1e9:.4f} s is not finite; ignored",
                                      throttle_duration_sec=1.0)
            return
        self._setpoints[ns] = pos
        if len(self._setpoints) > 100:
            for old in sorted(self._setpoints)[:-50]:
                del self._setpoints[old]
        self._try(ns)

    def _try(self, ns):
        """Evaluate tick ns once its odometry and the setpoint it needs (for t_ns, or for the predicted
        time t_ns + predict_ticks·Ts) are both there; called on every arrival of either."""
        ahead = self._predict * int(round(self._values["control_period"] * 1e9))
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
            ts, on, gov = self._pending_design
            self._pending_design = None
            self._ctrl.configure_design(ts, on, governor=gov)
            self.get_logger().info(f"sampled-data design {'on' if on else 'off (published law)'}, Ts = {ts:g} s"
                                   + (f", saturation governor {'on' if gov else 'off'}" if on else ""))
        stamp = stamp_from_ns(ns)
        cmd = MotorCommands()
        cmd.header.stamp = stamp
        out = None
        if x is None:
            torque = np.zeros(4)
            dt = 0.0
        else:
            if (self._ctrl.sampled_design and self._last_ns is not None and not self._period_warned
                    and ns > self._last_ns and abs((ns - self._last_ns) / 1e9 - self._values["control_period"]) > 1e-6):
                self._period_warned = True
                self.get_logger().warning(
                    f"ticks come every {(ns - self._last_ns) / 1e9:g} s but the sampled-data design is made for "
                    f"control_period = {self._values['control_period']:g} s: set control_period to the simulator's")
            t0 = time.perf_counter()
            out = self._ctrl.compute(seconds_from_ns(ns), x, x_ref)
            dt = time.perf_counter() - t0
            torque = out.torque
            self.compute_times.append(dt)
        cmd.torque = f64_sequence(torque)
        self._pub_cmd.publish(cmd)
        self._last_ns, self._last_cmd = ns, cmd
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

    def _watchdog(self):
        now = time.monotonic()
        for ns, (_, since) in list(self._odom.items()):
            if now - since > self._setpoint_timeout:
                del self._odom[ns]
                if not self._setpoint_warned:
                    self._setpoint_warned = True
                    self.get_logger().warning(f"no setpoint for t = {ns / 1e9:.4f} s within "
                                              f"{self._setpoint_timeout:g} s: commanding zero torque")
                self.invalid_inputs += 1
                self._command(ns, None)
        if (self._last_odom_wall is not None and not self._odom_stale_sent
                and now - self._last_odom_wall > self._odom_timeout):
            self._odom_stale_sent = True
            self.get_logger().warning(f"no odometry for {self._odom_timeout:g} s: commanding zero torque")
            cmd = MotorCommands()
            cmd.header.stamp = self.get_clock().now().to_msg()
            cmd.torque = f64_sequence(np.zeros(4))
            self._pub_cmd.publish(cmd)


def main(args=None):
    raise SystemExit(run_node(ControllerNode, args))


if __name__ == "__main__":
    main()
