"""Estimator node: the vehicle's senses fused into odometry (issue 19, docs/sensing.md §5).

Subscribes ``imu`` (sensor_msgs/Imu), ``pressure`` (sensor_msgs/FluidPressure), ``vision_pose``
(geometry_msgs/PoseWithCovarianceStamped, stamped when the fix was taken) and ``motor_commands``
(hippo_msgs/MotorCommands: what the vehicle was told to do, the model's input); publishes ``odometry``
(nav_msgs/Odometry in ``map_ned`` / ``<prefix>/base_link_frd`` with the estimate's covariance) once
per tick, stamped with the tick, and with a profile's current state (``estimator_current_walk`` > 0)
``estimated_current`` (geometry_msgs/Vector3Stamped, map_ned, m/s) after it. The filter is
``hippo_core.estimator`` (the kernel the headless loop runs), made for the sensing profile of the
parameters (``hippo_ros.sensors``: the σ it assumes).

``sync``:
* ``lockstep`` (with the simulator): tick k is processed once its ``sensor_tick`` (hippo_msgs/SensorTick)
  and every sample it announces are in, and the command of tick k − 1: the same samples and commands
  as the headless loop, whatever order the topics arrive in; a repeated tick (a retransmission) gets
  the same odometry again.
* ``any_source`` (a vehicle): each IMU sample is a tick, with the latest command, the pressure of its
  stamp and the fixes received since; a fix that arrives late is taken at its own stamp (the buffer).
A fix that is not finite, from the future or older than the buffer, or a non-finite IMU or pressure
sample, is rejected with a warning and counted; the estimate is unharmed.
"""
from __future__ import annotations

import numpy as np
from geometry_msgs.msg import PoseWithCovarianceStamped, Vector3Stamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from sensor_msgs.msg import FluidPressure, Imu

from hippo_core import frames_viz as fv
from hippo_core.actuators import SATURATION_MODES
from hippo_core.conventions import values_from_state
from hippo_core.estimator import N_X, Estimator, estimator_process
from hippo_core.params import load_vehicle, vehicle_file_problem
from hippo_core.sensing import imu_timing
from hippo_core.thrusters import load_thrusters
from hippo_core.step import STEP_REPEATED
from hippo_msgs.msg import MotorCommands, SensorTick
from hippo_ros.cdr import CdrError, read_motor_commands
from hippo_ros.common import (PUBLISHED, RELIABLE, ParameterSpec, declare_parameters, ns_from_stamp, reason_of,
                              run_node, stamp_from_ns)
from hippo_ros.sensors import profile_from_params, sample_from_messages, sensing_parameters

SYNC_MODES = ("lockstep", "any_source")


PARAMS = [
    ParameterSpec("sync", "lockstep", "lockstep: each tick's announced samples (sensor_tick) and the previous "
                  "command, as the headless loop; any_source: each IMU sample is a tick", choices=SYNC_MODES,
                  read_only=True),
    ParameterSpec("control_period", 0.01, "the tick period (the simulator's, the controller's)", low=1e-4, high=1.0,
                  unit="s", read_only=True),
    ParameterSpec("estimator_process", "nominal", "process noise: nominal (the model is the plant), robust (a plant "
                  "known to be off the model) or 'sa,sj,sw,swj'", read_only=True, validate=reason_of(estimator_process)),
    ParameterSpec("saturation", "clip", "the actuators' saturation the model applies to the commands",
                  choices=tuple(SATURATION_MODES), read_only=True),
    ParameterSpec("allocation", "linear", "the controller's allocation: linear (motor_commands are thrusts) or a "
                  "thruster profile whose curve they invert (the model takes that curve's thrusts; "
                  "docs/hippocampus.md §7)", read_only=True,
                  validate=reason_of(lambda v: None if v in ("", "linear") else load_thrusters(v))),
    ParameterSpec("command_delay_ticks", 0, "a command acts this many ticks after its stamp", low=0, high=100,
                  read_only=True),
    ParameterSpec("model_motor_lag", [0.0, 0.0], "the motors' lag the model assumes (spin-up, spin-down)", length=2,
                  low=0.0, high=10.0, unit="s", read_only=True),
    ParameterSpec("vehicle_file", "", "vehicle parameter YAML of the model ('' = the paper's HippoCampus; or a bundled name: hippo3)",
                  validate=vehicle_file_problem, read_only=True),
    ParameterSpec("initial_state", [0.0] * 12, "the first estimate x̂(0) (x y z phi theta psi u v w p q r)", length=12,
                  read_only=True),
    ParameterSpec("frame_prefix", "", "prefix of the body frame <prefix>/base_link_frd ('': the namespace)",
                  read_only=True, validate=fv.frame_prefix_problem),
] + sensing_parameters()


class EstimatorNode(Node):
    def __init__(self, **kwargs):
        super().__init__("estimator", **kwargs)
        p = declare_parameters(self, PARAMS)
        self.profile = profile_from_params(p)
        if self.profile.ideal:
            raise ValueError("the estimator needs a sensing profile other than 'ideal' (parameter 'sensing')")
        self.est = Estimator(self.profile, p["control_period"], vehicle=load_vehicle(p["vehicle_file"] or None),
                             saturation=p["saturation"], delay_ticks=int(p["command_delay_ticks"]),
                             model_motor_lag=tuple(p["model_motor_lag"]), process=p["estimator_process"],
                             x0=list(p["initial_state"]), allocation=p["allocation"])
        self._lockstep = p["sync"] == "lockstep"
        self._period_ns = self.est.period_ns
        self._full = self.profile.fix == "mocap"
        self._imu_per_tick = imu_timing(self.profile, p["control_period"])[1]
        prefix = fv.frame_prefix(self.get_namespace(), p["frame_prefix"])
        self._odom = Odometry()
        self._odom.header.frame_id = fv.WORLD_NED
        self._odom.child_frame_id = fv.body_frame(prefix)
        self._imu, self._pressure, self._ticks, self._cmds = {}, {}, {}, {}
        self._fixes = []                 # fixes received, not yet taken, in arrival order
        self._last_fix_ns = -1           # the newest fix stamp taken (a repeated one is a retransmission)
        self._last_ns = None             # the last tick processed
        self._last_cmd = np.zeros(4)
        self.ticks = 0
        self.rejected = 0
        self._pub = self.create_publisher(Odometry, "odometry", PUBLISHED)
        # the estimated current v̂_c (NED, m/s), with a profile's current state (docs/sensing.md §2)
        self._current_pub, self._current = None, None
        if self.est.n_states > N_X:
            self._current = Vector3Stamped()
            self._current.header.frame_id = fv.WORLD_NED
            self._current_pub = self.create_publisher(Vector3Stamped, "estimated_current", PUBLISHED)
        self.create_subscription(Imu, "imu", self._on_imu, PUBLISHED)
        self.create_subscription(FluidPressure, "pressure", self._on_pressure, PUBLISHED)
        self.create_subscription(PoseWithCovarianceStamped, "vision_pose", self._on_fix, PUBLISHED)
        self.create_subscription(MotorCommands, "motor_commands", self._on_command, RELIABLE, raw=True)
        if self._lockstep:
            self.create_subscription(SensorTick, "sensor_tick", self._on_tick, PUBLISHED)
        self.get_logger().info(f"estimator ({p['sync']}): sensing {self.profile.name}, Ts = {self._period_ns / 1e9:g} s")

    # ---- inputs ------------------------------------------------------------------------------
    def _done(self, ns) -> bool:
        """A sample of a tick already processed: a retransmission's copy (lockstep)."""
        return self._lockstep and self._last_ns is not None and ns <= self._last_ns

    def _on_imu(self, m):
        ns = ns_from_stamp(m.header.stamp)
        if self._done(ns):
            return
        self._imu[ns] = m
        if not self._lockstep:
            # an IMU faster than the tick: a sample between ticks waits for the next tick's (a tick's stamp, or
            # the m-th sample since the last tick of an IMU whose stamps are not the ticks')
            if self._imu_per_tick > 1 and ns % self._period_ns and len(self._imu) < self._imu_per_tick:
                return
            self._process(ns, self._imu.pop(ns), self._pressure.pop(ns, None), self._take_fixes(len(self._fixes)),
                          self._last_cmd, self._sub_imu(ns))
        else:
            self._try()

    def _on_pressure(self, m):
        ns = ns_from_stamp(m.header.stamp)
        if self._done(ns):
            return
        self._pressure[ns] = m
        self._try()

    def _on_fix(self, m):
        if ns_from_stamp(m.header.stamp) <= self._last_fix_ns:
            return                       # the same fix again (a retransmitted tick)
        self._fixes.append(m)
        self._try()

    def _on_command(self, data):
        try:
            ns, vals = read_motor_commands(data)
        except CdrError:
            return
        cmd = np.array(vals, dtype=float)
        if cmd.shape != (4,) or not np.all(np.isfinite(cmd)):
            cmd = np.zeros(4)            # the plant applies none of it either (the simulator rejects it)
        self._cmds[ns] = cmd
        self._last_cmd = cmd
        self._try()

    def _on_tick(self, m):
        ns = ns_from_stamp(m.header.stamp)
        if self._last_ns is not None and ns <= self._last_ns:
            if ns == self._last_ns:      # a retransmitted tick: the same answer
                self._pub.publish(self._odom)
            return
        self._ticks[ns] = m
        self._try()

    def _sub_imu(self, ns):
        """The IMU samples between the last tick and tick ns (an IMU faster than the tick), oldest first."""
        if self._imu_per_tick == 1:
            return []
        return [self._imu.pop(k) for k in sorted(k for k in self._imu if k < ns)]

    def _take_fixes(self, n):
        taken, self._fixes = self._fixes[:n], self._fixes[n:]
        return taken

    # ---- the tick ----------------------------------------------------------------------------
    def _try(self):
        """Lockstep: process the next announced tick once all of it and the previous command are in."""
        while self._lockstep and self._ticks:
            ns = min(self._ticks)
            t = self._ticks[ns]
            prev = None if self._last_ns is None else ns - self._period_ns
            n_sub = t.imu - 1 if t.imu > 1 else 0         # an IMU faster than the tick: its samples since the last
            if (t.imu and ns not in self._imu) or (t.pressure and ns not in self._pressure) or len(self._fixes) < t.fixes:
                return
            if n_sub and sum(1 for k in self._imu if k < ns and (prev is None or k > prev)) < n_sub:
                return
            if prev is not None and prev not in self._cmds:
                return
            del self._ticks[ns]
            cmd = self._cmds.pop(prev) if prev is not None else np.zeros(4)
            for old in [k for k in self._cmds if prev is not None and k < prev]:
                del self._cmds[old]
            self._process(ns, self._imu.pop(ns, None), self._pressure.pop(ns, None), self._take_fixes(t.fixes), cmd,
                          self._sub_imu(ns) if n_sub else ())

    def _process(self, ns, imu, pressure, fixes, cmd, sub_imu=()):
        before = self.est.counts["rejected"]
        fixes = fixes or [None]
        status = self.est.step(ns, sample_from_messages(imu, pressure, fixes[0], self._full, sub_imu), cmd)
        for fix in fixes[1:]:            # a further fix delivered at this tick: taken at its own stamp
            status = self.est.step(ns, sample_from_messages(None, None, fix, self._full), cmd)
        for fix in fixes:
            if fix is not None:
                self._last_fix_ns = max(self._last_fix_ns, ns_from_stamp(fix.header.stamp))
        if status == STEP_REPEATED:
            self._pub.publish(self._odom)
            return
        rejected = self.est.counts["rejected"] - before
        if rejected:
            self.rejected += rejected
            self.get_logger().warning(f"rejected {rejected} sample(s) at t = {ns / 1e9:.3f} s (not finite, from the "
                                      f"future or older than the buffer; {self.rejected} so far): the estimate is "
                                      "unharmed", throttle_duration_sec=1.0)
        self._last_ns = ns
        self.ticks += 1
        for buf in (self._imu, self._pressure):      # samples of this tick or older not taken: no longer due
            for old in [k for k in buf if k <= ns]:
                del buf[old]
        self._publish(ns)

    def _publish(self, ns):
        x, P = self.est.x, self.est.covariance
        m = self._odom
        m.header.stamp = stamp_from_ns(ns)
        v = values_from_state(x)
        pp, q = m.pose.pose.position, m.pose.pose.orientation
        pp.x, pp.y, pp.z = v[0], v[1], v[2]
        q.x, q.y, q.z, q.w = v[3], v[4], v[5], v[6]
        tw = m.twist.twist
        tw.linear.x, tw.linear.y, tw.linear.z = v[7], v[8], v[9]
        tw.angular.x, tw.angular.y, tw.angular.z = v[10], v[11], v[12]
        m.pose.covariance = P[0:6, 0:6].reshape(-1).tolist()
        m.twist.covariance = P[6:12, 6:12].reshape(-1).tolist()
        self._pub.publish(m)
        if self._current_pub is not None:
            c = self.est.current
            self._current.header.stamp = m.header.stamp
            self._current.vector.x, self._current.vector.y, self._current.vector.z = float(c[0]), float(c[1]), float(c[2])
            self._current_pub.publish(self._current)


def main(args=None):
    raise SystemExit(run_node(EstimatorNode, args))


if __name__ == "__main__":
    main()
