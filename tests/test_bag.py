"""Recording to bag directories (rosbag2's layout: metadata.yaml + NAME_0.mcap) and the analysis from the
bag: completeness, agreement with the live messages and with the headless runner, crash safety, the main
job end to end, and damaged input. (An independent reader, rosbags: tests/test_rosbags.py.)"""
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
from ros_harness import Suite, fresh_domain_id


@pytest.mark.unit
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


def _recorded_suite(tmp_path, law, dist, duration, name="run", flush_period=0.5):
    """A recorded in-process run: (its bag directory, the probe)."""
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
    assert sorted(os.listdir(bag)) == ["metadata.yaml", "run_0.mcap"]
    assert data.bag_metadata["relative_file_paths"] == ["run_0.mcap"]
    assert data.bag_metadata["message_count"] == sum(len(m) for m in data.messages.values())
    assert read_bag(os.path.join(bag, "run_0.mcap")).messages.keys() == data.messages.keys()   # the file alone
    # every stamp that went out live is in the bag (a late-matching transient-local reader may see
    # a message twice; the analysis keeps one per stamp)
    stamps = {t: {ns for ns, _ in m} for t, m in data.messages.items()}
    assert stamps["/odometry"] == {ns for ns, _ in probe.odom} and len(stamps["/odometry"]) == 501
    assert stamps["/motor_commands"] == {ns for ns, _ in probe.cmd}
    assert stamps["/motor_torques"] == {ns for ns, _ in probe.applied} and len(stamps["/motor_torques"]) == 500
    assert stamps["/controller_state"] == {ns for ns, *_ in probe.state}
    assert len(stamps["/clock"]) == 501 and len(data.messages["/reference_path"]) >= 1
    assert {"hippo_run", "parameters:/controller", "parameters:/simulator", "parameters:/reference", "rosbag2",
            "hippo_recording"} <= set(data.metadata)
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
    bag = str(tmp_path / "killed")
    mcap = os.path.join(bag, "killed_0.mcap")
    p = launch(root, "--law", "passive", "--duration", "2000", "--record", bag, domain=fresh_domain_id())

    def nice_levels():
        out = {}
        for child in subprocess.run(["pgrep", "-P", str(p.pid)], capture_output=True, text=True).stdout.split():
            try:
                with open(f"/proc/{child}/cmdline", "rb") as fh:
                    cmd = fh.read().replace(b"\0", b" ").decode()
                prio = os.getpriority(os.PRIO_PROCESS, int(child))
            except (OSError, ProcessLookupError):
                continue
            for node in ("recorder", "simulator", "controller", "reference"):
                if f"/{node} --ros-args" in cmd:
                    out[node] = prio
        return out

    def poll(pred, what, timeout=120):
        deadline = time.monotonic() + timeout
        while not pred():
            assert p.poll() is None, f"the run ended early ({what})"
            assert time.monotonic() < deadline, what
            time.sleep(0.1)

    try:
        def recorder_pids():
            return [int(x) for x in subprocess.run(["pgrep", "-f", f"path:={bag}"], capture_output=True,
                                                   text=True).stdout.split()]

        poll(lambda: recorder_pids(), "recorder did not start")
        pid = recorder_pids()[0]
        # only the recorder runs at a lower priority, from the run's start on (it lowers itself once it has
        # subscribed): the other nodes are on the lockstep's critical path
        poll(lambda: len(nice_levels()) == 4, "the four nodes did not start")
        base = os.getpriority(os.PRIO_PROCESS, 0)
        poll(lambda: nice_levels().get("recorder", base) > base, "the recorder did not lower its priority")
        nice = nice_levels()
        assert nice["recorder"] == 19 and all(nice[n] == base for n in ("simulator", "controller", "reference")), nice
        # the recording under way (several flushed chunks; on a loaded machine the start takes a while)
        poll(lambda: os.path.isfile(mcap) and os.path.getsize(mcap) > 300_000, "the recording did not get going")
        os.kill(pid, signal.SIGKILL)
        out, err = p.communicate(timeout=60)
    finally:
        stop(p)
    assert p.returncode != 0                               # a dead recorder fails the run, loudly
    summ = json.loads(out.strip().splitlines()[-1])
    assert summ["exit_codes"]["recorder"] == -9 or summ["exit_codes"]["recorder"] == 137
    # the .mcap without its summary, and no metadata.yaml (written when the bag closes): our reader reads the
    # directory's .mcap directly and says so
    assert sorted(os.listdir(bag)) == ["killed_0.mcap"] and summ["bag"] == bag
    data = read_bag(bag)
    assert not data.complete and data.warnings and data.bag_metadata is None
    assert data.warnings[0].startswith(f"{bag}: no metadata.yaml") and "killed_0.mcap" in data.warnings[0]
    assert any("no intact summary" in w or "truncated" in w for w in data.warnings[1:]), data.warnings
    run_ = load_run(bag)
    assert run_.t.size > 100
    # what the bag kept has no gap: every tick from the first to the last one read (how much of the end the
    # kill costs, in wall time, is bench/crash_loss.py: a bound in wall time is a bound on the machine's load)
    assert run_.t[0] == 0.0 and np.array_equal(np.round(np.diff(run_.t) * 100), np.ones(run_.t.size - 1))
    assert all(m is not None for m in (run_.metrics()["rms"], run_.metrics()["saturation_fraction"]))


def test_run_experiment_end_to_end(root, tmp_path):
    out_dir = tmp_path / "exp"
    p = subprocess.run([os.path.join(root, "scripts", "run_experiment.sh"), "--law", "pd", "--disturbance", "both",
                        "--duration", "3", "--out", str(out_dir)], capture_output=True, text=True, timeout=600,
                       env=dict(os.environ, ROS_DOMAIN_ID=str(fresh_domain_id())))
    assert p.returncode == 0, p.stderr
    bags = sorted(f.name for f in out_dir.iterdir() if f.is_dir())
    assert bags == ["pd_dist-off", "pd_dist-on"] and not list(out_dir.glob("*.mcap"))
    from test_rosbags import read_with_rosbags

    for b in bags:
        assert sorted(os.listdir(out_dir / b)) == ["metadata.yaml", f"{b}_0.mcap"]
        # the independent reader opens every bag of the main job and decodes every message; its counts
        # equal the recorder's (the bag's hippo_recording metadata)
        conns, decoded, _ = read_with_rosbags(str(out_dir / b))
        recorded = json.loads(read_bag(str(out_dir / b)).metadata["hippo_recording"]["messages"])
        assert {t: len(decoded.get(t, [])) for t in conns} == recorded
        assert recorded["/odometry"] >= 301 and recorded["/controller_state"] >= 301
    assert "PD (dist off, 100 Hz)" in p.stdout and "PD (dist on, 100 Hz)" in p.stdout
    rows = (out_dir / "metrics.csv").read_text().strip().splitlines()
    assert len(rows) == 3 and rows[0].startswith("bag,law,disturbance")
    recs = [json.loads(l) for l in (out_dir / "metrics.json").read_text().splitlines()]
    assert [r["disturbance"] for r in recs] == ["off", "on"]
    assert [r["ticks"] for r in recs] == [301, 301], recs
    report = (out_dir / "report.md").read_text()
    for b in bags:
        assert f"- bag directory: `{out_dir / b}`" in report
    assert "`foxglove/hippo.json`" in report                   # the layout to open them with
    assert os.path.isfile(os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                                       "foxglove", "hippo.json"))
    for png in ("trajectories_dist-off.png", "error_dist-on.png", "motor_torques.png", "storage_and_gains.png"):
        assert f"]({png})" in report and (out_dir / png).stat().st_size > 5000
    assert "[experiment] 2/2" in p.stderr


@pytest.fixture(scope="module")
def good_bag(tmp_path_factory):
    d = tmp_path_factory.mktemp("good")
    bag, _ = _recorded_suite(d, "passive", False, 4.0, name="good", flush_period=0.02)   # many chunks
    return os.path.join(bag, "good_0.mcap")          # the file: these tests damage it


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
    path = tmp_path / "clock_only"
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


# ---- the golden bag: a fixed, committed recording (tests/data/README.md) ----------------------------

GOLDEN = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data", "golden_passive.mcap")


def _decode_independently(path):
    """Every message of a bag decoded by mcap's own reader (CRCs checked) and mcap-ros2-support, and
    its metadata: what the tests compare hippo_bag's reader with."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    msgs, meta = {}, {}
    with open(path, "rb") as fh:
        reader = make_reader(fh, validate_crcs=True, decoder_factories=[DecoderFactory()])
        for _, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
            msgs.setdefault(channel.topic, []).append((message.log_time, decoded))
        for m in reader.iter_metadata():
            meta[m.name] = dict(m.metadata)
    return msgs, meta


def _first_by_stamp(pairs):
    from hippo_core.conventions import ns_from_stamp

    out = {}
    for _, m in pairs:
        out.setdefault(ns_from_stamp(m.header.stamp), m)
    return dict(sorted(out.items()))


@pytest.mark.unit
def test_golden_bag_is_read_completely_and_its_metrics_follow_from_its_messages():
    from hippo_core.conventions import YawUnwrapper, state_from_odometry

    assert os.path.getsize(GOLDEN) < 200_000
    raw, meta = _decode_independently(GOLDEN)
    data = read_bag(GOLDEN)
    assert data.complete and data.summary_intact and not data.warnings and not data.undecodable
    # counts per topic: every message, and what follows from the recording's duration and rate
    assert {t: len(m) for t, m in data.messages.items()} == {t: len(m) for t, m in raw.items()}
    info = meta["hippo_run"]                      # strings as they are, numbers as JSON
    assert (info["law"], info["disturbance"], info["mode"]) == ("passive", "off", "lockstep")
    n = int(round(float(info["duration_s"]) * float(info["rate_hz"])))        # steps: ticks k = 0..n
    period = int(round(1e9 / float(info["rate_hz"])))
    stamps = {t: sorted({ns for ns, _ in m}) for t, m in data.messages.items()}
    for topic in ("/odometry", "/clock", "/controller_state", "/motor_commands"):
        assert stamps[topic] == [k * period for k in range(n + 1)], topic
    assert stamps["/setpoint"][: n + 1] == [k * period for k in range(n + 1)]  # (+ the one published ahead)
    assert stamps["/motor_torques"] == [k * period for k in range(n)]         # applied over [t_k, t_k+1)
    assert len(data.messages["/reference_path"]) == 1
    # the run metadata, as written
    assert data.metadata == meta
    assert set(meta) == {"hippo_run", "parameters:/simulator", "parameters:/controller", "parameters:/reference"}
    assert meta["parameters:/controller"]["control_law"] == "passive"

    run_ = load_run(GOLDEN)
    assert not run_.warnings and run_.complete
    assert run_.ticks_run == n + 1 and run_.ticks_bag == {"odometry": n + 1, "setpoint": n + 1, "motor_commands": n + 1,
                                                         "controller_state": n + 1, "motor_torques": n}
    assert run_.label == "Passive (dist off, 100 Hz)" and run_.law == "passive" and run_.disturbance == "off"
    # the metrics, from the independently decoded messages
    odo, sp = _first_by_stamp(raw["/odometry"]), _first_by_stamp(raw["/setpoint"])
    st, trq = _first_by_stamp(raw["/controller_state"]), _first_by_stamp(raw["/motor_torques"])
    yaw = YawUnwrapper()
    X = np.array([state_from_odometry(m, yaw) for m in odo.values()])
    t = np.array(list(odo)) / 1e9
    assert np.array_equal(run_.t, t) and np.array_equal(run_.state, X)
    ref = np.array([[sp[ns].position.x, sp[ns].position.y, sp[ns].position.z] for ns in odo])
    e = np.sqrt(np.sum((X[:, 0:3] - ref) ** 2, axis=1))
    sat = np.array([m.saturating for m in st.values()], dtype=bool)
    assert np.array_equal(sat, np.array([np.any(np.abs(m.requested) > 3.0) for m in st.values()]))
    effort = np.mean([sum(v * v for v in m.torque) for m in trq.values()])
    m = run_.metrics()
    assert m["rms"] == pytest.approx(np.sqrt(np.mean(e ** 2)), rel=1e-12)
    assert m["mean_last_20s"] == pytest.approx(np.mean(e), rel=1e-12)            # the run is shorter than 20 s
    assert m["mean_after_20s"] is None and m["max_after_20s"] is None
    assert m["saturation_fraction"] == pytest.approx(np.mean(sat), rel=1e-12)
    assert m["control_effort"] == pytest.approx(effort, rel=1e-12)


def test_analysis_uses_the_conventions_of_hippo_core(tmp_path):
    """The odometry goes through hippo_core.conventions (no copy in hippo_bag): a message that is not a
    state (a zero quaternion) is skipped with a warning instead of ending the analysis."""
    import hippo_bag.analysis as analysis
    import hippo_core.conventions as conventions
    from nav_msgs.msg import Odometry
    from rclpy.serialization import deserialize_message, serialize_message

    assert not hasattr(analysis, "_stamp")
    for name in ("state_from_odometry", "odometry_problem", "ns_from_stamp"):
        assert getattr(analysis, name) is getattr(conventions, name), name
    bad_ns = 100_000_000

    def zero_quaternion(topic, msg):
        if topic != "/odometry" or msg.log_time != bad_ns:
            return msg.data
        m = deserialize_message(msg.data, Odometry)
        q = m.pose.pose.orientation
        q.x = q.y = q.z = q.w = 0.0
        return serialize_message(m)

    bag = str(tmp_path / "zero_q.mcap")
    _rewrite(GOLDEN, bag, edit=zero_quaternion)
    full, part = load_run(GOLDEN), load_run(bag)
    assert any(f"{bag}: 1 odometry messages are not a state (a zero quaternion at t = 0.100 s)" in w
               for w in part.warnings), part.warnings
    keep = full.t != bad_ns / 1e9
    assert np.array_equal(part.t, full.t[keep]) and np.array_equal(part.state, full.state[keep])
    assert part.ticks_bag["odometry"] == full.ticks_bag["odometry"]      # the message is there, it is not a state


# ---- damaged summary -----------------------------------------------------------------------------------

def _summary_start(raw: bytes) -> int:
    footer = raw[-8 - 29:-8]
    assert footer[0] == 0x02
    return int.from_bytes(footer[9:17], "little")


def _damage_summary_schema(src, dst, type_name, anchor: bytes, junk: bytes, before: int = 0):
    """Overwrite bytes of ``type_name``'s schema text in the summary section (not the data section's copy)."""
    raw = bytearray(open(src, "rb").read())
    i = raw.index(type_name.encode(), _summary_start(raw)) + len(type_name)   # Schema: ..., name, encoding, data
    enc = int.from_bytes(raw[i:i + 4], "little")
    text_at = i + 4 + enc + 4
    text_len = int.from_bytes(raw[text_at - 4:text_at], "little")
    at = raw.index(anchor, text_at) - before
    assert text_at <= at and at + len(junk) <= text_at + text_len, "anchor not in this schema's text"
    raw[at:at + len(junk)] = junk
    open(dst, "wb").write(bytes(raw))
    return dst


def _rewrite(src, dst, keep=None, edit=None, schemas=None, metadata=None):
    """Copy a bag with mcap's writer (valid CRCs everywhere), skipping messages (``keep(topic, msg)``
    false), changing their data (``edit(topic, msg)``), schema texts (``schemas[name]``) or metadata."""
    from mcap.reader import make_reader
    from mcap.writer import CompressionType, Writer

    with open(src, "rb") as fi, open(dst, "wb") as fo:
        r = make_reader(fi)
        summ = r.get_summary()
        w = Writer(fo, compression=CompressionType.ZSTD)
        w.start(profile="ros2", library="hippo tests")
        sid = {s.id: w.register_schema(s.name, s.encoding, (schemas or {}).get(s.name, s.data))
               for s in summ.schemas.values()}
        cid = {c.id: w.register_channel(c.topic, c.message_encoding, sid[c.schema_id], dict(c.metadata))
               for c in summ.channels.values()}
        for m in r.iter_metadata():
            values = dict(m.metadata) if metadata is None else metadata(m.name, dict(m.metadata))
            if values is not None:
                w.add_metadata(m.name, values)
        for _, ch, msg in r.iter_messages(log_time_order=False):
            if keep is None or keep(ch.topic, msg):
                w.add_message(cid[ch.id], msg.log_time, edit(ch.topic, msg) if edit else msg.data,
                              msg.publish_time, msg.sequence)
        w.finish()
    return dst


def _same_run(a, b):
    assert np.array_equal(a.t, b.t) and np.array_equal(a.state, b.state)
    assert np.array_equal(a.t_state, b.t_state) and np.array_equal(a.saturating, b.saturating)
    assert a.metrics() == b.metrics() and a.ticks_bag == b.ticks_bag


def test_zeroed_controller_state_schema_in_the_summary(tmp_path):
    # 64 zero bytes over the line break before ControllerState's header field: the summary's schema
    # then decodes the messages without a header (before: AttributeError, and no bag of the call analysed)
    bad = _damage_summary_schema(GOLDEN, str(tmp_path / "zeros.mcap"), "hippo_msgs/msg/ControllerState",
                                 b"\nstd_msgs/Header header", bytes(64), before=40)
    run_ = load_run(bad)
    assert run_.warnings and bad in run_.warnings[0] and "summary section is damaged" in run_.warnings[0]
    assert "record by record" in run_.warnings[0]
    _same_run(run_, load_run(GOLDEN))
    out = analyze(bad, GOLDEN, "--json")
    assert out.returncode == 0 and "Traceback" not in out.stderr, out.stderr
    assert [json.loads(l)["ticks_bag"]["controller_state"] for l in out.stdout.splitlines()] == [51, 51]
    assert f"warning: {bad}: the summary section is damaged" in out.stderr


def test_random_bytes_in_controller_state_schema_in_the_summary(tmp_path):
    # before: controller_state silently dropped (no saturation fraction, no warning)
    import random

    bad = _damage_summary_schema(GOLDEN, str(tmp_path / "rand_state.mcap"), "hippo_msgs/msg/ControllerState",
                                 b"float64[4] storage", random.Random(4).randbytes(64))
    run_ = load_run(bad)
    assert any(bad in w and "summary section is damaged" in w for w in run_.warnings), run_.warnings
    assert run_.ticks_bag["controller_state"] == 51 and run_.metrics()["saturation_fraction"] is not None
    _same_run(run_, load_run(GOLDEN))


def test_random_bytes_in_odometry_schema_in_the_summary(tmp_path):
    # before: 0 ticks, exit 0 and "no messages on odometry (topics present: ... /odometry ...)"
    import random

    bad = _damage_summary_schema(GOLDEN, str(tmp_path / "rand_odo.mcap"), "nav_msgs/msg/Odometry",
                                 b"std_msgs/Header header", random.Random(5).randbytes(64))
    run_ = load_run(bad)
    assert run_.t.size == 51 and run_.ticks_bag["odometry"] == 51
    _same_run(run_, load_run(GOLDEN))
    out = analyze(bad, "--json")
    assert out.returncode == 0 and "Traceback" not in out.stderr
    assert "no messages on odometry" not in out.stderr and f"{bad}: the summary section is damaged" in out.stderr
    assert json.loads(out.stdout.splitlines()[-1])["ticks"] == 51


def test_a_topic_that_cannot_be_decoded_is_a_clear_error_of_that_bag_only(tmp_path):
    # the schema is unusable in the data section and in the summary alike (valid CRCs): nothing to fall back on
    garbage = _rewrite(GOLDEN, str(tmp_path / "garbage_state.mcap"),
                       schemas={"hippo_msgs/msg/ControllerState": b"\xff\xfenot a message definition"})
    with pytest.raises(BagError, match="garbage_state.mcap: the messages on controller_state cannot be decoded"):
        load_run(garbage)
    # a definition that parses but lacks a field the analysis reads (gains renamed, same wire layout)
    text = schema_text("hippo_msgs/msg/ControllerState").replace("float64[8] gains", "float64[8] gainz")
    renamed = _rewrite(GOLDEN, str(tmp_path / "renamed_state.mcap"),
                       schemas={"hippo_msgs/msg/ControllerState": text.encode()})
    with pytest.raises(BagError, match="renamed_state.mcap: the messages on controller_state do not have the fields"):
        load_run(renamed)
    odo = _rewrite(GOLDEN, str(tmp_path / "garbage_odo.mcap"), schemas={"nav_msgs/msg/Odometry": b"\xff"})
    with pytest.raises(BagError, match="garbage_odo.mcap: the messages on odometry cannot be decoded"):
        load_run(odo)
    out = analyze(garbage, renamed, odo, GOLDEN)
    assert out.returncode == 1 and "Traceback" not in out.stderr, out.stderr
    for b in (garbage, renamed, odo):
        assert f"error: {b}: the messages on" in out.stderr
    assert "no messages on odometry" not in out.stderr
    assert out.stdout.count("Passive (dist off, 100 Hz)") == 1               # the good bag is still analysed


# ---- output paths, directories --------------------------------------------------------------------------

def test_output_paths_are_checked_before_any_work(tmp_path):
    out = analyze(GOLDEN, "--csv", "/nonexistent/dir/x.csv")
    assert out.returncode == 2 and "Traceback" not in out.stderr and out.stdout == ""
    assert "--csv /nonexistent/dir/x.csv: the directory /nonexistent/dir does not exist" in out.stderr
    out = analyze(GOLDEN, "--report", "/proc/x")
    assert out.returncode == 2 and "Traceback" not in out.stderr and out.stdout == ""
    assert "--report /proc/x: cannot create /proc/x" in out.stderr
    out = analyze(GOLDEN, "--csv", str(tmp_path))
    assert out.returncode == 2 and "is a directory" in out.stderr and out.stdout == ""
    # a report directory that does not exist yet is created, with its parents; a CSV may go into it
    rep = tmp_path / "a" / "b"
    out = analyze(GOLDEN, "--report", str(rep), "--csv", str(rep / "m.csv"))
    assert out.returncode == 0, out.stderr
    assert (rep / "report.md").is_file() and (rep / "m.csv").is_file()
    # nothing to write: a directory created for the report is removed again
    out = analyze(str(tmp_path / "absent.mcap"), "--report", str(tmp_path / "c" / "d"))
    assert out.returncode == 1 and not (tmp_path / "c").exists()


def test_a_directory_is_its_bags(tmp_path):
    d = tmp_path / "runs"
    d.mkdir()
    for name in ("b.mcap", "a.mcap"):
        (d / name).write_bytes(open(GOLDEN, "rb").read())
    (d / "notes.txt").write_text("not a bag")
    out = analyze(str(d), "--json")
    assert out.returncode == 0, out.stderr
    assert [json.loads(l)["bag"] for l in out.stdout.splitlines()] == [str(d / "a.mcap"), str(d / "b.mcap")]
    empty = tmp_path / "empty"
    empty.mkdir()
    out = analyze(str(empty), GOLDEN)
    assert out.returncode == 1 and f"{empty}: is a directory with no bags in it (no bag directory, no .mcap file)" in out.stderr
    assert "Passive (dist off, 100 Hz)" in out.stdout
    with pytest.raises(BagError, match="runs: is a directory, not a bag directory .no metadata.yaml and no runs_0.mcap"):
        read_bag(str(d))
    assert "bag directory" in analyze("--help").stdout
    # a directory of bag directories (run_experiment.sh's runs/<timestamp>) and files: each, in name order
    w = BagWriter(str(d / "c"))
    w.close()
    out = analyze(str(d), "--json")
    assert out.returncode == 1 and f"{d / 'c'}: the bag has no messages on odometry" in out.stderr
    assert [json.loads(l)["bag"] for l in out.stdout.splitlines()] == [str(d / "a.mcap"), str(d / "b.mcap")]


# ---- completeness ---------------------------------------------------------------------------------------

def test_missing_ticks_are_reported_and_strict_fails(tmp_path):
    drop = {k * 10_000_000 for k in (10, 11, 12, 50)}
    gappy = _rewrite(GOLDEN, str(tmp_path / "gappy.mcap"),
                     keep=lambda topic, msg: not (topic == "/odometry" and msg.log_time in drop))
    run_ = load_run(gappy)
    assert run_.ticks_run == 51 and run_.ticks_bag["odometry"] == 47 and run_.missing_ticks["odometry"] == 4
    assert not run_.complete and all(v == 0 for k, v in run_.missing_ticks.items() if k != "odometry")
    assert any(f"{gappy}: incomplete: the run had 51 ticks (0.5 s at 100 Hz in 'hippo_run'); the bag holds "
               "odometry 47 of 51 (missing t = 0.10–0.12 s, 0.50 s)" in w for w in run_.warnings), run_.warnings
    out = analyze(gappy, GOLDEN)
    assert out.returncode == 0 and "incomplete" in out.stderr
    rows = [l for l in out.stdout.splitlines() if l.startswith("Passive")]
    assert rows[0].split()[-3:] == ["51", "47/51/51/51/50", "!"] and rows[1].split()[-2:] == ["51", "51/51/51/51/50"]
    out = analyze(gappy, GOLDEN, "--strict", "--json", "--csv", str(tmp_path / "m.csv"))
    assert out.returncode == 3 and f"--strict: {gappy} lacks ticks of its run" in out.stderr
    recs = [json.loads(l) for l in out.stdout.splitlines()]
    assert [(r["ticks_run"], r["ticks_bag"]["odometry"], r["complete"]) for r in recs] == [(51, 47, False),
                                                                                         (51, 51, True)]
    rows = (tmp_path / "m.csv").read_text().splitlines()
    head = rows[0].split(",")
    assert head[-7:] == ["ticks_run", "ticks_odometry", "ticks_setpoint", "ticks_motor_commands",
                         "ticks_controller_state", "ticks_motor_torques", "complete"]
    assert rows[1].split(",")[-7:] == ["51", "47", "51", "51", "51", "50", "false"]
    assert analyze(GOLDEN, "--strict").returncode == 0


def test_the_tick_count_comes_from_the_metadata(tmp_path):
    from hippo_bag.analysis import run_grid

    # the simulator's tick count first, then hippo_run duration_s and rate_hz, then the simulator's parameters
    sim = {"parameters:/simulator": {"duration": "2.0", "control_period": "0.005"}}
    assert run_grid({"rate_hz": 100.0, "duration_s": 0.5, "ticks": 40}, sim)[:2] == (40, 10_000_000)
    assert run_grid({"rate_hz": 100.0, "duration_s": 0.5}, sim)[:2] == (50, 10_000_000)
    assert run_grid({}, sim)[:2] == (400, 5_000_000)
    assert run_grid({"rate_hz": 100.0}, {})[:2] == (None, 10_000_000)
    # a bag that does not say: the count is unknown, a warning says so, --strict fails
    bare = _rewrite(GOLDEN, str(tmp_path / "bare.mcap"), metadata=lambda name, values: None)
    run_ = load_run(bare)
    assert run_.ticks_run is None and not run_.complete
    assert any("does not say how many ticks the run had" in w for w in run_.warnings)
    out = analyze(bare, "--strict")
    assert out.returncode == 3 and "does not say how many ticks its run had" in out.stderr


# ---- package.xml ----------------------------------------------------------------------------------------

@pytest.mark.unit
def test_package_xml_declares_what_hippo_bag_uses(root):
    import ast
    import xml.etree.ElementTree as ET

    pkg = os.path.join(root, "ros2_ws", "src", "hippo_bag")
    deps = {e.text.strip() for e in ET.parse(os.path.join(pkg, "package.xml")).getroot()
            if e.tag in ("depend", "exec_depend")}
    imported = set()
    for name in os.listdir(os.path.join(pkg, "hippo_bag")):
        if name.endswith(".py"):
            tree = ast.parse(open(os.path.join(pkg, "hippo_bag", name)).read())
            for node in ast.walk(tree):
                if isinstance(node, ast.Import):
                    imported |= {a.name.split(".")[0] for a in node.names}
                elif isinstance(node, ast.ImportFrom) and node.level == 0:
                    imported.add(node.module.split(".")[0])
    imported -= set(sys.stdlib_module_names) | {"hippo_bag"}
    # import name → the key that provides it: rosdistro's rosdep keys (rosdep/python.yaml) for the pip
    # and system packages (rosdistro has no key for mcap: it comes with mcap-ros2-support), package
    # names for ROS and workspace packages
    key = {"numpy": "python3-numpy", "mcap": "mcap-ros2-support", "mcap_ros2": "mcap-ros2-support",
           "yaml": "python3-yaml"}
    assert {key.get(m, m) for m in imported} <= deps, sorted({key.get(m, m) for m in imported} - deps)
    assert imported >= {"mcap", "mcap_ros2", "numpy", "rclpy", "hippo_core", "hippo_experiments"}
    # used without an import: matplotlib through hippo_experiments.figures (the report), and the .msg
    # files that schemas.py reads for the recorded types' MCAP schemas
    assert {"python3-matplotlib", "std_msgs", "geometry_msgs", "builtin_interfaces", "sensor_msgs"} <= deps
    # every non-workspace key is a rosdistro key (rosdep resolves it); a made-up key breaks `rosdep install`
    workspace = set(os.listdir(os.path.join(root, "ros2_ws", "src")))
    workspace |= set(os.listdir(os.path.join(root, "ros2_ws", "src", "vendor")))    # hippo_control_msgs, vendored
    ros = {"rclpy", "rcl_interfaces", "nav_msgs", "rosgraph_msgs", "std_msgs", "geometry_msgs", "builtin_interfaces",
           "tf2_msgs", "visualization_msgs", "sensor_msgs"}
    rosdistro_python = {"python3-numpy", "python3-matplotlib", "mcap-ros2-support", "python3-yaml"}
    assert deps - workspace - ros <= rosdistro_python, sorted(deps - workspace - ros - rosdistro_python)
