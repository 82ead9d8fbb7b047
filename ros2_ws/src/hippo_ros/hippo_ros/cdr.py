"""The lockstep's messages read from and written to their CDR bytes directly (raw subscriptions and
``Publisher.publish(bytes)``, both rclpy API), without building rclpy message objects.

Why by hand (docs/reliability.md §4): taking an Odometry into a Python object costs about 250 µs here
(rclpy builds ten nested message objects per message; an Odometry ping-pong between two processes
takes 550–640 µs typed and 330 µs with the odometry taken raw), ``rosbags``' deserialiser takes 36 µs
and a fixed-layout ``struct`` read 2 µs. The layouts are those of XCDR1 (what rmw_fastrtps sends for
these types): a 4-byte encapsulation header (0x0001: little endian, 0x0000: big endian), then every
primitive aligned to its size relative to the payload, strings as uint32 length (with the NUL) + bytes,
sequences as uint32 count + elements. The writers build each message's bytes once, with zero padding
(rclpy leaves padding as its buffer held it: two runs' bags would differ), and then overwrite only the
stamp and the numbers (tests/test_cdr.py checks every reader and writer against rclpy's own
serialisation).
"""
from __future__ import annotations

import struct
from typing import Tuple

_LE = struct.Struct("<iI")
_BE = struct.Struct(">iI")
_U32 = {True: struct.Struct("<I"), False: struct.Struct(">I")}
_POSE = {True: struct.Struct("<7d"), False: struct.Struct(">7d")}
_TWIST = {True: struct.Struct("<6d"), False: struct.Struct(">6d")}
_NINE = {True: struct.Struct("<9d"), False: struct.Struct(">9d")}
_COV = 36 * 8


class CdrError(ValueError):
    """Bytes that are not the expected message (too short, an unknown encapsulation)."""


def _little(b) -> bool:
    if len(b) < 4 or b[0] != 0 or b[1] not in (0, 1):
        raise CdrError(f"not an XCDR1 plain message (encapsulation {bytes(b[:4]).hex() or 'missing'})")
    return b[1] == 1


def _align(p: int, n: int) -> int:
    """Offset p (from the buffer's start) aligned to n relative to the payload, which starts at 4."""
    return 4 + ((p - 4 + n - 1) & ~(n - 1))


def _string(b, p: int, le: bool) -> Tuple[str, int]:
    """The string at p (aligned to 4) and the offset after it."""
    p = _align(p, 4)
    n = _U32[le].unpack_from(b, p)[0]
    if n == 0 or p + 4 + n > len(b):
        raise CdrError("a string runs past the end of the message")
    return bytes(b[p + 4:p + 3 + n]).decode("utf-8", "replace"), p + 4 + n


def _stamp(b, le: bool) -> int:
    sec, nsec = (_LE if le else _BE).unpack_from(b, 4)
    return sec * 1_000_000_000 + nsec


def _header(b):
    """(little endian, stamp ns, frame_id, offset after the header)."""
    le = _little(b)
    if len(b) < 16:
        raise CdrError("shorter than a std_msgs/Header")
    frame, p = _string(b, 12, le)
    return le, _stamp(b, le), frame, p


def read_odometry(b, frames: bool = True):
    """nav_msgs/Odometry: (stamp ns, frame_id, child_frame_id, the 13 values of
    ``hippo_core.conventions.odometry_values``: position, quaternion x y z w, body twist). With
    ``frames`` False the frame ids are skipped (None), not decoded."""
    le = _little(b)
    if len(b) < 16:
        raise CdrError("shorter than a std_msgs/Header")
    u32 = _U32[le]
    n1 = u32.unpack_from(b, 12)[0]
    p = _align(16 + n1, 4)
    if n1 == 0 or p + 4 > len(b):
        raise CdrError("a string runs past the end of the message")
    n2 = u32.unpack_from(b, p)[0]
    q = _align(p + 4 + n2, 8)
    if n2 == 0 or q + 7 * 8 + _COV + 6 * 8 + _COV > len(b):
        raise CdrError("shorter than a nav_msgs/Odometry")
    frame = child = None
    if frames:
        frame = bytes(b[16:15 + n1]).decode("utf-8", "replace")
        child = bytes(b[p + 4:p + 3 + n2]).decode("utf-8", "replace")
    return _stamp(b, le), frame, child, _POSE[le].unpack_from(b, q) + _TWIST[le].unpack_from(b, q + 7 * 8 + _COV)


def read_setpoint(b):
    """hippo_msgs/TrajectorySetpoint: (stamp ns, [position, velocity, acceleration] as 9 floats)."""
    le, ns, _, p = _header(b)
    p = _align(p, 8)
    if p + 9 * 8 > len(b):
        raise CdrError("shorter than a hippo_msgs/TrajectorySetpoint")
    return ns, _NINE[le].unpack_from(b, p)


def read_motor_commands(b):
    """hippo_msgs/MotorCommands: (stamp ns, the torques as a tuple of floats, any length)."""
    le, ns, _, p = _header(b)
    p = _align(p, 4)
    if p + 4 > len(b):
        raise CdrError("shorter than a hippo_msgs/MotorCommands")
    n = _U32[le].unpack_from(b, p)[0]
    q = _align(p + 4, 8) if n else p + 4
    if q + 8 * n > len(b):
        raise CdrError("a torque sequence runs past the end of the message")
    return ns, struct.unpack_from(("<" if le else ">") + f"{n}d", b, q)


def read_clock(b) -> int:
    """rosgraph_msgs/Clock: the clock's time in ns."""
    le = _little(b)
    if len(b) < 12:
        raise CdrError("shorter than a rosgraph_msgs/Clock")
    return _stamp(b, le)


class _Template:
    """The bytes of one message, built field by field in XCDR1 little endian with zero padding (rclpy's
    own serialisation leaves padding bytes as its buffer held them, which would make two runs' bags
    differ); the writers overwrite the stamp and the numbers in place."""

    def __init__(self):
        self.buf = bytearray(b"\x00\x01\x00\x00")        # CDR_LE

    def align(self, n):
        self.buf += bytes(_align(len(self.buf), n) - len(self.buf))

    def header(self, frame_id=""):
        self.buf += bytes(8)                             # stamp: sec, nanosec
        self.string(frame_id)

    def string(self, text):
        raw = text.encode("utf-8") + b"\x00"
        self.align(4)
        self.buf += struct.pack("<I", len(raw)) + raw

    def doubles(self, values):
        self.align(8)
        at = len(self.buf)
        self.buf += struct.pack(f"<{len(values)}d", *values)
        return at


def _pack_stamp(buf, ns):
    _LE.pack_into(buf, 4, ns // 1_000_000_000, ns % 1_000_000_000)


class OdometryWriter:
    """nav_msgs/Odometry with fixed frame ids and covariances (36 values each, default zero);
    ``pack(ns, values13)`` (the 13 values of ``hippo_core.conventions.values_from_state``)."""

    def __init__(self, frame_id: str, child_frame_id: str, pose_cov=None, twist_cov=None):
        t = _Template()
        t.header(frame_id)
        t.string(child_frame_id)
        self._pose_at = t.doubles([0.0] * 7)
        t.doubles([float(v) for v in pose_cov] if pose_cov is not None else [0.0] * 36)
        self._twist_at = t.doubles([0.0] * 6)
        t.doubles([float(v) for v in twist_cov] if twist_cov is not None else [0.0] * 36)
        self._buf = t.buf
        self._pose, self._twist = struct.Struct("<7d"), struct.Struct("<6d")

    def pack(self, ns: int, values) -> bytes:
        _pack_stamp(self._buf, ns)
        self._pose.pack_into(self._buf, self._pose_at, *values[0:7])
        self._twist.pack_into(self._buf, self._twist_at, *values[7:13])
        return bytes(self._buf)


class _DoublesWriter:
    """A stamped message whose fields after the header (and ``after_header``'s fixed bytes) are ``n``
    doubles: ``pack(ns, values)`` overwrites the stamp and the doubles in a template made once."""

    def __init__(self, n: int, frame_id: str = "", after_header=None):
        t = _Template()
        t.header(frame_id)
        if after_header is not None:
            after_header(t)
        self._at = t.doubles([0.0] * n)
        self._buf, self._values = t.buf, struct.Struct(f"<{n}d")

    def pack(self, ns: int, values) -> bytes:
        _pack_stamp(self._buf, ns)
        self._values.pack_into(self._buf, self._at, *values)
        return bytes(self._buf)


def _length_four(t):
    t.align(4)
    t.buf += struct.pack("<I", 4)                    # the sequence's length


def _three_false(t):
    t.buf += bytes(3)                                # ignore_x, ignore_y, ignore_z: false


class SetpointWriter(_DoublesWriter):
    """hippo_msgs/TrajectorySetpoint with a fixed frame id; ``pack(ns, values9)``."""

    def __init__(self, frame_id: str):
        super().__init__(9, frame_id)


class MotorCommandsWriter(_DoublesWriter):
    """hippo_msgs/MotorCommands with four torques and an empty frame id; ``pack(ns, torque4)``."""

    def __init__(self):
        super().__init__(4, "", _length_four)


class WrenchWriter(_DoublesWriter):
    """geometry_msgs/WrenchStamped with a fixed frame id; ``pack(ns, force3 + torque3)``."""

    def __init__(self, frame_id: str):
        super().__init__(6, frame_id)


class ActuatorSetpointWriter(_DoublesWriter):
    """hippo_control_msgs/ActuatorSetpoint (the HippoCampus stack's mixer input) with a fixed frame id and
    no axis ignored; ``pack(ns, xyz)``."""

    def __init__(self, frame_id: str):
        super().__init__(3, frame_id, _three_false)


class ActuatorControlsWriter(_DoublesWriter):
    """hippo_control_msgs/ActuatorControls (the stack's thruster interface), empty frame id;
    ``pack(ns, control8)`` (a fixed array: no length in CDR)."""

    def __init__(self):
        super().__init__(8)


class ControllerStateWriter:
    """hippo_msgs/ControllerState (empty frame id); ``pack(ns, law, values32, saturating, valid, compute_time)``
    with values32 = storage (4), gains (8), outputs (8), wrench (4), requested (4), saturated (4), the
    fields' order in the message. One template per law name (the string's length moves what follows)."""

    def __init__(self):
        self._templates = {}
        self._values = struct.Struct("<32d")

    def _template(self, law):
        t = _Template()
        t.header("")
        t.string(law)
        at = t.doubles([0.0] * 32)
        flags = len(t.buf)
        t.buf += bytes(2)                                # saturating, valid_input
        time_at = t.doubles([0.0])
        self._templates[law] = (t.buf, at, flags, time_at)
        return self._templates[law]

    def pack(self, ns: int, law: str, values, saturating: bool, valid: bool, compute_time: float) -> bytes:
        buf, at, flags, time_at = self._templates.get(law) or self._template(law)
        _pack_stamp(buf, ns)
        self._values.pack_into(buf, at, *values)
        buf[flags], buf[flags + 1] = bool(saturating), bool(valid)
        struct.pack_into("<d", buf, time_at, compute_time)
        return bytes(buf)


class ClockWriter:
    """rosgraph_msgs/Clock; ``pack(ns)``."""

    def __init__(self):
        t = _Template()
        t.buf += bytes(8)
        self._buf = t.buf

    def pack(self, ns: int) -> bytes:
        _pack_stamp(self._buf, ns)
        return bytes(self._buf)


__all__ = ["CdrError", "read_odometry", "read_setpoint", "read_motor_commands", "read_clock", "OdometryWriter",
           "SetpointWriter", "MotorCommandsWriter", "WrenchWriter", "ActuatorSetpointWriter", "ActuatorControlsWriter",
           "ControllerStateWriter", "ClockWriter"]
