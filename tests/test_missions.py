"""Missions other than the infinity curve (docs/trajectories.md): headless closed loops per family, the
command line, and the reference node publishing one."""
import json
import time

import numpy as np
import pytest

from hippo_core.design import make_design
from hippo_experiments.headless import Scenario, ScenarioError, run
from hippo_experiments.headless_cli import main as headless_main

ROBUST = make_design("robust")
FAMILIES = {
    "circle": ("circle", ("radius=3", "speed=0.8")),
    "helix": ("helix", ("radius=2", "speed=0.6", "pitch=0.6")),
    "lawnmower": ("lawnmower", ("legs=3", "leg=6", "spacing=3", "turn_radius=1.5", "speed=0.7")),
    "waypoints": None,
}


def _wp_file(tmp_path):
    f = tmp_path / "box.csv"
    f.write_text("x,y,z\n0,0,0\n5,1,0.3\n6,5,0.6\n1,4,0.3\n0,0,0\n")      # closed: repeats
    return str(f)


@pytest.mark.parametrize("family", list(FAMILIES))
def test_each_family_is_followed_in_closed_loop(tmp_path, family):
    """C-Passive, robust design, tank noise, 100 Hz, 30 s: the error after 20 s is a few cm, as on the
    infinity curve; and the reference the loop logged is the trajectory's."""
    spec, params = FAMILIES[family] or (f"waypoints:{_wp_file(tmp_path)}", ("speed=0.6", "accel=0.3"))
    s = Scenario(law="concave_passive", mode="sampled", duration=30.0, design=ROBUST, odom_noise="tank",
                 trajectory=spec, trajectory_params=params, log_rate_hz=10.0)
    r = run(s)
    assert r.diverged_at is None
    assert r.metrics["mean_after_20s"] < 0.05, r.metrics
    ref = s.reference.sample_many(r.t_log)[:, 0:3]
    assert np.array_equal(ref, r.ref)
    assert r.summary()["trajectory"]["name"] == spec.split(":")[0]


def test_cli_trajectory_options(tmp_path, capsys):
    code = headless_main(["--mode", "sampled", "--duration", "2", "--law", "pd", "--json", "--trajectory", "circle",
                          "--trajectory-param", "radius=2", "--trajectory-param", "speed=0.5"])
    assert code == 0
    out = capsys.readouterr()
    summary = json.loads(out.out.strip().splitlines()[-1])
    assert summary["trajectory"] == {"name": "circle", "file": None,
                                     "params": {"radius": 2.0, "speed": 0.5, "direction": 1.0, "depth": 0.0}}
    assert "peak speed 0.500 m/s" in out.err and "feasible" in out.err
    # infinity's parameters are the scenario's a_x, a_y: one scenario either way
    assert headless_main(["--mode", "sampled", "--duration", "1", "--law", "pd", "--json",
                          "--trajectory-param", "ax=3"]) == 0
    assert json.loads(capsys.readouterr().out.strip())["ax"] == 3.0
    bad = tmp_path / "one.yaml"
    bad.write_text("- [1, 2, 3]\n")
    assert headless_main(["--mode", "sampled", "--duration", "1", "--trajectory", f"waypoints:{bad}"]) == 2
    assert f"waypoint file '{bad}': 1 point(s)" in capsys.readouterr().err
    with pytest.raises(ScenarioError, match="no parameter 'radius'"):
        Scenario(mode="sampled", trajectory="lawnmower", trajectory_params=("radius=1",)).validate()


@pytest.mark.ros
def test_reference_node_publishes_a_lawnmower_and_lockstep_equals_headless(suite_factory):
    """The reference node on a lawnmower: its setpoints and reference_path are the trajectory's, the
    controller built from the same description holds the same one, and the lockstep run equals the
    headless run of the scenario to 1e-9 m."""
    from nav_msgs.msg import Path

    from hippo_msgs.msg import TrajectorySetpoint
    from hippo_ros.common import LATCHED, RELIABLE, ns_from_stamp

    params = "legs=2,leg=1,spacing=2,turn_radius=1,speed=0.8"
    desc = {"trajectory": "lawnmower", "trajectory_params": params}
    s = suite_factory(sim={"duration": 4.0}, ctl={"control_law": "passive", **desc}, ref=desc)
    paths, sps = [], []
    s.probe.node.create_subscription(Path, "reference_path", paths.append, LATCHED)
    s.probe.node.create_subscription(TrajectorySetpoint, "setpoint", sps.append, RELIABLE)
    s.run_to_end()
    s.spin_until(lambda: len(paths) == 1, timeout=10.0, what="reference_path")
    tr = s.ref.reference
    assert tr.name == "lawnmower" and np.array_equal(tr.description, s.ctl.trajectory.description)
    for m in sps[::50]:
        t = ns_from_stamp(m.header.stamp) / 1e9
        p, v, a = tr.sample(t)
        assert np.array_equal([m.position.x, m.position.y, m.position.z], p)
        assert np.array_equal([m.velocity.x, m.velocity.y, m.velocity.z], v)
    for ps in paths[0].poses[::20]:
        t = ps.header.stamp.sec + ps.header.stamp.nanosec / 1e9
        assert np.allclose([ps.pose.position.x, ps.pose.position.y, ps.pose.position.z], tr.sample(t)[0], atol=1e-9)
    t, X = s.probe.odometry_array()
    r = run(Scenario(law="passive", mode="sampled", duration=4.0, trajectory="lawnmower",
                     trajectory_params=tuple(params.split(","))))
    assert np.array_equal(t, r.t)
    assert np.max(np.abs(X[:, :3] - r.state[:, :3])) < 1e-9


@pytest.mark.ros
def test_lockstep_waypoints_in_a_current_equal_headless(suite_factory, tmp_path):
    """A waypoint mission in a Gauss–Markov current: the lockstep ROS run equals the headless run to 1e-9 m,
    and the simulator's ``current`` topic carries the current that acted over each tick."""
    from geometry_msgs.msg import Vector3Stamped

    from hippo_core.currents import current_vector, current_walk
    from hippo_core.step import current_update
    from hippo_ros.common import RELIABLE, ns_from_stamp

    spec = f"waypoints:{_wp_file(tmp_path)}"
    cur, walk = "0.2,135", "0.5,0.05"
    s = suite_factory(sim={"duration": 3.0, "current": cur, "current_walk": walk, "seed": 4},
                      ctl={"control_law": "concave_passive"},
                      ref={"trajectory": spec, "trajectory_params": "speed=0.6,accel=0.3"})
    got = []
    s.probe.node.create_subscription(Vector3Stamped, "current", got.append, RELIABLE)
    s.run_to_end()
    s.spin_until(lambda: len(got) >= 300, timeout=10.0, what="the current topic")
    t, X = s.probe.odometry_array()
    r = run(Scenario(law="concave_passive", mode="sampled", duration=3.0, trajectory=spec, seed=4,
                     trajectory_params=("speed=0.6", "accel=0.3"), current=cur, current_walk=walk))
    assert np.array_equal(t, r.t)
    assert np.max(np.abs(X[:, :3] - r.state[:, :3])) < 1e-9
    mu, sigma = current_walk(walk)
    vc, want = np.empty(3), {}
    for k in range(300):
        current_update(k, 10_000_000, 4, current_vector(cur), mu, sigma, 1.0, k == 0, vc)
        want[k * 10_000_000] = vc.copy()
    for m in got:
        ns = ns_from_stamp(m.header.stamp)
        assert m.header.frame_id == "map_ned"
        assert np.array_equal([m.vector.x, m.vector.y, m.vector.z], want[ns])


@pytest.mark.ros
def test_a_recorded_waypoint_run_is_analysed_from_its_bag_alone(tmp_path):
    """A recorded waypoint mission, its file gone: the analysis takes the trajectory from the bag (the
    reference node's parameters, the points from the run metadata), its setpoints are that trajectory's
    X_ref(t), and the summary and report name it; metadata naming another trajectory is a warning."""
    from hippo_bag.analysis import load_run
    from hippo_bag.report import write_report
    from hippo_core.trajectories import read_waypoints
    from ros_harness import Suite

    wp = _wp_file(tmp_path)
    spec, params = f"waypoints:{wp}", "speed=0.6,accel=0.3"
    info = {"law": "passive", "disturbance": "off", "rate_hz": 100.0, "mode": "lockstep", "trajectory": spec,
            "trajectory_params": params, "waypoints": read_waypoints(wp).tolist()}
    bag = str(tmp_path / "run")
    s = Suite(sim={"duration": 1.0, "wait_for_recorder": True}, ctl={"control_law": "passive"},
              ref={"trajectory": spec, "trajectory_params": params},
              rec={"path": bag, "flush_period": 0.5, "run_info": json.dumps(info)})
    try:
        s.run_to_end()
        t_end = time.monotonic() + 0.5
        while time.monotonic() < t_end:
            s.executor.spin_once(timeout_sec=0.02)
    finally:
        s.close()                                    # destroys the recorder: finalizes the bag
    (tmp_path / "box.csv").unlink()
    r = load_run(bag)
    assert r.trajectory is not None and r.trajectory.name == "waypoints" and not r.warnings, r.warnings
    assert r.setpoint_deviation is not None and r.setpoint_deviation < 1e-9 and r.t.size == 101
    assert r.summary()["trajectory"]["params"] == {"speed": 0.6, "accel": 0.3}
    assert "feasible" in r.summary()["feasibility"]
    text = open(write_report([r], str(tmp_path / "report"))).read()
    assert "- trajectory (the reference node's parameters and the points in 'hippo_run'): waypoints accel=0.3 speed=0.6" in text
    # a bag whose metadata names another trajectory than its setpoints follow: a warning, not silence
    from hippo_bag import analysis
    wrong = analysis.trajectory_of({"trajectory": "circle"}, {})[0]
    assert wrong.name == "circle" and analysis.setpoint_deviation(wrong, r.t, r.ref) > 0.1


@pytest.mark.ros
def test_a_received_path_becomes_both_nodes_trajectory(suite_factory):
    """trajectory 'path': a nav_msgs/Path received at run time becomes the reference node's and the controller's
    trajectory alike (the same description, from its header stamp on), reference_path shows it; a Path whose
    poses' stamps go back is rejected by both with a warning and the last valid trajectory kept."""
    from nav_msgs.msg import Path

    from hippo_core.trajectories import path_trajectory
    from hippo_ros.common import LATCHED, RELIABLE
    from ros_harness import path_message

    desc = {"trajectory": "path", "trajectory_params": "speed=0.5,accel=0.2"}
    s = suite_factory(nodes=("controller", "reference"), ctl={"sync": "any_source", **desc}, ref=desc)
    assert not s.ref.reference.sample(5.0)[0].any()                 # before any Path: at rest at the origin
    pub = s.probe.node.create_publisher(Path, "path", RELIABLE)
    shown = []
    s.probe.node.create_subscription(Path, "reference_path", shown.append, LATCHED)
    pts = [(0.0, 0.0, 0.0), (3.0, 1.0, 0.2), (5.0, -1.0, 0.5), (8.0, 0.0, 0.5)]

    def path(stamps):
        return path_message(pts, 2, stamps)

    s.spin_until(lambda: pub.get_subscription_count() >= 2, timeout=10.0, what="the nodes' path subscriptions")
    pub.publish(path([0, 0, 0, 0]))
    s.spin_until(lambda: s.ref.paths == 1 and s.ctl.paths == 1, timeout=10.0, what="the Path at both nodes")
    want = path_trajectory(pts, [0] * 4, 2_000_000_000, {"speed": 0.5, "accel": 0.2})
    assert np.array_equal(s.ref.reference.description, want.description)
    assert np.array_equal(s.ctl.trajectory.description, want.description)
    assert np.allclose(s.ref.reference.sample(2.0)[0], pts[0]) and np.allclose(s.ref.reference.sample(1e4)[0], pts[-1])
    s.spin_until(lambda: any(m.poses and m.poses[0].header.stamp.sec == 2 for m in shown), timeout=10.0,
                 what="reference_path from the Path's start")
    pub.publish(path([0, 3, 2, 4]))                                   # pose 2's stamp goes back
    s.spin_until(lambda: s.ref.rejected_paths == 1 and s.ctl.rejected_paths == 1, timeout=10.0,
                 what="the bad Path's rejection")
    assert np.array_equal(s.ref.reference.description, want.description)
    assert np.array_equal(s.ctl.trajectory.description, want.description)


def _recorded_path_run(tmp_path, name, ctl, nodes, pts, params, duration=2.0):
    """A lockstep run of trajectory 'path' recorded to a bag: the controller (and the reference node, if in
    ``nodes``) and the recorder up first, a latched Path of ``pts`` (stamp 0) published to them, the
    simulator started once every node holds it. Returns (the closed suite, the bag, the live (t, X))."""
    from nav_msgs.msg import Path

    from hippo_ros.common import LATCHED
    from hippo_sim.simulator_node import SimulatorNode
    from ros_harness import Suite, path_message, params as node_params

    desc = {"trajectory": "path", "trajectory_params": params}
    info = {"law": ctl.get("control_law", "passive"), "disturbance": "off", "rate_hz": 100.0, "mode": "lockstep",
            "duration_s": duration, **desc}
    bag = str(tmp_path / name)
    s = Suite(nodes=nodes, ctl={**ctl, **desc}, ref=desc,
              rec={"path": bag, "flush_period": 0.5, "run_info": json.dumps(info), "handshake_timeout": 1.0})
    try:
        pub = s.probe.node.create_publisher(Path, "path", LATCHED)
        readers = 1 + len(nodes)                       # the nodes and the recorder
        s.spin_until(lambda: pub.get_subscription_count() >= readers, timeout=20.0, what="the path subscriptions")
        pub.publish(path_message(pts))
        holders = [n for n in (s.ctl, s.ref) if n is not None]
        s.spin_until(lambda: all(n.paths == 1 for n in holders), timeout=10.0, what="the Path at the nodes")
        s.sim = SimulatorNode(context=s.ctx, parameter_overrides=node_params(
            {"lazy_publishers": False, "duration": duration, "wait_for_recorder": True}))
        s.nodes.insert(0, s.sim)
        s.add(s.sim)
        s.run_to_end()
        t_end = time.monotonic() + 0.5
        while time.monotonic() < t_end:
            s.executor.spin_once(timeout_sec=0.02)
        live = s.probe.odometry_array()
        controller_trajectory = s.ctl.trajectory
    finally:
        s.close()                                     # destroys the recorder: finalizes the bag
    return bag, live, controller_trajectory


@pytest.mark.ros
def test_a_recorded_path_run_is_analysed_from_its_bag_alone(tmp_path):
    """A run of trajectory 'path' (a latched nav_msgs/Path received at run time): the recorder records the Path,
    and the analysis rebuilds the trajectory from the bag with the nodes' own builder, bit for bit the
    controller's; its error equals the headless run on the same points to 1e-9 m. Without the reference node
    (an any-source controller, no setpoints in the bag) the analysis takes the error against that trajectory,
    equal to the live error of the controller's trajectory to 1e-12 m. (Before: the bag had no 'path', the
    trajectory was not rebuilt, and the run without setpoints had no error at all.)"""
    from hippo_bag.analysis import load_run
    from hippo_bag.reader import read_bag

    pts = [(0.0, 0.0, 0.0), (5.0, 1.0, 0.3), (6.0, 5.0, 0.6), (1.0, 4.0, 0.3), (0.0, 0.0, 0.0)]
    params = "speed=0.6,accel=0.3"
    bag, (t, X), ctl_tr = _recorded_path_run(tmp_path, "lockstep", {"control_law": "concave_passive"},
                                             ("controller", "reference"), pts, params)
    assert len(read_bag(bag, ("path",)).topic("path")) == 1
    r = load_run(bag)
    assert r.trajectory is not None and r.trajectory.name == "path", r.warnings
    assert np.array_equal(r.trajectory.description, ctl_tr.description)
    assert not r.warnings, r.warnings
    assert r.setpoint_deviation is not None and r.setpoint_deviation < 1e-12 and r.t.size == 201
    h = run(Scenario(law="concave_passive", mode="sampled", duration=2.0, trajectory="waypoints", waypoints=tuple(pts),
                     trajectory_params=tuple(params.split(","))))
    assert np.array_equal(h.t, r.t)
    want = np.linalg.norm(h.state[:, 0:3] - Scenario(trajectory="waypoints", waypoints=tuple(pts),
                                                     trajectory_params=tuple(params.split(","))).reference
                          .sample_many(h.t)[:, 0:3], axis=1)
    assert np.max(np.abs(r.error - want)) < 1e-9
    assert np.max(np.abs(r.error - h.error)) < 1e-9
    assert "feasible" in r.summary()["feasibility"]

    bag, (t, X), ctl_tr = _recorded_path_run(tmp_path, "any_source", {"control_law": "concave_passive",
                                                                      "sync": "any_source"}, ("controller",), pts, params)
    r = load_run(bag)
    assert r.trajectory is not None and np.array_equal(r.trajectory.description, ctl_tr.description), r.warnings
    live = np.linalg.norm(X[:, 0:3] - ctl_tr.sample_many(t)[:, 0:3], axis=1)
    assert np.array_equal(r.t, t) and r.t.size == 201
    assert np.max(np.abs(r.error - live)) < 1e-12
    assert r.metrics()["rms"] is not None
