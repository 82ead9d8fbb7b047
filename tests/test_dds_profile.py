"""The Fast DDS profile of the test session (hippo_ros/data/fastdds.xml, docs/reliability.md §5):
tests/conftest.py gives it to the test processes unless a profile of one's own is set, and Fast DDS
reads it (a broken copy makes it say so). Its effect, a node made into a participant with no node left
(the determinism rig's contexts between runs) matching within a quarter second instead of up to 3 s,
is measured by bench/discovery.py, not timed here."""
import os
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PROFILE = os.path.join(ROOT, "ros2_ws", "src", "hippo_ros", "hippo_ros", "data", "fastdds.xml")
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


def test_the_profile_is_the_default_participant_with_quarter_second_announcements():
    root = ET.parse(PROFILE).getroot()
    parts = root.findall("f:participant", NS)
    assert len(parts) == 1 and parts[0].get("is_default_profile") == "true"
    lease = parts[0].find("f:rtps/f:builtin/f:discovery_config/f:leaseAnnouncement", NS)
    assert int(lease.find("f:sec", NS).text) + int(lease.find("f:nanosec", NS).text) * 1e-9 == pytest.approx(0.25)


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
