"""The standing bad-input catalogue, through the real nodes of a running lockstep suite: every bad
command, odometry, setpoint and parameter is rejected with a reason, every node stays alive, and the
run finishes with a finite state.

An injector node publishes the bad messages into the running suite (with the stamp of the tick in
flight, so the simulator and the controller meet them where it matters); parameters are set through
the nodes' parameter services and given as -p overrides at start-up.
"""
import math

import numpy as np
import pytest
import rclpy
from nav_msgs.msg import Odometry
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient

from hippo_core.params import load_vehicle
from hippo_msgs.msg import MotorCommands, TrajectorySetpoint
from hippo_ros.common import RELIABLE, stamp_from_ns
from ros_harness import Suite, domain_id

BAD_COMMANDS = {
    "nan": [math.nan, 0.0, 0.0, 0.0], "+inf": [math.inf, 0.0, 0.0, 0.0], "-inf": [0.0, -math.inf, 0.0, 0.0],
    "0 values": [], "3 values": [1.0, 1.0, 1.0], "5 values": [1.0] * 5,
}


def _odometry(ns, problem):
    o = Odometry()
    o.header.stamp = stamp_from_ns(ns)
    o.pose.pose.orientation.w = 1.0
    if problem == "nan":
        o.pose.pose.position.x = math.nan
    elif problem == "inf":
        o.twist.twist.angular.z = math.inf
    elif problem == "zero quaternion":
        o.pose.pose.orientation.w = 0.0
    return o


@pytest.fixture
def suite():
    s = Suite(sim={"duration": 3.0}, ctl={"control_law": "concave_passive"})
    yield s
    s.close()


def _set(s, node, name, value):
    client = AsyncParameterClient(s.probe.node, node)
    s.spin_until(client.services_are_ready, timeout=10.0)
    fut = client.set_parameters([Parameter(name, value=value)])
    s.spin_until(fut.done, timeout=10.0)
    return fut.result().results[0]


def test_bad_messages_into_a_running_suite(suite):
    s = suite
    inj = s.add(rclpy.create_node("injector", context=s.ctx))
    cmd = inj.create_publisher(MotorCommands, "motor_commands", RELIABLE)
    odo = inj.create_publisher(Odometry, "odometry", RELIABLE)
    sp = inj.create_publisher(TrajectorySetpoint, "setpoint", RELIABLE)
    s.spin_until(lambda: cmd.get_subscription_count() > 0 and odo.get_subscription_count() > 0
                 and sp.get_subscription_count() > 0 and s.sim.k > 20)
    # commands: each with the stamp of the tick in flight (the simulator would take a good one)
    for name, torque in BAD_COMMANDS.items():
        k = s.sim.k
        m = MotorCommands()
        m.header.stamp = stamp_from_ns(k * 10_000_000)
        m.torque = torque
        cmd.publish(m)
        s.spin_until(lambda: s.sim.k > k + 1)
    # a finite but absurd request: saturated to the motor limit, never more
    k_huge = s.sim.k
    m = MotorCommands()
    m.header.stamp = stamp_from_ns(k_huge * 10_000_000)
    m.torque = [1e300, -1e300, 1e300, -1e300]
    cmd.publish(m)
    s.spin_until(lambda: s.sim.k > k_huge + 1)
    # odometry with a stamp no tick uses (an injected tick the controller must refuse), and setpoints with NaN
    invalid_before = s.ctl.invalid_inputs
    for i, problem in enumerate(("nan", "inf", "zero quaternion")):
        odo.publish(_odometry(10**12 + i, problem))
    bad_sp = TrajectorySetpoint()
    bad_sp.header.stamp = stamp_from_ns((s.sim.k + 3) * 10_000_000)
    bad_sp.position.x = math.nan
    sp.publish(bad_sp)
    s.spin_until(lambda: s.ctl.invalid_inputs >= invalid_before + 4)
    s.run_to_end()

    # the controller answers the three odometries stamped 1000 s with zero torque stamped 1000 s: commands
    # from the simulation's future, which the simulator rejects as such (issue 20)
    assert s.sim.future_commands == 3
    assert s.sim.rejected_commands == len(BAD_COMMANDS) + s.sim.future_commands
    assert s.sim.exit_code == 0 and not s.sim.summary()["diverged"]
    assert s.sim.k == 300                                          # the run went to its end
    applied = dict(s.probe.applied)
    lim = load_vehicle().motor_limit
    assert all(abs(v) <= lim for a in applied.values() for v in a)
    zero = [ns for ns, _, valid, req in s.probe.state if not valid]
    assert len(zero) >= 3                                          # the three bad odometries: zero torque
    assert all(req == [0.0] * 4 for _, _, valid, req in s.probe.state if not valid)
    _, X = s.probe.odometry_array()
    assert np.all(np.isfinite(X))


BAD_PARAMETERS = [
    ("/controller", "control_law", "lqr", "valid values"),
    ("/controller", "control_law", 3, "type"),
    ("/controller", "passive.Q1", "eight", "type"),
    ("/controller", "passive.Q3", [1.0, 2.0], "needs 3 value"),
    ("/controller", "concave_passive.Q4", [0.001, 0.01, 1.0, 1.0] * 2, "needs 12 values"),
    ("/controller", "concave_passive.Q1", [50.0, 8.0, 1.0, 0.01], "k_max = 8.0 < k_min = 50.0"),     # active
    ("/controller", "concave_pd.k_pos", [20.0, 8.0, 1.0, 0.01], "k_max = 8.0 < k_min = 20.0"),       # inactive
    ("/controller", "pd.K_d", [1.0, -1.0, 1.0], "out of range"),                                     # inactive
    ("/controller", "setpoint_timeout", math.nan, "finite|range"),
    ("/simulator", "disturbance_scale", -1.0, "out of range"),
    ("/reference", "period", 0.0, "out of range"),
]


def test_bad_parameter_sets_are_rejected_and_the_run_goes_on(suite):
    s = suite
    s.spin_until(lambda: s.sim.k > 10)
    for node, name, value, reason in BAD_PARAMETERS:
        res = _set(s, node, name, value)
        assert not res.successful, (node, name, value)
        assert any(r in res.reason.lower() for r in reason.lower().split("|")), (name, res.reason)
    assert s.ctl.controller.law == "concave_passive"
    s.run_to_end()
    _, X = s.probe.odometry_array()
    assert s.sim.k == 300 and np.all(np.isfinite(X))


@pytest.mark.parametrize("node,name,value,reason", [p for p in BAD_PARAMETERS if p[2] is not math.nan]
                         + [("/controller", "gains_file", "/nonexistent/gains.yaml", "cannot read gain file"),
                            ("/controller", "vehicle_file", "/nonexistent/v.yaml", "cannot read vehicle")])
def test_bad_overrides_are_rejected_at_start_up(node, name, value, reason):
    from hippo_controller.controller_node import ControllerNode
    from hippo_controller.reference_node import ReferenceNode
    from hippo_sim.simulator_node import SimulatorNode

    cls = {"/controller": ControllerNode, "/simulator": SimulatorNode, "/reference": ReferenceNode}[node]
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain_id())
    try:
        with pytest.raises(Exception) as err:
            cls(context=ctx, parameter_overrides=[Parameter(name, value=value)])
        assert reason.lower() in str(err.value).lower(), str(err.value)
    finally:
        ctx.try_shutdown()
