"""In-process ROS harness for the tests: one context, one executor, the suite's nodes and a probe."""
from __future__ import annotations

import itertools
import time

import numpy as np
import rclpy
from nav_msgs.msg import Odometry
from rclpy.parameter import Parameter

from hippo_msgs.msg import ControllerState, MotorCommands
from hippo_core.conventions import YawUnwrapper, euler_from_quaternion
from hippo_ros.common import RELIABLE, make_executor, ns_from_stamp

_domains = itertools.count(140)


def params(d: dict):
    return [Parameter(k, value=v) for k, v in d.items()]


class Probe:
    """A node that records what the suite publishes."""

    def __init__(self, ctx, topics=("odometry", "motor_commands", "motor_torques", "controller_state", "setpoint")):
        self.node = rclpy.create_node("probe", context=ctx)
        self.odom, self.cmd, self.applied, self.state = [], [], [], []
        self._yaw = YawUnwrapper()
        from hippo_msgs.msg import TrajectorySetpoint

        self.setpoints = []
        types = {"odometry": (Odometry, self._on_odom), "motor_commands": (MotorCommands, self._on_cmd),
                 "setpoint": (TrajectorySetpoint, self._on_sp),
                 "motor_torques": (MotorCommands, self._on_applied), "controller_state": (ControllerState, self._on_state)}
        for t in topics:
            typ, cb = types[t]
            self.node.create_subscription(typ, t, cb, RELIABLE)

    def _on_odom(self, m):
        p, q, tw = m.pose.pose.position, m.pose.pose.orientation, m.twist.twist
        phi, th, psi = euler_from_quaternion(q.x, q.y, q.z, q.w)
        self.odom.append((ns_from_stamp(m.header.stamp), [p.x, p.y, p.z, phi, th, self._yaw(psi), tw.linear.x,
                                                          tw.linear.y, tw.linear.z, tw.angular.x, tw.angular.y, tw.angular.z]))

    def _on_sp(self, m):
        self.setpoints.append((ns_from_stamp(m.header.stamp), [m.position.x, m.position.y, m.position.z]))

    def _on_cmd(self, m):
        self.cmd.append((ns_from_stamp(m.header.stamp), list(m.torque)))

    def _on_applied(self, m):
        self.applied.append((ns_from_stamp(m.header.stamp), list(m.torque)))

    def _on_state(self, m):
        self.state.append((ns_from_stamp(m.header.stamp), m.law, m.valid_input, list(m.requested)))

    def odometry_array(self):
        """(t, X) with duplicates (retransmissions) removed, in stamp order."""
        seen = {}
        for ns, x in self.odom:
            seen.setdefault(ns, x)
        ks = sorted(seen)
        return np.array(ks) / 1e9, np.array([seen[k] for k in ks])


class Suite:
    """simulator + controller + reference (+ probe) in one context and executor."""

    def __init__(self, sim=None, ctl=None, ref=None, nodes=("simulator", "controller", "reference"), probe=True,
                 rec=None):
        from hippo_controller.controller_node import ControllerNode
        from hippo_controller.reference_node import ReferenceNode
        from hippo_sim.simulator_node import SimulatorNode

        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=next(_domains))
        self.executor = make_executor(self.ctx)
        self.nodes = []
        self.sim = self.ctl = self.ref = None
        if "simulator" in nodes:
            self.sim = SimulatorNode(context=self.ctx, parameter_overrides=params(sim or {}))
            self.nodes.append(self.sim)
        if "controller" in nodes:
            period = {"control_period": (sim or {})["control_period"]} if "control_period" in (sim or {}) else {}
            self.ctl = ControllerNode(context=self.ctx, parameter_overrides=params({"use_sim_time": True, **period,
                                                                                   **(ctl or {})}))
            self.nodes.append(self.ctl)
        if "reference" in nodes:
            tick = {"tick_period": (sim or {}).get("control_period", 0.01)}
            ahead = {"lookahead_ticks": max(1, int((ctl or {}).get("predict_ticks", 0)))}
            self.ref = ReferenceNode(context=self.ctx, parameter_overrides=params({"use_sim_time": True, **tick, **ahead,
                                                                                   **(ref or {})}))
            self.nodes.append(self.ref)
        self.rec = None
        if rec is not None:                      # rec: the recorder's parameters (at least 'path')
            from hippo_bag.recorder_node import RecorderNode

            self.rec = RecorderNode(context=self.ctx, parameter_overrides=params(rec))
            self.nodes.append(self.rec)
        self.probe = Probe(self.ctx) if probe else None
        for n in self.nodes + ([self.probe.node] if probe else []):
            self.executor.add_node(n)

    def add(self, node):
        self.executor.add_node(node)
        return node

    def spin_until(self, pred, timeout=120.0):
        t0 = time.monotonic()
        while not pred():
            if time.monotonic() - t0 > timeout:
                raise TimeoutError("condition not reached in time")
            self.executor.spin_once(timeout_sec=0.05)

    def run_to_end(self, timeout=300.0):
        self.spin_until(lambda: self.sim.done, timeout)
        # drain what is still in flight to the probe
        t_end = time.monotonic() + 0.3
        while time.monotonic() < t_end:
            self.executor.spin_once(timeout_sec=0.02)

    def close(self):
        for n in self.nodes + ([self.probe.node] if self.probe else []):
            n.destroy_node()
        self.ctx.try_shutdown()
