"""The node suite in one process (in-process executor): lockstep tracking, agreement with the
headless sampled loop, determinism, law switching through the parameter service, bad input."""
import math
import time

import numpy as np
import pytest
import rclpy
from nav_msgs.msg import Odometry
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient

from hippo_experiments.headless import Scenario, run
from hippo_msgs.msg import MotorCommands, TrajectorySetpoint
from hippo_ros.common import RELIABLE, ns_from_stamp, stamp_from_ns
from ros_harness import domain_id, params


def test_lockstep_suite_tracks(suite_factory):
    s = suite_factory(sim={"duration": 15.0}, ctl={"control_law": "passive"})
    s.run_to_end()
    t, X = s.probe.odometry_array()
    assert s.sim.exit_code == 0 and s.sim.k == 1500
    assert t.size == 1501 and np.allclose(np.diff(t), 0.01)
    ref = np.array([s.ref.reference.sample(tt)[0] for tt in t])
    err = np.linalg.norm(X[:, :3] - ref, axis=1)
    assert np.max(err[t >= 5.0]) < 0.25
    assert s.ctl.ticks == 1501 and s.sim.rejected_commands == 0      # one per odometry, the final state too


@pytest.mark.parametrize("law,dist,rate", [("pd", True, 100.0), ("passive", True, 200.0), ("concave_pd", False, 100.0)])
def test_lockstep_equals_headless_sampled(suite_factory, law, dist, rate):
    """Same law, rate, integrator and disturbance: the ROS pipeline and the headless sampled loop give
    the same trajectory to numerical precision (the only difference: Euler angles travel as a quaternion)."""
    s = suite_factory(sim={"duration": 10.0, "control_period": 1.0 / rate, "disturbance": dist}, ctl={"control_law": law})
    s.run_to_end()
    t, X = s.probe.odometry_array()
    r = run(Scenario(law=law, mode="sampled", rate_hz=rate, duration=10.0, disturbance=dist))
    assert np.array_equal(t, r.t)
    assert np.max(np.abs(X[:, :3] - r.state[:, :3])) < 1e-9
    assert np.max(np.abs(X - r.state)) < 1e-8
    applied = np.array([a for _, a in sorted(s.probe.applied)])
    assert applied.shape == (r.t.size - 1, 4)
    assert np.max(np.abs(applied - r.torque_sat[:-1])) < 1e-6


def test_two_lockstep_runs_are_identical(suite_factory):
    runs = []
    for _ in range(2):
        s = suite_factory(sim={"duration": 5.0, "disturbance": True}, ctl={"control_law": "concave_passive"})
        s.run_to_end()
        runs.append((sorted(s.probe.odom), sorted(s.probe.cmd), sorted(s.probe.applied)))
        s.close()
    assert runs[0] == runs[1]
    assert len(runs[0][0]) == 501


def _set(suite, node_name, name, value):
    client = AsyncParameterClient(suite.probe.node, node_name)
    suite.spin_until(lambda: client.services_are_ready(), timeout=10.0)
    fut = client.set_parameters([Parameter(name, value=value)])
    suite.spin_until(fut.done, timeout=10.0)
    return fut.result().results[0]


def test_law_switch_through_parameter_service(suite_factory):
    s = suite_factory(sim={"duration": 6.0}, ctl={"control_law": "passive"})
    s.spin_until(lambda: s.sim.k >= 200)
    bad = _set(s, "/controller", "control_law", "sliding_mode")
    assert not bad.successful
    assert "valid values: pd, passive, concave_passive, concave_pd, hippocampus, hippocampus_tuned" in bad.reason
    res = _set(s, "/controller", "control_law", "concave_passive")
    assert res.successful
    switched_after = s.ctl.controller.last_tick_ns                # the last tick computed before the switch took
    bad_gain = _set(s, "/controller", "concave_passive.Q1", [8.0, 50.0, 1.0])
    assert not bad_gain.successful and "needs 4 values" in bad_gain.reason
    neg_gain = _set(s, "/controller", "passive.Q2", -1.0)
    assert not neg_gain.successful
    s.run_to_end()
    laws = {ns: law for ns, law, _, _ in s.probe.state}
    before = [law for ns, law in laws.items() if ns <= switched_after]
    after = [law for ns, law in laws.items() if ns > switched_after]
    assert set(before) == {"passive"}              # the invalid value never changed the law
    assert set(after) == {"concave_passive"}       # effective from the very next tick
    assert laws[switched_after + 10_000_000] == "concave_passive"
    t, X = s.probe.odometry_array()
    assert np.all(np.isfinite(X))


def test_out_of_range_override_rejected_at_start():
    from hippo_controller.controller_node import ControllerNode

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain_id())
    try:
        with pytest.raises(Exception, match="valid values: pd, passive"):
            ControllerNode(context=ctx, parameter_overrides=[Parameter("control_law", value="lqr")])
        with pytest.raises(Exception, match="out of range"):
            ControllerNode(context=ctx, parameter_overrides=[Parameter("setpoint_timeout", value=-1.0)])
    finally:
        ctx.try_shutdown()


class FakeController:
    """Answers the simulator's ticks with scripted motor commands."""

    def __init__(self, suite, script):
        self.node = suite.add(rclpy.create_node("fake_controller", context=suite.ctx))
        self.pub = self.node.create_publisher(MotorCommands, "motor_commands", RELIABLE)
        self.node.create_subscription(Odometry, "odometry", self.on_odom, RELIABLE)
        self.script, self.seen = script, set()

    def on_odom(self, msg):
        ns = ns_from_stamp(msg.header.stamp)
        if ns in self.seen:
            return
        self.seen.add(ns)
        k = len(self.seen) - 1
        m = MotorCommands()
        m.header.stamp = msg.header.stamp
        m.torque = self.script(k)
        self.pub.publish(m)


def test_simulator_rejects_bad_commands(suite_factory):
    bad = {0: [math.nan, 0.0, 0.0, 0.0], 1: [1.0, 1.0, 1.0], 2: [math.inf, 0.0, 0.0, 0.0], 3: [1.0] * 5}
    s = suite_factory(sim={"duration": 0.1}, nodes=("simulator",))
    FakeController(s, lambda k: bad.get(k, [1.0, 1.0, 1.0, 1.0]))
    s.run_to_end()
    assert s.sim.rejected_commands == 4 and s.sim.zero_torque_ticks == 4
    applied = dict(s.probe.applied)
    for k in range(4):
        assert applied[k * 10_000_000] == [0.0, 0.0, 0.0, 0.0]      # never applied: zero torque
    assert applied[4 * 10_000_000] == [1.0, 1.0, 1.0, 1.0]
    _, X = s.probe.odometry_array()
    assert np.all(np.isfinite(X)) and X[-1, 6] > 0.0                  # thrust 4 N acted after tick 4


def test_diverging_simulation_stops_with_error(suite_factory):
    x0 = [0.0] * 12
    x0[9] = 1e200                              # p: the quadratic damping overflows at once
    s = suite_factory(sim={"duration": 1.0, "initial_state": x0}, ctl={"control_law": "pd"})
    s.run_to_end(timeout=30.0)
    assert s.sim.exit_code == 1 and s.sim.summary()["diverged"]
    _, X = s.probe.odometry_array()
    assert len(X) == 1                         # the initial state only: nothing non-finite went out


def test_nan_odometry_never_reaches_the_law(suite_factory):
    s = suite_factory(nodes=("controller",))
    pub = s.probe.node.create_publisher(Odometry, "odometry", RELIABLE)
    sp = s.probe.node.create_publisher(TrajectorySetpoint, "setpoint", RELIABLE)
    s.spin_until(lambda: pub.get_subscription_count() > 0 and sp.get_subscription_count() > 0
                 and all(s.probe.subscriptions[t].get_publisher_count() > 0 for t in ("motor_commands", "controller_state")), timeout=10.0)
    for k, bad in enumerate([True, False]):
        o = Odometry()
        o.header.stamp = stamp_from_ns(k * 10_000_000)
        o.pose.pose.orientation.w = 1.0
        if bad:
            o.pose.pose.position.x = math.nan
        m = TrajectorySetpoint()
        m.header.stamp = o.header.stamp
        sp.publish(m)
        pub.publish(o)
    s.spin_until(lambda: len(s.probe.state) >= 2, timeout=10.0)
    first, second = sorted(s.probe.state)
    assert first[2] is False and first[3] == [0.0, 0.0, 0.0, 0.0]      # zero torque, flagged invalid
    assert second[2] is True
    assert s.ctl.invalid_inputs == 1 and len(s.ctl.compute_times) == 1  # the law ran for the valid one only


def test_missing_setpoint_gives_zero_torque(suite_factory):
    """Without a reference node the controller answers each tick with zero torque after its timeout."""
    s = suite_factory(sim={"duration": 0.05, "retransmit_timeout": 5.0},
                      ctl={"setpoint_timeout": 0.05, "setpoint_discovery_timeout": 0.05}, nodes=("simulator", "controller"))
    s.run_to_end(timeout=30.0)
    assert s.sim.k == 5 and all(not valid for _, _, valid, _ in s.probe.state)
    assert s.ctl.invalid_inputs == 6            # 5 ticks and the final state (run_to_end waits for its answer)


@pytest.mark.parametrize("early", ["best_effort", "silent"])
def test_setpoint_source_not_yet_discovered_is_waited_for(suite_factory, early):
    """While no setpoint publisher is matched, a tick waits setpoint_discovery_timeout, not setpoint_timeout:
    a reference discovered late (a loaded machine) still answers tick 0, so a lockstep run stays the same.
    Matched means matched to the controller's reader: a best-effort setpoint publisher, which the graph
    lists but a reliable reader never matches, does not end the wait (the graph's count_publishers did:
    a first run in CI knew the reference 29 s before its setpoints came, and answered zero torque).
    Nor does a matched publisher that has sent nothing yet ("silent": a reference still in its start-up,
    or one that has just gone; the determinism stress test once gave tick 0 zero torque so)."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    from hippo_controller.reference_node import ReferenceNode

    s = suite_factory(sim={"duration": 0.05}, ctl={"setpoint_timeout": 0.6}, nodes=("simulator", "controller"))
    reliability = ReliabilityPolicy.BEST_EFFORT if early == "best_effort" else ReliabilityPolicy.RELIABLE
    pub = s.probe.node.create_publisher(TrajectorySetpoint, "setpoint", QoSProfile(depth=10, reliability=reliability))
    s.spin_until(lambda: s.sim.started, timeout=30.0, what="the simulator's first tick")
    if early == "silent":                           # matched to the controller's reader (the only one)
        s.spin_until(lambda: pub.get_subscription_count() >= 1, timeout=30.0, what="the match")
    t_end = time.monotonic() + 2.0                  # over three setpoint timeouts
    s.spin_until(lambda: time.monotonic() > t_end, timeout=5.0)
    assert s.ctl.count_publishers("/setpoint") >= 1          # the graph has it
    assert s.sim.k == 0 and not s.probe.state and s.ctl.invalid_inputs == 0
    # once matched, tick 0's setpoint comes with the next repeated /clock (the simulator's retransmission,
    # every 0.5 s): a timeout of 0.6 s from the match would race it
    assert s.ctl.set_parameters([Parameter("setpoint_timeout", value=3.0)])[0].successful
    s.nodes.append(s.add(ReferenceNode(context=s.ctx, parameter_overrides=params({"tick_period": 0.01}))))
    s.run_to_end(timeout=60.0)               # (in s.nodes: the suite's close destroys it, its latched path with it)
    assert s.sim.k == 5 and all(valid for _, _, valid, _ in s.probe.state) and s.ctl.invalid_inputs == 0, s.probe.state[:2]


def test_realtime_mode_holds_and_times_out_commands(suite_factory):
    """Realtime: paced by the wall clock; with no controller every tick gets zero torque.

    Pacing is checked where load cannot break the check. The simulator steps once per call of its
    steady-clock timer (period Ts/rtf), and an rcl timer called late skips the periods it missed
    (rcl_timer_call moves its next call to the first period boundary after now) rather than catching up
    in a burst; so sim time never runs ahead of (wall time since the first tick) × rtf by more than one
    period Ts, however loaded the machine. Load only makes a run slower than rtf, so the slow side has a
    loose bound only: real_time_factor > 1.5, which a run that ignored real_time_factor (1x) fails, while
    runs with four busy loops on this 2-core machine still reached 3.6 (unloaded: 4.6 to 5.0). (This
    replaces 0.15 s < wall < 2 s and 3 < real_time_factor < 6, which a loaded machine can break.)"""
    rtf, ts, duration = 5.0, 0.01, 1.0
    s = suite_factory(sim={"mode": "realtime", "real_time_factor": rtf, "duration": duration, "command_timeout": 0.05},
                      nodes=("simulator",))
    seen = []                                          # (stamp ns, wall time it arrived)
    s.probe.node.create_subscription(Odometry, "odometry",
                                     lambda m: seen.append((ns_from_stamp(m.header.stamp), time.monotonic())), RELIABLE)
    t0 = time.monotonic()        # no callback runs outside the spin: the first tick comes after this
    s.run_to_end(timeout=30.0)
    assert s.sim.k == 100 and s.sim.zero_torque_ticks == 100
    assert sorted(ns for ns, _ in seen) == [k * 10_000_000 for k in range(101)]
    ahead = max(ns / 1e9 - (wall - t0) * rtf for ns, wall in seen)
    assert ahead <= ts + 1e-6, f"sim time ran {ahead:.4f} s ahead of wall time x {rtf:g}"
    summ = s.sim.summary()                             # sim / wall from the first tick to the last
    assert summ["sim_time_s"] == duration
    assert 1.5 < summ["real_time_factor"] <= rtf * duration / (duration - ts) + 0.005   # (rounded to 0.01)


def test_reference_path_is_latched_for_late_subscribers(suite_factory):
    """The path goes out once (when the node starts); a subscriber that comes after that publication is
    done still gets it, from the publisher's transient-local history."""
    from nav_msgs.msg import Path
    from rclpy.qos import DurabilityPolicy

    from hippo_ros.common import LATCHED

    s = suite_factory(nodes=("reference",), ref={"path_duration": 60.0, "path_step": 0.5})
    pubs = s.probe.node.get_publishers_info_by_topic("reference_path")
    # (every publisher of the domain's graph: a CI run listed a second 'reference', the one of an earlier
    # test of this process on the same domain id, not yet gone from discovery)
    seen = [(i.node_name, i.qos_profile.durability) for i in pubs]
    assert seen and all(e == ("reference", DurabilityPolicy.TRANSIENT_LOCAL) for e in seen), seen
    first, late = [], []
    s.probe.node.create_subscription(Path, "reference_path", first.append, LATCHED)
    s.spin_until(lambda: len(first) == 1, timeout=10.0)          # the publication is done: a reader has it
    s.probe.node.create_subscription(Path, "reference_path", late.append, LATCHED)
    s.spin_until(lambda: len(late) == 1 and s.ref.count_subscribers("reference_path") >= 2, timeout=10.0)
    assert late[0] == first[0]
    assert len(first) == 1           # the newcomer got the stored copy: a new publication would reach both
    poses = late[0].poses
    assert len(poses) == 121 and late[0].header.frame_id == "map_ned"
    p = poses[15].pose.position                       # t = 7.5 s: x at its peak a_x = 4
    assert abs(p.x - 4.0) < 1e-9 and abs(p.z - 0.75) < 1e-9


def test_gains_file_parameter_and_bad_file(suite_factory, tmp_path):
    import yaml

    from hippo_controller.controller_node import ControllerNode
    from hippo_core.gains import DEFAULT_GAINS_FILE

    doc = yaml.safe_load(open(DEFAULT_GAINS_FILE))
    doc["passive"]["Q1"]["value"] = 4.0
    good = tmp_path / "g.yaml"
    good.write_text(yaml.safe_dump(doc))
    s = suite_factory(nodes=("controller",), ctl={"gains_file": str(good)})
    assert s.ctl.get_parameter("passive.Q1").value == [4.0]
    assert s.ctl.controller.gain_table[0, 1] == 4.0
    doc["passive"]["Q1"]["value"] = -4.0
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(doc))
    with pytest.raises(Exception, match="'Q1' = -4.0 is out of range"):
        ControllerNode(context=s.ctx, parameter_overrides=[Parameter("gains_file", value=str(bad))])


def test_lockstep_latency_and_prediction_equal_headless(suite_factory):
    """Simulator command_delay_ticks = 1, controller predict_ticks = 1: the ROS pipeline equals the
    headless sampled run with the same latency and prediction."""
    s = suite_factory(sim={"duration": 10.0, "disturbance": True, "command_delay_ticks": 1},
                      ctl={"control_law": "concave_passive", "predict_ticks": 1})
    s.run_to_end()
    t, X = s.probe.odometry_array()
    r = run(Scenario(law="concave_passive", mode="sampled", rate_hz=100.0, duration=10.0, disturbance=True,
                     delay_ticks=1, predict=True))
    assert np.array_equal(t, r.t)
    assert np.max(np.abs(X[:, :3] - r.state[:, :3])) < 1e-9
    applied = dict(s.probe.applied)
    assert applied[0] == [0.0, 0.0, 0.0, 0.0]                    # nothing queued yet at the first tick
