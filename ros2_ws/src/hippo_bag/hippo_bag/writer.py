"""Bag writer in rosbag2's layout (see ``rosbag2``): a bag directory ``DIR`` with ``DIR/<name>_0.mcap``
(profile ``ros2``, schema encoding ``ros2msg`` with the full concatenated definitions, message encoding
``cdr``, channel metadata ``offered_qos_profiles`` and ``topic_type_hash``, the ``rosbag2`` metadata
record at the start and at the end) and, when the bag closes, ``DIR/metadata.yaml``. Chunked (ZSTD),
flushed periodically.

A topic's channel is made by ``add_topic`` (the recorder calls it when it learns the topic's publishers,
as rosbag2 does when it subscribes), so a topic without messages still has its channel; ``write`` makes
the channel of an unknown topic itself.

After a crash (SIGKILL) the .mcap has no summary or footer and the directory has no metadata.yaml; every
chunk finished before the crash is still readable (``reader`` reads the directory's .mcap without
metadata.yaml; rosbag2 would need ``ros2 bag reindex DIR``). ``flush_period`` bounds what is lost: at most
the messages of the last period (wall time), plus the chunk in progress.
"""
from __future__ import annotations

import json
import os
import struct
import time
from typing import Dict, List, Optional

from mcap.writer import CompressionType, Writer

from . import rosbag2
from .schemas import schema_text, type_hash


def stamp_ns_from_cdr(data: bytes, offset: int = 4) -> Optional[int]:
    """The builtin_interfaces/Time that leads a CDR message (header.stamp, Clock.clock, ...) in ns.

    CDR: a 4-byte encapsulation header (0x00 0x01 = little endian), then int32 sec, uint32 nanosec.
    ``offset=8``: the stamp of the first element of a message that is a sequence of stamped messages
    (tf2_msgs/TFMessage, visualization_msgs/MarkerArray: a uint32 length comes first).
    """
    if len(data) < offset + 8 or data[0] != 0:
        return None
    fmt = "<iI" if data[1] in (1, 3) else ">iI"
    sec, nsec = struct.unpack_from(fmt, data, offset)
    if nsec >= 1_000_000_000 or sec < 0:
        return None
    return sec * 1_000_000_000 + nsec


class BagWriter:
    def __init__(self, directory: str, flush_period: float = 0.5, chunk_size: int = 1 << 20,
                 ros_distro: Optional[str] = None, library: str = "hippo_bag"):
        """Record into the bag directory ``directory`` (made; an existing bag directory is replaced, anything
        else there is a FileExistsError, see ``rosbag2.prepare_directory``)."""
        self.directory = os.path.abspath(directory)
        rosbag2.prepare_directory(self.directory)
        self.file_name = rosbag2.storage_file_name(self.directory)
        self.path = os.path.join(self.directory, self.file_name)       # the .mcap file
        self.ros_distro = os.environ.get("ROS_DISTRO", "jazzy") if ros_distro is None else ros_distro
        self._fh = open(self.path, "wb")
        self._w = Writer(self._fh, chunk_size=chunk_size, compression=CompressionType.ZSTD)
        self._w.start(profile="ros2", library=library)
        self._schemas: Dict[str, int] = {}
        self._channels: Dict[str, int] = {}
        self._topics: Dict[str, dict] = {}          # topic → rosbag2 topic entry (message_count included)
        self._seq: Dict[str, int] = {}
        self._first_ns: Optional[int] = None
        self._last_ns: Optional[int] = None
        self._flush_period = flush_period
        self._last_flush = time.monotonic()
        self.count = 0
        self.closed = False
        self._rosbag2_record()                       # as rosbag2 at open: no topics yet

    def has_topic(self, topic: str) -> bool:
        return topic in self._channels

    def add_topic(self, topic: str, type_name: str, offered_qos: Optional[List[dict]] = None,
                  type_description_hash: Optional[str] = None) -> int:
        """The channel of ``topic`` (made once; later calls return it unchanged). ``offered_qos``: the
        publishers' profiles (``rosbag2.qos_profile``), [] if none is known; ``type_description_hash``:
        'RIHS01_...', None: the installed type description's."""
        if topic in self._channels:
            return self._channels[topic]
        if type_name not in self._schemas:
            self._schemas[type_name] = self._w.register_schema(
                name=type_name, encoding="ros2msg", data=schema_text(type_name).encode())
        qos = list(offered_qos or [])
        digest = type_hash(type_name) if type_description_hash is None else type_description_hash
        self._channels[topic] = self._w.register_channel(
            topic=topic, message_encoding=rosbag2.SERIALIZATION_FORMAT, schema_id=self._schemas[type_name],
            metadata={"offered_qos_profiles": rosbag2.qos_text(qos), "topic_type_hash": digest})
        self._topics[topic] = {"name": topic, "type": type_name, "offered_qos_profiles": qos,
                               "type_description_hash": digest, "message_count": 0}
        self._seq[topic] = 0
        return self._channels[topic]

    def write(self, topic: str, type_name: str, data: bytes, log_ns: int, publish_ns: Optional[int] = None) -> None:
        cid = self._channels.get(topic)
        if cid is None:
            cid = self.add_topic(topic, type_name)
        seq = self._seq[topic] = self._seq[topic] + 1
        self._topics[topic]["message_count"] += 1
        log_ns = int(log_ns)
        if self._first_ns is None or log_ns < self._first_ns:
            self._first_ns = log_ns
        if self._last_ns is None or log_ns > self._last_ns:
            self._last_ns = log_ns
        self._w.add_message(channel_id=cid, log_time=log_ns, data=data if isinstance(data, bytes) else bytes(data),
                            publish_time=log_ns if publish_ns is None else int(publish_ns), sequence=seq)
        self.count += 1
        # the flush clock read every 16 messages (a recorder takes hundreds a second)
        if self._flush_period > 0 and not self.count & 15 and time.monotonic() - self._last_flush >= self._flush_period:
            self.flush()

    def message_counts(self) -> Dict[str, int]:
        """topic → messages written, every topic with a channel (0 for a topic without messages)."""
        return {t: v["message_count"] for t, v in self._topics.items()}

    def bag_metadata(self) -> dict:
        """rosbag2's BagMetadata of what has been written so far."""
        return rosbag2.bag_metadata(self.file_name, list(self._topics.values()), self._first_ns, self._last_ns,
                                    ros_distro=self.ros_distro)

    def _rosbag2_record(self) -> None:
        self._w.add_metadata("rosbag2", {"serialized_metadata": rosbag2.dump(self.bag_metadata())})

    def metadata(self, name: str, values: dict) -> None:
        """An MCAP metadata record; values are stored as strings (JSON for non-strings)."""
        self._w.add_metadata(name, {str(k): (v if isinstance(v, str) else json.dumps(v)) for k, v in values.items()})

    def flush(self) -> None:
        self._w.flush()
        self._last_flush = time.monotonic()

    def close(self) -> None:
        """Finish the .mcap (the final ``rosbag2`` record, summary, footer), then write metadata.yaml."""
        if self.closed:
            return
        self.closed = True
        self._rosbag2_record()
        self._w.finish()
        self._fh.close()
        rosbag2.write_metadata_file(self.directory, self.bag_metadata())
