"""The vehicle's senses through ROS (issue 19, docs/sensing.md §5): the simulator publishes imu,
pressure, vision_pose and sensor_tick instead of odometry, the estimator node makes the odometry, and
a lockstep run with vision equals the headless run of the same seed to 1e-9 m."""
import time

import numpy as np
import pytest
from geometry_msgs.msg import PoseWithCovarianceStamped, Vector3Stamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import FluidPressure, Imu

from hippo_core.conventions import YawUnwrapper, state_from_odometry
from hippo_core.design import make_design
from hippo_experiments.headless import Scenario, controller_design, run
from hippo_ros.common import RELIABLE, ns_from_stamp
from ros_harness import Suite

DURATION = 6.0


def _sensed_lockstep(seed, sensing="vision", duration=DURATION, process="nominal", reference=None, current="",
                     sim=None, ctl=None, est=None):
    shared = {"sensing": sensing}
    reference = reference or {}            # the reference node's and the controller's trajectory parameters
    s = Suite(sim={"duration": duration, "disturbance": True, "seed": seed, "current": current, **shared, **(sim or {})},
              ctl={"control_law": "concave_passive", "design": "robust", "estimator_process": process, **shared,
                   **reference, **(ctl or {})},
              est={"estimator_process": process, **shared, **(est or {})}, ref=dict(reference))
    truth, got = [], {"imu": [], "pressure": [], "vision_pose": [], "estimated_current": []}
    node = s.probe.node
    node.create_subscription(Vector3Stamped, "estimated_current", lambda m: got["estimated_current"].append(
        (ns_from_stamp(m.header.stamp), (m.vector.x, m.vector.y, m.vector.z))), RELIABLE)
    node.create_subscription(Odometry, "ground_truth/odometry", lambda m: truth.append((ns_from_stamp(m.header.stamp), m)),
                             RELIABLE)
    for topic, typ in (("imu", Imu), ("pressure", FluidPressure), ("vision_pose", PoseWithCovarianceStamped)):
        node.create_subscription(typ, topic, lambda m, t=topic: got[t].append(ns_from_stamp(m.header.stamp)), RELIABLE)
    try:
        s.run_to_end()
        n = int(round(duration / 0.01)) + 1
        s.spin_until(lambda: len({ns for ns, _ in truth}) >= n, timeout=30, what="every true state")
        yaw, seen = YawUnwrapper(), {}
        for ns, m in sorted(truth, key=lambda p: p[0]):
            seen.setdefault(ns, state_from_odometry(m, yaw))
        T = np.array([seen[k] for k in sorted(seen)])
        _, X = s.probe.odometry_array()
        got["controller"] = {"missing_currents": s.ctl.missing_currents, "invalid_inputs": s.ctl.invalid_inputs}
        return T, X, got, s.sim.summary(), s.est.ticks
    finally:
        s.close()


@pytest.mark.ros
def test_lockstep_with_vision_equals_headless():
    T, X, got, summary, est_ticks = _sensed_lockstep(3)
    r = run(Scenario(law="concave_passive", mode="sampled", duration=DURATION, disturbance=True, seed=3,
                     design=make_design("robust"), sensing="vision"))
    assert T.shape == r.state.shape
    assert np.max(np.abs(T[:, :3] - r.state[:, :3])) < 1e-9           # the true states agree
    assert np.max(np.abs(X[:, :3] - r.estimate[:, :3])) < 1e-9        # and the estimator's odometry
    # the sensors at their rates: the IMU and the depth every tick, the fixes at 10 Hz, 100 ms late
    assert len(set(got["imu"])) == len(set(got["pressure"])) == T.shape[0]
    fixes = sorted(set(got["vision_pose"]))
    assert fixes and fixes[0] == 0 and all(b - a >= 100_000_000 for a, b in zip(fixes, fixes[1:]))
    assert est_ticks >= T.shape[0] - 1 and summary["zero_torque_ticks"] == 0


@pytest.mark.ros
def test_lockstep_with_a_plant_declared_off_the_model_equals_headless():
    """The robust process noise on both nodes: the controller designs for that filter's σ with the
    off-model guidance cap (design_for_sensing), as the headless runner does, to 1e-9 m."""
    duration = 2.0
    T, X, _, summary, _ = _sensed_lockstep(4, duration=duration, process="robust")
    r = run(Scenario(law="concave_passive", mode="sampled", duration=duration, disturbance=True, seed=4,
                     design=make_design("robust"), sensing="vision", estimator_process="robust"))
    assert np.max(np.abs(T[:, :3] - r.state[:, :3])) < 1e-9
    assert np.max(np.abs(X[:, :3] - r.estimate[:, :3])) < 1e-9
    nominal = run(Scenario(law="concave_passive", mode="sampled", duration=duration, disturbance=True, seed=4,
                           design=make_design("robust"), sensing="vision"))
    assert np.max(np.abs(nominal.state[:, :3] - r.state[:, :3])) > 1e-6     # the process noise does matter
    assert summary["zero_torque_ticks"] == 0


@pytest.mark.ros
def test_lockstep_with_vision_on_the_stacks_thrusters_equals_headless():
    """Vision on the stack's thrusters (curve, dead band, rotor lag, 110 ms delay) with the ``hippocampus``
    allocation and the 11-tick prediction: the estimator node lags the rotor as the headless loop's
    estimator, and the controller node's design assumes the thrusters' lag as the headless one, to 1e-9 m
    (docs/hippocampus.md §12)."""
    duration = 2.0
    T, X, _, summary, _ = _sensed_lockstep(5, duration=duration, sim={"thrusters": "hippocampus"},
                                           ctl={"allocation": "hippocampus", "predict_ticks": 11},
                                           est={"allocation": "hippocampus", "command_delay_ticks": 11})
    r = run(Scenario(law="concave_passive", mode="sampled", duration=duration, disturbance=True, seed=5,
                     design=make_design("robust"), sensing="vision", thrusters="hippocampus",
                     allocation="hippocampus", predict=True))
    assert T.shape == r.state.shape and summary["zero_torque_ticks"] == 0
    assert np.max(np.abs(T[:, :3] - r.state[:, :3])) < 1e-9
    assert np.max(np.abs(X[:, :3] - r.estimate[:, :3])) < 1e-9
    assert np.max(np.abs(r.state[-1, :3])) > 0.05          # it moved (after the 110 ms delay)


@pytest.mark.ros
def test_lockstep_with_the_current_state_in_a_current_equals_headless(tmp_path):
    """vision with the estimator's current state (docs/sensing.md §2, "A current state") on a plant in a
    0.2 m/s current: the 27-state kernel on the node is the headless loop's to 1e-8 m, and the node
    publishes its v̂_c on ``estimated_current`` once per tick, which the controller node takes into its
    model tick by tick as the headless loop does (docs/currents.md §3; none missed). (1e-8, not the 24-state runs' 1e-9: the
    fix's yaw reaches the node as a quaternion, a round trip of ~1e-16 rad, and the 27-state filter's
    first fix, v̂_c not yet observable at rest, turns such a perturbation into ~1e-10 m where the
    24-state one gives ~1e-15 m; measured 2.3e-9 m after 2 s. The headless loop and the kernel called
    tick by tick from Python are equal bit for bit, docs/sensing.md §2.)"""
    profile = tmp_path / "vision_current.yaml"
    profile.write_text("base: vision\nestimator_current_walk: 0.01\n")
    duration = 2.0
    T, X, got, summary, _ = _sensed_lockstep(6, str(profile), duration, current="0.2,45")
    r = run(Scenario(law="concave_passive", mode="sampled", duration=duration, disturbance=True, seed=6,
                     design=make_design("robust"), sensing=str(profile), current="0.2,45"))
    assert np.max(np.abs(T[:, :3] - r.state[:, :3])) < 1e-8
    assert np.max(np.abs(X[:, :3] - r.estimate[:, :3])) < 1e-8
    still = run(Scenario(law="concave_passive", mode="sampled", duration=duration, disturbance=True, seed=6,
                         design=make_design("robust"), sensing="vision", current="0.2,45"))
    assert np.max(np.abs(still.estimate[:, :3] - r.estimate[:, :3])) > 1e-6     # the current state does matter
    vc = dict(got["estimated_current"])
    assert len(vc) >= T.shape[0] - 1 and any(v != (0.0, 0.0, 0.0) for v in vc.values())
    assert summary["zero_torque_ticks"] == 0
    assert got["controller"] == {"missing_currents": 0, "invalid_inputs": 0}


@pytest.mark.ros
def test_lockstep_with_an_imu_faster_than_the_tick_equals_headless(tmp_path):
    """An IMU at 200 Hz on the 100 Hz tick: two samples per tick, the one between the ticks stamped when
    it was taken, and the lockstep run still the headless one (the estimator splits its time update)."""
    profile = tmp_path / "vision_imu200.yaml"
    profile.write_text("base: vision\nimu_rate: 200.0\n")
    duration = 2.0
    T, X, got, summary, _ = _sensed_lockstep(5, str(profile), duration)
    r = run(Scenario(law="concave_passive", mode="sampled", duration=duration, disturbance=True, seed=5,
                     design=make_design("robust"), sensing=str(profile)))
    assert np.max(np.abs(T[:, :3] - r.state[:, :3])) < 1e-9
    assert np.max(np.abs(X[:, :3] - r.estimate[:, :3])) < 1e-9
    imu = sorted(set(got["imu"]))
    n = T.shape[0]
    assert len(imu) == 2 * n - 1 and np.all(np.diff(imu) == 5_000_000)      # every 5 ms from t = 0


@pytest.mark.ros
def test_lockstep_with_the_tag_field_equals_headless():
    """The apriltag profile on the paper's curve: fixes while a tag of the field is in the camera's view,
    none once the vehicle has left it (docs/sensing.md §1), the lockstep run still the headless one."""
    duration = 4.0
    T, X, got, summary, _ = _sensed_lockstep(6, "apriltag", duration)
    r = run(Scenario(law="concave_passive", mode="sampled", duration=duration, disturbance=True, seed=6,
                     design=make_design("robust"), sensing="apriltag"))
    assert np.max(np.abs(T[:, :3] - r.state[:, :3])) < 1e-9
    assert np.max(np.abs(X[:, :3] - r.estimate[:, :3])) < 1e-9
    fixes = sorted(set(got["vision_pose"]))
    # the curve leaves the field within 2 s (the Markov outages of before kept fixes coming to the end)
    assert fixes and fixes[0] == 0 and fixes[-1] < 2_500_000_000
    assert len(fixes) + r.sensor_counts["lost"] >= int(duration * 10) - 1    # every frame a fix or lost
    assert summary["zero_torque_ticks"] == 0


@pytest.mark.ros
def test_lockstep_on_the_tank_curve_takes_the_headless_guidance_cap():
    """The apriltag profile on its tank curve, the trajectory given to the reference node and the
    controller as the launcher does: the controller node's design takes the guidance cap of that curve's
    speed (8.22 1/s, docs/sensing.md §3 item 4) as the headless runner does, so the lockstep run is the
    headless one to 1e-9 m (a node designing for another speed, e.g. uncapped, would part from it)."""
    duration = 3.0
    tank = {"ax": 0.6, "ay": 1.2, "trajectory_params": "z_rate=0"}
    T, X, got, summary, _ = _sensed_lockstep(6, "apriltag", duration, reference=tank)
    s = Scenario(law="concave_passive", mode="sampled", duration=duration, disturbance=True, seed=6,
                 design=make_design("robust"), sensing="apriltag", ax=0.6, ay=1.2, z_rate=0.0, period=60.0)
    assert controller_design(s).guidance_gain == pytest.approx(8.22, abs=0.01)
    r = run(s)
    assert np.max(np.abs(T[:, :3] - r.state[:, :3])) < 1e-9
    assert np.max(np.abs(X[:, :3] - r.estimate[:, :3])) < 1e-9
    assert len(set(got["vision_pose"])) >= int(duration * 10) - 1        # over the field: a fix every frame
    assert summary["zero_torque_ticks"] == 0


@pytest.mark.ros
def test_a_recorded_sensed_run_keeps_the_senses_and_is_analysed_on_the_truth(tmp_path):
    """A recorded lockstep run with vision: the bag holds imu, pressure, vision_pose and sensor_tick
    beside the estimator's odometry and the truth, and the analysis's states are the truth (the headless
    run's to 1e-9 m), not the estimate."""
    from hippo_bag.analysis import load_run
    from hippo_bag.reader import read_bag

    bag, duration = str(tmp_path / "sensed"), 2.0
    shared = {"sensing": "vision"}
    s = Suite(sim={"duration": duration, "disturbance": True, "seed": 4, "wait_for_recorder": True, **shared},
              ctl={"control_law": "concave_passive", "design": "robust", **shared}, est=dict(shared),
              rec={"path": bag})
    try:
        s.run_to_end()
    finally:
        s.close()                                   # the recorder finalizes its bag
    data = read_bag(bag)
    stamps = {t: sorted({ns for ns, _ in m}) for t, m in data.messages.items()}
    n = int(round(duration / 0.01)) + 1
    assert len(stamps["/imu"]) == len(stamps["/pressure"]) == len(stamps["/sensor_tick"]) == n
    fixes = stamps["/vision_pose"]
    assert fixes[0] == 0 and all(b - a >= 100_000_000 for a, b in zip(fixes, fixes[1:]))
    assert len(stamps["/odometry"]) == len(stamps["/ground_truth/odometry"]) == n
    r = run(Scenario(law="concave_passive", mode="sampled", duration=duration, disturbance=True, seed=4,
                     design=make_design("robust"), sensing="vision"))
    run_data = load_run(bag)
    assert np.max(np.abs(run_data.state[:, :3] - r.state[:, :3])) < 1e-9
    assert np.max(np.abs(run_data.state[:, :3] - r.estimate[:, :3])) > 1e-4      # (the estimate is not the truth)


@pytest.mark.ros
def test_a_recorded_run_in_a_current_keeps_the_water_the_controller_took(tmp_path):
    """A recorded lockstep run with the estimator's current state in a 0.2 m/s current: the bag holds the
    simulator's ``current`` (the truth) and the estimator's ``estimated_current`` (what the controller's
    model took, docs/currents.md §3) at every tick, and the analysis's states are the headless run's."""
    from hippo_bag.analysis import load_run
    from hippo_bag.reader import read_bag

    bag, duration = str(tmp_path / "water"), 2.0
    shared = {"sensing": "vision_current"}
    s = Suite(sim={"duration": duration, "disturbance": True, "seed": 4, "wait_for_recorder": True,
                   "current": "0.2,45", **shared},
              ctl={"control_law": "concave_passive", "design": "robust", **shared}, est=dict(shared),
              rec={"path": bag})
    try:
        s.run_to_end()
    finally:
        s.close()
    data = read_bag(bag)
    n = int(round(duration / 0.01)) + 1
    for topic, count in (("/current", n - 1), ("/estimated_current", n), ("/odometry", n)):
        assert len({ns for ns, _ in data.messages[topic]}) == count, topic     # (current: over each tick)
    truth = {tuple(round(v, 12) for v in (m.vector.x, m.vector.y, m.vector.z)) for _, m in data.messages["/current"]}
    assert truth == {(round(0.2 * np.cos(np.radians(45)), 12), round(0.2 * np.sin(np.radians(45)), 12), 0.0)}
    assert any(abs(m.vector.x) > 1e-3 for _, m in data.messages["/estimated_current"])
    r = run(Scenario(law="concave_passive", mode="sampled", duration=duration, disturbance=True, seed=4,
                     design=make_design("robust"), sensing="vision_current", current="0.2,45"))
    assert np.max(np.abs(load_run(bag).state[:, :3] - r.state[:, :3])) < 1e-8


@pytest.mark.ros
@pytest.mark.parametrize("imu_rate", [100.0, 200.0])
def test_any_source_estimator_ticks_on_a_vehicles_imu(tmp_path, imu_rate):
    """sync:=any_source, the IMU's stamps not on the ticks' (a vehicle's IMU, 3 ms off the 10 ms grid): an
    IMU at the tick rate makes one odometry per sample, one twice as fast one per second sample (the
    sample between is the one before the tick's in its time update)."""
    import rclpy
    from hippo_estimation.estimator_node import EstimatorNode
    from hippo_ros.common import PUBLISHED, make_executor, stamp_from_ns
    from ros_harness import close, domain_id, params

    profile = tmp_path / "imu.yaml"
    profile.write_text(f"base: vision\nimu_rate: {imu_rate}\n")
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain_id())
    ex = make_executor(ctx)
    est = EstimatorNode(context=ctx, parameter_overrides=params({"sensing": str(profile), "sync": "any_source"}))
    node = rclpy.create_node("vehicle_imu", context=ctx)
    got = []
    node.create_subscription(Odometry, "odometry", lambda m: got.append(ns_from_stamp(m.header.stamp)), RELIABLE)
    pub = node.create_publisher(Imu, "imu", PUBLISHED)
    for n in (est, node):
        ex.add_node(n)
    try:
        deadline = time.monotonic() + 20.0
        while pub.get_subscription_count() == 0 or est.count_publishers("/odometry") == 0 or \
                node.count_subscribers("/odometry") == 0:
            assert time.monotonic() < deadline, "discovery"
            ex.spin_once(timeout_sec=0.05)
        step = int(round(1e9 / imu_rate))
        stamps = [3_000_000 + i * step for i in range(20)]
        for ns in stamps:
            m = Imu()
            m.header.stamp = stamp_from_ns(ns)
            m.linear_acceleration.z = -9.81
            pub.publish(m)
        want = stamps if imu_rate == 100.0 else stamps[1::2]
        deadline = time.monotonic() + 20.0
        while len(got) < len(want) and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.05)
        assert got == want and est.rejected == 0
    finally:
        close(ctx, ex, [est, node])
