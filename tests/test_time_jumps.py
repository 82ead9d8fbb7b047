"""Nothing stops the controller (issue 20): stamps from the future, a clock that restarts, and a
rejected setpoint, through the real nodes (docs/reliability.md §1, §2).

* The tester's sequence: a realtime run near t = 2 s receives seven odometries with invalid values
  stamped 1000–1010 s and one valid odometry with its setpoint stamped 1011 s (a source whose stamps
  lie). The old controller evaluated the valid one, took 1011 s as its last tick, and answered every
  real tick after it with zero torque ("older than the last tick evaluated"), forever. Now every one
  of them is rejected, and every tick from 1 s of sim time after them on is answered by the law.
* A second simulator that restarts /clock at 0 in the middle of a run: the controller's clock jumps
  back (rclpy's jump callback) or its odometry runs older than its last tick; it starts over and the
  new run's ticks are answered by the law within 1 s of sim time.
* A NaN or +Inf setpoint followed by the odometry of its stamp (and the other order): the tick is
  answered at once with zero torque, not after setpoint_timeout.
"""
import math
import time

import numpy as np
import pytest
import rclpy
from nav_msgs.msg import Odometry
from rclpy.parameter import Parameter

from hippo_controller.controller_node import ControllerNode
from hippo_core.reference import InfinityReference
from hippo_msgs.msg import ControllerState, MotorCommands, TrajectorySetpoint
from hippo_ros.common import RELIABLE, make_executor, ns_from_stamp, stamp_from_ns
from hippo_sim.simulator_node import SimulatorNode
from ros_harness import LATE_JOINER, close, domain_id, params

S = 1_000_000_000


def _odometry(ns, problem=None):
    o = Odometry()
    o.header.stamp = stamp_from_ns(ns)
    o.pose.pose.orientation.w = 1.0
    if problem == "nan":
        o.pose.pose.position.x = math.nan
    elif problem == "+inf":
        o.twist.twist.linear.y = math.inf
    elif problem == "-inf":
        o.pose.pose.orientation.z = -math.inf
    elif problem == "zero quaternion":
        o.pose.pose.orientation.w = 0.0
    return o


def _setpoint(ns, x=0.0):
    m = TrajectorySetpoint()
    m.header.stamp = stamp_from_ns(ns)
    m.position.x = x
    return m


def test_odometry_from_the_future_never_stalls_a_realtime_run(suite_factory):
    s = suite_factory(sim={"mode": "realtime", "real_time_factor": 2.0, "duration": 0.0},
               ctl={"control_law": "concave_passive"})
    inj = s.add(rclpy.create_node("injector", context=s.ctx))
    odo = inj.create_publisher(Odometry, "odometry", RELIABLE)
    sp = inj.create_publisher(TrajectorySetpoint, "setpoint", RELIABLE)
    s.spin_until(lambda: odo.get_subscription_count() > 0 and sp.get_subscription_count() > 0 and s.sim.k > 200,
                 timeout=60.0)
    for i, problem in enumerate(("nan", "+inf", "-inf", "zero quaternion", "nan", "+inf", "zero quaternion")):
        odo.publish(_odometry(1000 * S + i * S // 2, problem))
    sp.publish(_setpoint(1011 * S, 1.0))          # a valid tick stamped 1011 s: the one that used to stall it
    odo.publish(_odometry(1011 * S))
    s.spin_until(lambda: s.ctl.invalid_inputs >= 8, timeout=10.0, what="the eight rejections")
    t_injected = s.sim.k * 10_000_000
    s.spin_until(lambda: s.sim.k * 10_000_000 > t_injected + 3 * S, timeout=60.0)
    after = [(ns, valid) for ns, _, valid, _ in s.probe.state if t_injected + S <= ns < 1000 * S]
    assert len(after) >= 150, len(after)                        # two seconds of ticks, 100 Hz
    assert all(valid for _, valid in after), [ns for ns, v in after if not v][:10]
    assert s.ctl.future_stamps == 9 and s.ctl.restarts == 0       # the eight odometries and the setpoint
    assert s.ctl.controller.last_tick_ns < 1000 * S                # never the last tick
    zero = {ns for ns, _, valid, _ in s.probe.state if not valid and ns >= 1000 * S}
    assert len(zero) == 8                                          # each answered with zero torque, flagged
    assert s.sim.future_commands == 8          # which the simulator, near t = 3 s, rejects as from its future


def test_a_second_simulator_restarting_the_clock(suite_factory):
    """Sim A runs to 3 s and ends; sim B (its own participant) starts at t = 0 and runs 2 s."""
    s = suite_factory(sim={"duration": 3.0}, ctl={"control_law": "concave_passive"})
    s.run_to_end()
    a_states = len(s.probe.state)
    assert s.ctl.controller.last_tick_ns == 3 * S
    ctx_b = rclpy.Context()
    rclpy.init(context=ctx_b, domain_id=s.ctx.get_domain_id())
    ex_b = make_executor(ctx_b)
    sim_b = SimulatorNode(context=ctx_b, parameter_overrides=params({"duration": 2.0}))
    ex_b.add_node(sim_b)
    try:
        deadline = time.monotonic() + 120.0
        while not sim_b.done:
            assert time.monotonic() < deadline, f"sim B did not finish (k = {sim_b.k})"
            s.executor.spin_once(timeout_sec=0.0)
            ex_b.spin_once(timeout_sec=0.001)
        end = time.monotonic() + 1.0
        while time.monotonic() < end and not any(ns == 2 * S for ns, *_ in s.probe.state[a_states:]):
            s.executor.spin_once(timeout_sec=0.01)
        states = s.probe.state[a_states:]
        assert s.ctl.restarts >= 1
        late = [(ns, valid) for ns, _, valid, _ in states if ns >= S]
        assert len({ns for ns, _ in late}) == 101                   # 1.00 .. 2.00 s
        assert all(valid for _, valid in late), [ns for ns, v in late if not v][:10]
        # and B tracks: the reference is followed again from its own start
        target = InfinityReference().sample(2.0)[0]
        assert np.linalg.norm(sim_b.x[0:3] - target) < 0.5 * np.linalg.norm(target)
        assert sim_b.summary()["zero_torque_ticks"] == 0 and sim_b.rejected_commands == 0
    finally:
        close(ctx_b, ex_b, (sim_b,))


class _Bench:
    """A controller alone, fed by hand: odometry and setpoints in, commands and states out."""

    def __init__(self, overrides):
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=domain_id())
        self.ex = make_executor(self.ctx)
        self.ctl = ControllerNode(context=self.ctx, parameter_overrides=[Parameter(k, value=v)
                                                                        for k, v in overrides.items()])
        self.probe = rclpy.create_node("probe", context=self.ctx)
        self.odom = self.probe.create_publisher(Odometry, "odometry", RELIABLE)
        self.sp = self.probe.create_publisher(TrajectorySetpoint, "setpoint", RELIABLE)
        self.cmds, self.states = {}, {}
        subs = [self.probe.create_subscription(MotorCommands, "motor_commands", self._on_cmd, LATE_JOINER),
                self.probe.create_subscription(ControllerState, "controller_state", self._on_state, LATE_JOINER)]
        for n in (self.ctl, self.probe):
            self.ex.add_node(n)
        self.spin_until(lambda: self.odom.get_subscription_count() > 0 and self.sp.get_subscription_count() > 0
                        and all(sub.get_publisher_count() > 0 for sub in subs), 20.0)

    def _on_cmd(self, m):
        self.cmds.setdefault(ns_from_stamp(m.header.stamp), list(m.torque))

    def _on_state(self, m):
        self.states.setdefault(ns_from_stamp(m.header.stamp), m.valid_input)

    def spin_until(self, pred, timeout):
        deadline = time.monotonic() + timeout
        while not pred():
            if time.monotonic() > deadline:
                raise TimeoutError("condition not reached in time")
            self.ex.spin_once(timeout_sec=0.01)

    def close(self):
        close(self.ctx, self.ex, (self.ctl, self.probe))


@pytest.fixture
def bench():
    b = _Bench({"control_law": "passive", "setpoint_timeout": 30.0})
    yield b
    b.close()


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_a_rejected_setpoint_answers_its_tick_at_once(bench, bad):
    b = bench
    b.sp.publish(_setpoint(0, 0.5))
    b.odom.publish(_odometry(0))
    b.spin_until(lambda: 0 in b.states, 10.0)
    assert b.states[0] is True
    # the setpoint first, then its odometry
    b.sp.publish(_setpoint(10_000_000, bad))
    b.spin_until(lambda: b.ctl.invalid_inputs >= 1, 10.0)
    t0 = time.monotonic()
    b.odom.publish(_odometry(10_000_000))
    b.spin_until(lambda: 10_000_000 in b.states, 10.0)           # far below setpoint_timeout = 30 s
    assert b.states[10_000_000] is False and b.cmds[10_000_000] == [0.0] * 4
    # the odometry first (waiting for its setpoint), then the bad setpoint
    b.odom.publish(_odometry(20_000_000))
    end = time.monotonic() + 0.2
    while time.monotonic() < end:                                # it arrives and waits for its setpoint
        b.ex.spin_once(timeout_sec=0.01)
    assert 20_000_000 not in b.states
    b.sp.publish(_setpoint(20_000_000, bad))
    b.spin_until(lambda: 20_000_000 in b.states, 10.0)
    assert b.states[20_000_000] is False and b.cmds[20_000_000] == [0.0] * 4
    assert time.monotonic() - t0 < 10.0
    # and the next good tick is the law's again
    b.sp.publish(_setpoint(30_000_000, 0.5))
    b.odom.publish(_odometry(30_000_000))
    b.spin_until(lambda: 30_000_000 in b.states, 10.0)
    assert b.states[30_000_000] is True and b.ctl.controller.last_tick_ns == 30_000_000


def test_a_future_setpoint_is_ignored_and_a_source_that_restarts_is_followed(bench):
    b = bench
    for k in range(3):
        b.sp.publish(_setpoint(k * 10_000_000, 0.5))
        b.odom.publish(_odometry(k * 10_000_000))
    b.spin_until(lambda: len(b.states) >= 3, 10.0)
    # a setpoint far ahead of the node's (wall) clock: not stored
    b.sp.publish(_setpoint(b.ctl.get_clock().now().nanoseconds + 3600 * S, 9.0))
    b.spin_until(lambda: b.ctl.future_stamps >= 1, 10.0)
    # the source restarts its stamps at 0: 4 stale ticks get zero torque, the 5th starts over
    for k in range(8):
        b.sp.publish(_setpoint(k * 1_000_000 + 1, 0.5))
        b.odom.publish(_odometry(k * 1_000_000 + 1))
        b.spin_until(lambda: k * 1_000_000 + 1 in b.states, 10.0)
    valid = [b.states[k * 1_000_000 + 1] for k in range(8)]
    assert valid == [False] * 4 + [True] * 4 and b.ctl.restarts == 1
