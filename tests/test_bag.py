"""Recording to MCAP and the analysis from the bag: completeness, agreement with the live messages
and with the headless runner, crash safety, the main job end to end, and damaged input."""
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from hippo_bag.analysis import control_effort, load_run
from hippo_bag.reader import BagError, read_bag
from hippo_bag.schemas import SEPARATOR, msg_text, schema_text
from hippo_bag.writer import BagWriter
from hippo_experiments.headless import Scenario, run
from hippo_core.metrics import METRIC_KEYS, tracking_metrics
from launching import launch, stop
from ros_harness import Suite


def test_schema_is_rosbag2_concatenation():
    text = schema_text("nav_msgs/msg/Odometry")
    assert text.startswith(msg_text("nav_msgs", "Odometry").rstrip("\n"))
    deps = [l[5:] for l in text.splitlines() if l.startswith("MSG: ")]
    assert deps[:2] == ["std_msgs/Header", "builtin_interfaces/Time"]
    assert set(deps) >= {"geometry_msgs/PoseWithCovariance", "geometry_msgs/Pose", "geometry_msgs/Point",
                         "geometry_msgs/Quaternion", "geometry_msgs/TwistWithCovariance", "geometry_msgs/Twist",
                         "geometry_msgs/Vector3"}
    assert len(deps) == len(set(deps))                    # each dependency once
    assert text.count(SEPARATOR) == len(deps)


def _recorded_suite(tmp_path, law, dist, duration, name="run.mcap", flush_period=0.5):
    bag = str(tmp_path / name)
    s = Suite(sim={"duration": duration, "disturbance": dist, "wait_for_recorder": True}, ctl={"control_law": law},
              rec={"path": bag, "flush_period": flush_period,
                   "run_info": json.dumps({"law": law, "disturbance": "on" if dist else "off",
                                           "rate_hz": 100.0, "mode": "lockstep"})})
    try:
        s.run_to_end()
        t_end = time.monotonic() + 0.5
        while time.monotonic() < t_end:
            s.executor.spin_once(timeout_sec=0.02)
        probe = s.probe
    finally:
        s.close()                                          # destroys the recorder: finalizes the file
    return bag, probe


def test_recorded_run_decodes_completely_and_matches_live(tmp_path):
    bag, probe = _recorded_suite(tmp_path, "concave_passive", True, 5.0)
    data = read_bag(bag)
    assert data.complete and not data.warnings
    # every stamp that went out live is in the bag (a late-matching transient-local reader may see
    # a message twice; the analysis keeps one per stamp)
    stamps = {t: {ns for ns, _ in m} for t, m in data.messages.items()}
    assert stamps["/odometry"] == {ns for ns, _ in probe.odom} and len(stamps["/odometry"]) == 501
    assert stamps["/motor_commands"] == {ns for ns, _ in probe.cmd}
    assert stamps["/motor_torques"] == {ns for ns, _ in probe.applied} and len(stamps["/motor_torques"]) == 500
    assert stamps["/controller_state"] == {ns for ns, *_ in probe.state}
    assert len(stamps["/clock"]) == 501 and len(data.messages["/reference_path"]) >= 1
    assert {"hippo_run", "parameters:/controller", "parameters:/simulator", "parameters:/reference"} <= set(data.metadata)
    assert data.metadata["parameters:/controller"]["control_law"] == "concave_passive"
    assert json.loads(data.metadata["parameters:/controller"]["concave_passive.Q1"]) == [8.0, 50.0, 1.0, 0.01]
    # log times are sim time: the stamps of the messages
    logs = sorted({ns for ns, _ in data.messages["/odometry"]})
    assert logs == sorted({ns for ns, _ in probe.odom})
    run_ = load_run(bag)
    t_live, X_live = probe.odometry_array()
    assert np.array_equal(run_.t, t_live) and np.array_equal(run_.state[:, 0:3], X_live[:, 0:3])
    sp = dict(probe.setpoints)
    err = np.linalg.norm(X_live[:, 0:3] - np.array([sp[int(round(t * 1e9))] for t in t_live]), axis=1)
    sat = np.array([any(abs(v) > 3.0 for v in req) for _, _, _, req in sorted(probe.state)])
    live = tracking_metrics(t_live, err, sat)
    live["control_effort"] = control_effort(np.array([a for _, a in sorted(probe.applied)]))
    assert run_.metrics() == live


def test_bag_metrics_equal_headless(tmp_path):
    bag, _ = _recorded_suite(tmp_path, "pd", True, 25.0)
    m = load_run(bag).metrics()
    h = run(Scenario(law="pd", disturbance=True, mode="sampled", rate_hz=100.0, duration=25.0))
    hm = h.metrics
    for k in METRIC_KEYS:
        assert m[k] == pytest.approx(hm[k], rel=1e-9, abs=1e-12), k
    assert m["mean_after_20s"] is not None
    assert m["control_effort"] == pytest.approx(control_effort(h.torque_sat[:-1]), rel=1e-9)


def test_sigkilled_recorder_leaves_a_readable_bag(root, tmp_path):
    bag = str(tmp_path / "killed.mcap")
    p = launch(root, "--law", "passive", "--duration", "2000", "--record", bag, domain=181)
    try:
        deadline = time.monotonic() + 60
        pid = None
        while time.monotonic() < deadline and pid is None:
            out = subprocess.run(["pgrep", "-f", f"path:={bag}"], capture_output=True, text=True).stdout.split()
            pid = int(out[0]) if out else None
            time.sleep(0.2)
        assert pid, "recorder did not start"
        time.sleep(3.0)
        # only the recorder runs at a lower priority: the other nodes are on the lockstep's critical path
        nice = {}
        for child in subprocess.run(["pgrep", "-P", str(p.pid)], capture_output=True, text=True).stdout.split():
            try:
                with open(f"/proc/{child}/cmdline", "rb") as fh:
                    cmd = fh.read().replace(b"\0", b" ").decode()
                prio = os.getpriority(os.PRIO_PROCESS, int(child))
            except (OSError, ProcessLookupError):
                continue
            for node in ("recorder", "simulator", "controller", "reference"):
                if f"/{node} --ros-args" in cmd:
                    nice[node] = prio
        base = os.getpriority(os.PRIO_PROCESS, 0)
        assert set(nice) == {"recorder", "simulator", "controller", "reference"}, nice
        assert nice["recorder"] > base and all(nice[n] == base for n in ("simulator", "controller", "reference")), nice
        time.sleep(3.0)
        os.kill(pid, signal.SIGKILL)
        out, err = p.communicate(timeout=60)
    finally:
        stop(p)
    assert p.returncode != 0                               # a dead recorder fails the run, loudly
    summ = json.loads(out.strip().splitlines()[-1])
    assert summ["exit_codes"]["recorder"] == -9 or summ["exit_codes"]["recorder"] == 137
    data = read_bag(bag)
    assert not data.complete and data.warnings and bag in data.warnings[0]
    run_ = load_run(bag)
    assert run_.t.size > 100
    lost_wall = (summ["sim_time_s"] - run_.t[-1]) / summ["real_time_factor"]
    assert lost_wall < 1.5, f"lost {lost_wall:.2f} s of wall time"
    assert all(m is not None for m in (run_.metrics()["rms"], run_.metrics()["saturation_fraction"]))


def test_run_experiment_end_to_end(root, tmp_path):
    out_dir = tmp_path / "exp"
    p = subprocess.run([os.path.join(root, "scripts", "run_experiment.sh"), "--law", "pd", "--disturbance", "both",
                        "--duration", "3", "--out", str(out_dir)], capture_output=True, text=True, timeout=600,
                       env=dict(os.environ, ROS_DOMAIN_ID="182"))
    assert p.returncode == 0, p.stderr
    assert sorted(f.name for f in out_dir.glob("*.mcap")) == ["pd_dist-off.mcap", "pd_dist-on.mcap"]
    assert "PD (dist off, 100 Hz)" in p.stdout and "PD (dist on, 100 Hz)" in p.stdout
    rows = (out_dir / "metrics.csv").read_text().strip().splitlines()
    assert len(rows) == 3 and rows[0].startswith("bag,law,disturbance")
    recs = [json.loads(l) for l in (out_dir / "metrics.json").read_text().splitlines()]
    assert [r["disturbance"] for r in recs] == ["off", "on"]
    assert [r["ticks"] for r in recs] == [301, 301], recs
    report = (out_dir / "report.md").read_text()
    for png in ("trajectories_dist-off.png", "error_dist-on.png", "motor_torques.png", "storage_and_gains.png"):
        assert f"]({png})" in report and (out_dir / png).stat().st_size > 5000
    assert "[experiment] 2/2" in p.stderr


@pytest.fixture(scope="module")
def good_bag(tmp_path_factory):
    d = tmp_path_factory.mktemp("good")
    bag, _ = _recorded_suite(d, "passive", False, 4.0, name="good.mcap", flush_period=0.02)   # many chunks
    return bag


def analyze(*args):
    return subprocess.run([sys.executable, "-m", "hippo_bag.analyze_cli", *args], capture_output=True, text=True,
                          timeout=300)


def test_truncated_bag_is_read_up_to_the_cut(good_bag, tmp_path):
    cut = tmp_path / "cut.mcap"
    raw = open(good_bag, "rb").read()
    cut.write_bytes(raw[: int(len(raw) * 0.6)])
    full = load_run(good_bag)
    part = load_run(str(cut))
    assert 0 < part.t.size < full.t.size
    assert np.array_equal(part.state, full.state[: part.t.size])     # what is there is exact
    assert any(str(cut) in w and ("truncated" in w or "no intact summary" in w) for w in part.warnings)
    out = analyze(str(cut), "--json")
    assert out.returncode == 0 and "warning" in out.stderr and str(cut) in out.stderr
    assert json.loads(out.stdout.splitlines()[-1])["ticks"] == part.t.size


def test_corrupt_bag_keeps_the_readable_part(good_bag, tmp_path):
    bad = tmp_path / "corrupt.mcap"
    raw = bytearray(open(good_bag, "rb").read())
    mid = len(raw) // 2
    raw[mid:mid + 4096] = os.urandom(4096)
    bad.write_bytes(bytes(raw))
    full = load_run(good_bag)
    part = load_run(str(bad))
    assert part.warnings and str(bad) in part.warnings[0] and "damaged" in part.warnings[0]
    assert 0.5 * full.t.size < part.t.size < full.t.size            # only the damaged chunk's messages are lost
    assert part.t[-1] == full.t[-1]                                 # the messages after the damage are used
    keep = np.isin(full.t, part.t)
    assert np.array_equal(part.state, full.state[keep])


def test_bag_without_expected_topics(tmp_path):
    path = tmp_path / "clock_only.mcap"
    w = BagWriter(str(path))
    w.write("/clock", "rosgraph_msgs/msg/Clock", bytes([0, 1, 0, 0]) + (5).to_bytes(4, "little") + bytes(4), 5_000_000_000)
    w.close()
    with pytest.raises(BagError, match="no messages on odometry, setpoint .topics present: /clock."):
        load_run(str(path))
    out = analyze(str(path))
    assert out.returncode == 1 and str(path) in out.stderr and "no messages on odometry" in out.stderr


def test_not_mcap_and_missing(good_bag, tmp_path):
    txt = tmp_path / "notes.mcap"
    txt.write_text("this is not a bag\n")
    out = analyze(str(txt), str(tmp_path / "absent.mcap"), good_bag)
    assert out.returncode == 1
    assert f"{txt}: not an MCAP file" in out.stderr and "absent.mcap: no such file" in out.stderr
    assert "Passive (dist off, 100 Hz)" in out.stdout          # the good bag is still analysed
