"""The HippoCampus stack's interface (docs/hippocampus.md §8): the vendored hippo_control_msgs carry the
upstream type hashes; the controller publishes thrust_setpoint and torque_setpoint; the simulator follows
a thruster_command published by hand, rejecting bad ones with a reason and a count."""
import math

import numpy as np
import pytest
from hippo_control_msgs.msg import ActuatorControls, ActuatorSetpoint

from hippo_core.params import P_TMAX, load_vehicle
from hippo_core.plant import Plant
from hippo_ros.common import RELIABLE, ns_from_stamp
from nav_msgs.msg import Odometry
from ros_harness import Suite

# RIHS01 hashes of the upstream definitions (HippoCampusRobotics/hippo_control_msgs @ f4109b9, msg/*.msg,
# hashed with rosidl_generator_type_description): the vendored stand-in must have the same ones
UPSTREAM_HASH = {
    "hippo_control_msgs/msg/ActuatorSetpoint": "RIHS01_d4e11fd4a16c91f1926e7e916ff850520e20baffc62ed6f32ee9d51ba2c1e593",
    "hippo_control_msgs/msg/ActuatorControls": "RIHS01_6cdc6b932c3bedb6167f48754a2ccae7d4eae62fde12c8ebd936acc74a45b624",
}


def _hash(node, topic):
    infos = node.get_publishers_info_by_topic(topic) or node.get_subscriptions_info_by_topic(topic)
    assert infos, topic
    return infos[0].topic_type, str(infos[0].topic_type_hash)


def test_controller_publishes_the_stack_setpoints():
    """thrust_setpoint x = f = ΣT; torque_setpoint in the mixer's units, so the stack's ±0.25 mixer rows
    reproduce the motor commands L⁻¹U; both with the upstream types and hashes."""
    s = Suite(sim={"duration": 0.5}, ctl={"control_law": "passive"})
    got = {"thrust_setpoint": {}, "torque_setpoint": {}}
    for topic in got:
        s.probe.node.create_subscription(ActuatorSetpoint, topic,
                                         lambda m, t=topic: got[t].setdefault(ns_from_stamp(m.header.stamp), m), RELIABLE)
    try:
        s.run_to_end()
        s.spin_until(lambda: all(len(v) >= 45 for v in got.values()), timeout=30, what="the setpoints")
        for topic in got:
            assert _hash(s.probe.node, topic) == ("hippo_control_msgs/msg/ActuatorSetpoint",
                                                  UPSTREAM_HASH["hippo_control_msgs/msg/ActuatorSetpoint"])
        cmd = dict(s.probe.cmd)
    finally:
        s.close()
    mix = 0.25 * np.array([[1, -1, -1, 1], [1, 1, -1, -1], [1, -1, 1, -1], [1, 1, 1, 1]])   # [f, τx, τy, τz]
    checked = 0
    for ns, th in got["thrust_setpoint"].items():
        tq = got["torque_setpoint"].get(ns)
        if tq is None or ns not in cmd:
            continue
        assert th.header.frame_id == tq.header.frame_id == "base_link_frd" and not (th.ignore_x or tq.ignore_z)
        assert (th.y, th.z) == (0.0, 0.0)
        T = np.array(cmd[ns])
        assert mix @ np.array([th.x, tq.x, tq.y, tq.z]) == pytest.approx(T, rel=1e-9, abs=1e-9)
        checked += 1
    assert checked >= 40 and any(abs(v) > 1e-3 for v in cmd[max(cmd)])


def test_simulator_follows_a_thruster_command_by_hand():
    """command_input thruster_command: the simulator applies control[0:4] × the motor limit through the
    one plant step (the state equals a Plant fed the same, to 1e-12 m); a command with NaN or beyond ±1 is
    rejected, counted, and its tick runs with zero torque."""
    s = Suite(sim={"duration": 0.3, "command_input": "thruster_command"}, nodes=("simulator",))
    node = s.probe.node
    pub = node.create_publisher(ActuatorControls, "thruster_command", RELIABLE)
    bad = {10: [math.nan, 0, 0, 0], 11: [1.5, 0, 0, 0]}
    sent = {}

    def answer(m):
        ns = ns_from_stamp(m.header.stamp)
        k = ns // 10_000_000
        if ns in sent:
            return
        u = bad.get(k, [0.6, 0.5, -0.4, 0.55])
        c = ActuatorControls()
        c.header.stamp = m.header.stamp
        c.control = [float(v) for v in u] + [0.0] * 4
        sent[ns] = u
        pub.publish(c)

    node.create_subscription(Odometry, "odometry", answer, RELIABLE)
    try:
        s.run_to_end()
        summary = s.sim.summary()
        assert _hash(node, "thruster_command") == ("hippo_control_msgs/msg/ActuatorControls",
                                                   UPSTREAM_HASH["hippo_control_msgs/msg/ActuatorControls"])
        _, X = s.probe.odometry_array()
    finally:
        s.close()
    assert summary["rejected_commands"] == 2 and summary["zero_torque_ticks"] == 2
    lim = load_vehicle().packed()[P_TMAX]
    p = Plant(0.01)
    for k in range(30):
        u = np.zeros(4) if k in bad else np.array([0.6, 0.5, -0.4, 0.55])
        p.step(k * 10_000_000, u * lim)
    assert np.max(np.abs(X[-1, :3] - p.x[:3])) < 1e-12 and np.max(np.abs(p.x[:3])) > 1e-3


def test_the_loop_closed_through_thruster_command_is_the_motor_commands_loop():
    """The controller publishes the stack's thruster_command (its saturated commands over the motor limit);
    a simulator on command_input thruster_command, driven by it, flies the same run as one on
    motor_commands, to 1e-9 m (the two differ only by the rounding of ×1/T̄·T̄)."""
    runs = []
    for source in ("motor_commands", "thruster_command"):
        s = Suite(sim={"duration": 0.5, "command_input": source}, ctl={"control_law": "concave_passive"})
        try:
            s.run_to_end()
            _, X = s.probe.odometry_array()
            runs.append(X)
        finally:
            s.close()
    a, b = runs
    assert a.shape == b.shape and a.shape[0] >= 50 and np.max(np.abs(a[-1, :3])) > 1e-3
    assert np.max(np.abs(a[:, :3] - b[:, :3])) < 1e-9
