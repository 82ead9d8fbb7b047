"""hippo_ros.cdr against rclpy's own serialisation: every reader gives the message's values, every writer
bytes that rclpy reads back as the message (and the bytes rclpy writes, but for the padding between
fields, which CDR leaves undefined and rclpy fills with whatever its buffer held), for random values
(NaN and ±Inf included) and frame ids of any length."""
import math
import struct

from hypothesis import given, settings
from hypothesis import strategies as st
import pytest
from rclpy.serialization import deserialize_message, serialize_message

from hippo_msgs.msg import MotorCommands, TrajectorySetpoint
from hippo_ros import cdr
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock

floats = st.floats(allow_nan=True, allow_infinity=True, width=64)
stamps = st.integers(0, 2**31 - 1).flatmap(lambda s: st.integers(0, 999_999_999).map(lambda n: (s, n)))
frames = st.text(alphabet=st.characters(min_codepoint=32, max_codepoint=0x10FFFF, blacklist_categories=("Cs",)),
                 max_size=23)


def _roundtrip(ours, msg):
    """rclpy reads our bytes as ``msg``; the bytes are rclpy's, padding aside (same length, and rclpy's
    serialisation of what it read is rclpy's serialisation of msg)."""
    back = deserialize_message(ours, type(msg))
    assert len(ours) == len(serialize_message(msg))
    assert repr(back) == repr(msg)


def _same(a, b):
    return all((math.isnan(x) and math.isnan(y)) or x == y for x, y in zip(a, b)) and len(a) == len(b)


def _odometry(stamp, frame, child, v, cov=None):
    o = Odometry()
    o.header.stamp.sec, o.header.stamp.nanosec = stamp
    o.header.frame_id, o.child_frame_id = frame, child
    p, q, tw = o.pose.pose.position, o.pose.pose.orientation, o.twist.twist
    p.x, p.y, p.z = v[0:3]
    q.x, q.y, q.z, q.w = v[3:7]
    tw.linear.x, tw.linear.y, tw.linear.z = v[7:10]
    tw.angular.x, tw.angular.y, tw.angular.z = v[10:13]
    if cov is not None:
        o.pose.covariance, o.twist.covariance = cov, cov
    return o


@settings(max_examples=200)
@given(stamps, frames, frames, st.lists(floats, min_size=13, max_size=13))
def test_odometry_reader_and_writer(stamp, frame, child, v):
    o = _odometry(stamp, frame, child, v)
    ns, f, c, values = cdr.read_odometry(serialize_message(o))
    assert ns == stamp[0] * 10**9 + stamp[1] and f == frame and c == child and _same(values, v)
    cov = [float(i) for i in range(36)]
    w = cdr.OdometryWriter(frame, child, cov, cov)
    _roundtrip(w.pack(ns, v), _odometry(stamp, frame, child, v, cov))


@settings(max_examples=100)
@given(stamps, frames, st.lists(floats, min_size=9, max_size=9))
def test_setpoint_reader_and_writer(stamp, frame, v):
    m = TrajectorySetpoint()
    m.header.stamp.sec, m.header.stamp.nanosec = stamp
    m.header.frame_id = frame
    (m.position.x, m.position.y, m.position.z, m.velocity.x, m.velocity.y, m.velocity.z,
     m.acceleration.x, m.acceleration.y, m.acceleration.z) = v
    ns, values = cdr.read_setpoint(serialize_message(m))
    assert ns == stamp[0] * 10**9 + stamp[1] and _same(values, v)
    _roundtrip(cdr.SetpointWriter(frame).pack(ns, v), m)


@settings(max_examples=100)
@given(stamps, frames, st.lists(floats, max_size=9))
def test_motor_commands_reader_any_length_and_writer(stamp, frame, torque):
    m = MotorCommands()
    m.header.stamp.sec, m.header.stamp.nanosec = stamp
    m.header.frame_id = frame
    m.torque = torque
    ns, values = cdr.read_motor_commands(serialize_message(m))
    assert ns == stamp[0] * 10**9 + stamp[1] and _same(values, torque)
    if len(torque) == 4 and frame == "":
        _roundtrip(cdr.MotorCommandsWriter().pack(ns, torque), m)


@given(stamps)
def test_clock_reader_and_writer(stamp):
    c = Clock()
    c.clock.sec, c.clock.nanosec = stamp
    ns = stamp[0] * 10**9 + stamp[1]
    assert cdr.read_clock(serialize_message(c)) == ns
    _roundtrip(cdr.ClockWriter().pack(ns), c)


def test_big_endian_is_read_too():
    """The same Odometry in CDR_BE (encapsulation 0x0000; every field byte-swapped, the same offsets)."""
    v = [float(i) + 0.5 for i in range(13)]
    le = serialize_message(_odometry((5, 7), "map", "base", v))
    be = bytearray(le)
    be[1] = 0
    struct.pack_into(">iI", be, 4, 5, 7)
    struct.pack_into(">I", be, 12, 4)                   # "map\0" at 16..20
    struct.pack_into(">I", be, 20, 5)                   # "base\0" at 24..29
    at = len(le) - (7 + 36 + 6 + 36) * 8                # the doubles: aligned to 8 within the payload (from 36)
    assert at == 36
    for i in range((len(le) - at) // 8):
        struct.pack_into(">d", be, at + 8 * i, struct.unpack_from("<d", le, at + 8 * i)[0])
    want = (5_000_000_007, "map", "base", tuple(v))
    assert cdr.read_odometry(le) == want and cdr.read_odometry(bytes(be)) == want


@pytest.mark.parametrize("data", [b"", b"\x00\x01", b"\x01\x00\x00\x00" + bytes(100), b"\x00\x01\x00\x00" + bytes(8),
                                  b"\x00\x01\x00\x00" + bytes(8) + struct.pack("<I", 1000) + b"abc"])
def test_bad_bytes_are_an_error(data):
    for read in (cdr.read_odometry, cdr.read_setpoint, cdr.read_motor_commands):
        with pytest.raises(cdr.CdrError):
            read(data)


@settings(max_examples=100)
@given(stamps, frames, st.lists(floats, min_size=6, max_size=6))
def test_wrench_writer(stamp, frame, v):
    from geometry_msgs.msg import WrenchStamped

    m = WrenchStamped()
    m.header.stamp.sec, m.header.stamp.nanosec = stamp
    m.header.frame_id = frame
    f, t = m.wrench.force, m.wrench.torque
    f.x, f.y, f.z, t.x, t.y, t.z = v
    _roundtrip(cdr.WrenchWriter(frame).pack(stamp[0] * 10**9 + stamp[1], v), m)


@settings(max_examples=100)
@given(stamps, st.sampled_from(["pd", "passive", "concave_passive", "concave_pd", ""]),
       st.lists(floats, min_size=32, max_size=32), st.booleans(), st.booleans(), floats)
def test_controller_state_writer(stamp, law, v, saturating, valid, dt):
    from hippo_msgs.msg import ControllerState

    m = ControllerState()
    m.header.stamp.sec, m.header.stamp.nanosec = stamp
    m.law = law
    m.storage, m.gains, m.outputs = v[0:4], v[4:12], v[12:20]
    m.wrench, m.requested, m.saturated = v[20:24], v[24:28], v[28:32]
    m.saturating, m.valid_input, m.compute_time = saturating, valid, dt
    w = cdr.ControllerStateWriter()
    w.pack(0, "another law first", [0.0] * 32, False, False, 0.0)
    _roundtrip(w.pack(stamp[0] * 10**9 + stamp[1], law, v, saturating, valid, dt), m)


@settings(max_examples=100)
@given(stamps, frames, st.lists(floats, min_size=3, max_size=3))
def test_actuator_setpoint_writer(stamp, frame, v):
    from hippo_control_msgs.msg import ActuatorSetpoint

    m = ActuatorSetpoint()
    m.header.stamp.sec, m.header.stamp.nanosec = stamp
    m.header.frame_id = frame
    m.x, m.y, m.z = v
    _roundtrip(cdr.ActuatorSetpointWriter(frame).pack(stamp[0] * 10**9 + stamp[1], v), m)


@settings(max_examples=100)
@given(stamps, st.lists(floats, min_size=8, max_size=8))
def test_actuator_controls_writer(stamp, v):
    from hippo_control_msgs.msg import ActuatorControls

    m = ActuatorControls()
    m.header.stamp.sec, m.header.stamp.nanosec = stamp
    m.control = v
    _roundtrip(cdr.ActuatorControlsWriter().pack(stamp[0] * 10**9 + stamp[1], v), m)
