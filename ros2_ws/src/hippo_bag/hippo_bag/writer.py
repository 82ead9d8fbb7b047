"""MCAP writer in rosbag2's layout (profile ``ros2``, schema encoding ``ros2msg`` with the full
concatenated definitions, message encoding ``cdr``), chunked, flushed periodically.

After a crash (SIGKILL) the file has no summary or footer; every chunk finished before it is
still readable (see ``reader``). ``flush_period`` bounds what is lost: at most the messages of
the last period (wall time), plus the chunk in progress.
"""
from __future__ import annotations

import json
import struct
import time
from typing import Dict, Optional

from mcap.writer import CompressionType, Writer

from .schemas import schema_text

# rosbag2 stores the offered QoS of each publisher as YAML in the channel metadata; the suite offers
# reliable, transient-local, keep-last (rclpy's /parameter_events: volatile).
_QOS = ("- history: 3\n  depth: 0\n  reliability: 1\n  durability: {durability}\n"
        "  deadline:\n    sec: 2147483647\n    nsec: 4294967295\n"
        "  lifespan:\n    sec: 2147483647\n    nsec: 4294967295\n  liveliness: 1\n"
        "  liveliness_lease_duration:\n    sec: 2147483647\n    nsec: 4294967295\n"
        "  avoid_ros_namespace_conventions: false\n")


def stamp_ns_from_cdr(data: bytes) -> Optional[int]:
    """The builtin_interfaces/Time that leads a CDR message (header.stamp, Clock.clock, ...) in ns.

    CDR: a 4-byte encapsulation header (0x00 0x01 = little endian), then int32 sec, uint32 nanosec.
    """
    if len(data) < 12 or data[0] != 0:
        return None
    fmt = "<iI" if data[1] in (1, 3) else ">iI"
    sec, nsec = struct.unpack_from(fmt, data, 4)
    if nsec >= 1_000_000_000 or sec < 0:
        return None
    return sec * 1_000_000_000 + nsec


class BagWriter:
    def __init__(self, path: str, flush_period: float = 0.5, chunk_size: int = 1 << 20):
        self.path = path
        self._fh = open(path, "wb")
        self._w = Writer(self._fh, chunk_size=chunk_size, compression=CompressionType.ZSTD)
        self._w.start(profile="ros2", library="hippo_bag")
        self._schemas: Dict[str, int] = {}
        self._channels: Dict[str, int] = {}
        self._seq: Dict[str, int] = {}
        self._flush_period = flush_period
        self._last_flush = time.monotonic()
        self.count = 0
        self.closed = False

    def channel(self, topic: str, type_name: str) -> int:
        if topic not in self._channels:
            if type_name not in self._schemas:
                self._schemas[type_name] = self._w.register_schema(
                    name=type_name, encoding="ros2msg", data=schema_text(type_name).encode())
            self._channels[topic] = self._w.register_channel(
                topic=topic, message_encoding="cdr", schema_id=self._schemas[type_name],
                metadata={"offered_qos_profiles": _QOS.format(durability=2 if topic.endswith("parameter_events") else 1)})
            self._seq[topic] = 0
        return self._channels[topic]

    def write(self, topic: str, type_name: str, data: bytes, log_ns: int, publish_ns: Optional[int] = None) -> None:
        cid = self.channel(topic, type_name)
        self._seq[topic] += 1
        self._w.add_message(channel_id=cid, log_time=int(log_ns), data=bytes(data),
                            publish_time=int(log_ns if publish_ns is None else publish_ns), sequence=self._seq[topic])
        self.count += 1
        if self._flush_period > 0 and time.monotonic() - self._last_flush >= self._flush_period:
            self.flush()

    def metadata(self, name: str, values: dict) -> None:
        """An MCAP metadata record; values are stored as strings (JSON for non-strings)."""
        self._w.add_metadata(name, {str(k): (v if isinstance(v, str) else json.dumps(v)) for k, v in values.items()})

    def flush(self) -> None:
        self._w.flush()
        self._last_flush = time.monotonic()

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        self._w.finish()
        self._fh.close()
