"""The suite's Fast DDS profile (hippo_ros/data/fastdds.xml, docs/reliability.md §5): every node
process (run_node, the recorder) and the test session take it unless a profile of one's own is set,
Fast DDS reads it (a broken copy makes it say so), and a writer's wait_for_all_acked, which the
simulator gives 1 s at the end of a run, is answered by its 0.1 s heartbeat. Its speed effects (a
recorded lockstep run, a node made into a participant with no node left) are measured by
bench/ros_rtf.py and bench/discovery.py, not timed here."""
import os
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest
from hippo_ros.common import DDS_PROFILE as PROFILE      # the file every node process takes

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
NS = {"f": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}


def _session_value(**env):
    """FASTRTPS_DEFAULT_PROFILES_FILE in a process that loaded the tests' conftest, from ``env``."""
    base = {k: v for k, v in os.environ.items() if k != "FASTRTPS_DEFAULT_PROFILES_FILE"}
    code = (f"import os, sys; sys.path.insert(0, {os.path.join(ROOT, 'tests')!r}); import conftest; "
            "print(os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env={**base, **env},
                         check=True, timeout=120)
    return out.stdout.strip()


def test_the_test_session_takes_the_profile_and_keeps_ones_own():
    assert _session_value() == PROFILE
    assert _session_value(FASTRTPS_DEFAULT_PROFILES_FILE="/somewhere/mine.xml") == "/somewhere/mine.xml"


def _node_process_value(**env):
    """FASTRTPS_DEFAULT_PROFILES_FILE as rclpy.init sees it in a process that runs ``run_node``."""
    base = {k: v for k, v in os.environ.items() if k != "FASTRTPS_DEFAULT_PROFILES_FILE"}
    code = ("import os, rclpy, hippo_ros.common as c\n"
            "def init(*a, **k):\n    print(os.environ.get('FASTRTPS_DEFAULT_PROFILES_FILE')); raise SystemExit(0)\n"
            "rclpy.init = init\n"
            "c.run_node(lambda: None, [])\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env={**base, **env},
                         timeout=120)
    return out.stdout.strip()


def test_a_node_process_takes_the_profile_before_rclpy_init_and_keeps_ones_own():
    assert _node_process_value() == PROFILE
    assert _node_process_value(FASTRTPS_DEFAULT_PROFILES_FILE="/somewhere/mine.xml") == "/somewhere/mine.xml"


def test_the_profile_is_the_default_participant_with_quarter_second_announcements():
    root = ET.parse(PROFILE).getroot()
    parts = root.findall("f:participant", NS)
    assert len(parts) == 1 and parts[0].get("is_default_profile") == "true"
    lease = parts[0].find("f:rtps/f:builtin/f:discovery_config/f:leaseAnnouncement", NS)
    assert int(lease.find("f:sec", NS).text) + int(lease.find("f:nanosec", NS).text) * 1e-9 == pytest.approx(0.25)


def _seconds(duration):
    return int(duration.find("f:sec", NS).text) + int(duration.find("f:nanosec", NS).text) * 1e-9


def test_the_profile_is_the_default_writer_without_piggyback_heartbeats():
    writers = ET.parse(PROFILE).getroot().findall("f:data_writer", NS)
    assert len(writers) == 1 and writers[0].get("is_default_profile") == "true"
    assert writers[0].find("f:qos/f:disable_heartbeat_piggyback", NS).text == "true"
    assert _seconds(writers[0].find("f:times/f:heartbeatPeriod", NS)) == pytest.approx(0.1)
    # NACKs suppressed for one control period at 100 Hz, well inside the heartbeat period
    assert _seconds(writers[0].find("f:times/f:nackSupressionDuration", NS)) == pytest.approx(0.01)


def _make_a_node(profile):
    code = "import rclpy; rclpy.init(); n = rclpy.create_node('profile_check'); n.destroy_node(); rclpy.shutdown()"
    from ros_harness import fresh_domain_id

    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60,
                       env=dict(os.environ, FASTRTPS_DEFAULT_PROFILES_FILE=profile, ROS_DOMAIN_ID=str(fresh_domain_id())))
    return p.returncode, p.stdout + p.stderr       # (Fast DDS logs to stdout)


def test_fast_dds_reads_it_without_complaint(tmp_path):
    code, err = _make_a_node(PROFILE)
    assert code == 0 and "XMLPARSER" not in err, err
    broken = tmp_path / "broken.xml"                 # the same check sees a profile Fast DDS cannot parse
    broken.write_text(open(PROFILE).read().replace("<sec>0</sec>", "<sec>zero</sec>"))
    code, err = _make_a_node(str(broken))
    assert "XMLPARSER" in err and str(broken) in err, err


ACK_PUBLISHER = """
import sys, time, rclpy
from rclpy.duration import Duration
from std_msgs.msg import String
from hippo_ros.common import PUBLISHED
rclpy.init()
node = rclpy.create_node('ack_publisher')
pub = node.create_publisher(String, 'ack_check', PUBLISHED)
deadline = time.monotonic() + 30
while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
    time.sleep(0.01)
for i in range(150):                 # past the history's 100: the piggyback heartbeat's case
    pub.publish(String(data=str(i)))
acked = pub.wait_for_all_acked(Duration(seconds=1.0))      # the simulator's end-of-run wait
print('acked' if acked else 'not acked', flush=True)
"""


def _acked_within_a_second(profile):
    """A publisher (PUBLISHED QoS) in one process, a reliable reader in another: whether the writer's
    wait_for_all_acked of 1 s, the simulator's at the end of a run, sees every message acknowledged."""
    from ros_harness import fresh_domain_id

    env = dict(os.environ, FASTRTPS_DEFAULT_PROFILES_FILE=profile, ROS_DOMAIN_ID=str(fresh_domain_id()))
    reader = subprocess.Popen([sys.executable, "-c", (
        "import rclpy, time\nfrom std_msgs.msg import String\nfrom hippo_ros.common import RELIABLE\n"
        "rclpy.init(); n = rclpy.create_node('ack_reader'); got = []\n"
        "n.create_subscription(String, 'ack_check', got.append, RELIABLE)\n"
        "end = time.monotonic() + 40\n"
        "while time.monotonic() < end and len(got) < 150: rclpy.spin_once(n, timeout_sec=0.05)\n"
        "end = time.monotonic() + 5\n"
        "while time.monotonic() < end: rclpy.spin_once(n, timeout_sec=0.05)\n")], env=env)
    try:
        out = subprocess.run([sys.executable, "-c", ACK_PUBLISHER], capture_output=True, text=True, env=env,
                             timeout=60)
    finally:
        reader.kill()
        reader.wait()
    return out.stdout.strip()


def test_a_writer_without_piggyback_heartbeats_is_still_acknowledged_within_the_simulators_second(tmp_path):
    assert _acked_within_a_second(PROFILE) == "acked"
    # the check can fail: the same profile with Fast DDS's 3 s heartbeat period leaves it unacknowledged
    slow = tmp_path / "slow_heartbeat.xml"
    slow.write_text(open(PROFILE).read().replace("<nanosec>100000000</nanosec>", "<nanosec>0</nanosec>")
                    .replace("<heartbeatPeriod>\n        <sec>0</sec>", "<heartbeatPeriod>\n        <sec>3</sec>"))
    assert "<sec>3</sec>" in slow.read_text()
    assert _acked_within_a_second(str(slow)) == "not acked"
