"""Measurement: the any-source controller on a Path received at run time (docs/trajectories.md §5).

The source of tests/test_any_source.py (the plant of hippo_core, odometry at 50 Hz with ±2 ms stamp
jitter, epoch-like stamps, paced by the controller's answers) with the controller's trajectory 'path':
a nav_msgs/Path (stamp 0 = the first odometry, reference_time_origin first_odometry) is published
before the first odometry. C-Passive's mean error after 20 s against the headless lockstep figure at
50 Hz on the same points as a waypoint file (the same spline: the same description).
Run: scripts/bench.sh any_source_path   (HIPPO_BENCH_DURATION, 40 s)
"""
import json
import os
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tests"))
DURATION = float(os.environ.get("HIPPO_BENCH_DURATION", "40"))
POINTS = [(0.0, 0.0, 0.0), (5.0, 1.0, 0.3), (6.0, 5.0, 0.6), (1.0, 4.0, 0.3), (0.0, 0.0, 0.0)]
PARAMS = "speed=0.6,accel=0.3"


def main():
    from nav_msgs.msg import Path

    import test_any_source as tas
    from ros_harness import path_message
    from hippo_core.trajectories import path_trajectory
    from hippo_experiments.headless import Scenario, run
    from hippo_ros.common import RELIABLE

    tas._warm_up()
    rig = tas.Rig({**tas.ANY, "control_law": "concave_passive", "reference_time_origin": "first_odometry",
                   "trajectory": "path", "trajectory_params": PARAMS})
    try:
        src = rig.add(tas.JitteredSource(rig.ctx, duration=DURATION, pace="answers"))
        src.ref = path_trajectory(POINTS, [0] * len(POINTS), 0, dict(p.split("=") for p in PARAMS.split(",")))
        pub = src.create_publisher(Path, "path", RELIABLE)
        rig.spin_until(lambda: src.pub.get_subscription_count() >= 1 and src.cmd_sub.get_publisher_count() >= 1
                       and rig.answers.matched() and pub.get_subscription_count() >= 1, what="discovery")
        pub.publish(path_message(POINTS))
        rig.spin_until(lambda: rig.ctl.paths == 1, what="the Path at the controller")
        assert np.array_equal(rig.ctl.trajectory.description, src.ref.description)
        src.begin()
        last = tas.OFFSET_NS + int(src.stamps[-1])
        deadline = time.monotonic() + 10 * DURATION + 60.0
        while not (src.done and last in rig.answers.cmd):
            if time.monotonic() > deadline:
                raise TimeoutError("the run's end not reached")
            rig.ex.spin_once(timeout_sec=src.wait_s())
            if src.is_due():
                for _ in range(10):
                    rig.ex.spin_once(timeout_sec=0.0)
                src.advance()
        t, err = np.array(src.error).T
        mean_any = float(np.mean(err[t >= 20.0]))
    finally:
        rig.close()
    with tempfile.TemporaryDirectory() as tmp:
        f = os.path.join(tmp, "path.csv")
        with open(f, "w") as fh:
            fh.write("x,y,z\n" + "".join(f"{x},{y},{z}\n" for x, y, z in POINTS))
        lock = run(Scenario(law="concave_passive", mode="sampled", rate_hz=50.0, duration=DURATION,
                            trajectory=f"waypoints:{f}", trajectory_params=tuple(PARAMS.split(",")))).metrics
    out = {"duration_s": DURATION, "any_source_path_mean_after_20s": round(mean_any, 5),
           "lockstep_waypoints_mean_after_20s": round(lock["mean_after_20s"], 5),
           "ratio": round(mean_any / lock["mean_after_20s"], 3), "late": src.late}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
