"""The vehicle's senses through ROS (issue 19, docs/sensing.md §5): the simulator publishes imu,
pressure, vision_pose and sensor_tick instead of odometry, the estimator node makes the odometry, and
a lockstep run with vision equals the headless run of the same seed to 1e-9 m."""
import numpy as np
import pytest
from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import FluidPressure, Imu

from hippo_core.conventions import YawUnwrapper, state_from_odometry
from hippo_core.design import make_design
from hippo_experiments.headless import Scenario, run
from hippo_ros.common import RELIABLE, ns_from_stamp
from ros_harness import Suite

DURATION = 6.0


def _sensed_lockstep(seed, sensing="vision"):
    shared = {"sensing": sensing}
    s = Suite(sim={"duration": DURATION, "disturbance": True, "seed": seed, **shared},
              ctl={"control_law": "concave_passive", "design": "robust", **shared}, est=dict(shared))
    truth, got = [], {"imu": [], "pressure": [], "vision_pose": []}
    node = s.probe.node
    node.create_subscription(Odometry, "ground_truth/odometry", lambda m: truth.append((ns_from_stamp(m.header.stamp), m)),
                             RELIABLE)
    for topic, typ in (("imu", Imu), ("pressure", FluidPressure), ("vision_pose", PoseWithCovarianceStamped)):
        node.create_subscription(typ, topic, lambda m, t=topic: got[t].append(ns_from_stamp(m.header.stamp)), RELIABLE)
    try:
        s.run_to_end()
        n = int(round(DURATION / 0.01)) + 1
        s.spin_until(lambda: len({ns for ns, _ in truth}) >= n, timeout=30, what="every true state")
        yaw, seen = YawUnwrapper(), {}
        for ns, m in sorted(truth, key=lambda p: p[0]):
            seen.setdefault(ns, state_from_odometry(m, yaw))
        T = np.array([seen[k] for k in sorted(seen)])
        _, X = s.probe.odometry_array()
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
