"""Reading hippo bags without a ROS environment (mcap + mcap-ros2-support).

``read_bag(path)`` returns every readable message of the requested topics, decoded, and the MCAP
metadata. It never gives up on a file that has readable data:

* a finished file is read through its summary (seeking reader);
* a file without summary or footer (the writer was killed) or with a damaged part is read from the
  start record by record (non-seeking reader, file order) up to the first unreadable record;
  what was read is kept and the problem is reported in ``warnings``, naming the file;
* a file that is not MCAP at all raises :class:`BagError` naming the file.
"""
from __future__ import annotations

import dataclasses
import os
from typing import Dict, Iterable, List, Optional, Tuple

MCAP_MAGIC = b"\x89MCAP0\r\n"


class BagError(RuntimeError):
    """The file cannot be read as a bag at all (missing, not MCAP)."""


@dataclasses.dataclass
class BagData:
    path: str
    messages: Dict[str, List[Tuple[int, object]]]      # topic → [(log_time_ns, decoded message)]
    metadata: Dict[str, Dict[str, str]]
    warnings: List[str]
    complete: bool                                       # read through an intact summary

    def topic(self, name: str) -> List[Tuple[int, object]]:
        for t, msgs in self.messages.items():
            if t == name or t.endswith("/" + name.lstrip("/")):
                return msgs
        return []


def _decoder_factories():
    from mcap_ros2.decoder import DecoderFactory

    return [DecoderFactory()]


def _check_magic(path: str) -> None:
    if not os.path.isfile(path):
        raise BagError(f"{path}: no such file")
    with open(path, "rb") as fh:
        head = fh.read(len(MCAP_MAGIC))
    if head != MCAP_MAGIC:
        raise BagError(f"{path}: not an MCAP file (it does not start with the MCAP magic bytes)")


def read_bag(path: str, topics: Optional[Iterable[str]] = None) -> BagData:
    """Decode the messages of ``topics`` (names with or without namespace; None: all) and the metadata."""
    from mcap.reader import NonSeekingReader, make_reader

    _check_magic(path)
    wanted = None if topics is None else {t.lstrip("/") for t in topics}

    def keep(topic: str) -> bool:
        if wanted is None:
            return True
        bare = topic.lstrip("/")
        return bare in wanted or any(bare.endswith("/" + w) for w in wanted)

    warnings: List[str] = []
    messages: Dict[str, List[Tuple[int, object]]] = {}
    metadata: Dict[str, Dict[str, str]] = {}
    complete = True
    count = 0
    try:
        with open(path, "rb") as fh:
            reader = make_reader(fh, decoder_factories=_decoder_factories())
            if reader.get_summary() is None:
                raise ValueError("no summary section")
            for m in reader.iter_metadata():
                metadata[m.name] = dict(m.metadata)
            for schema, channel, message, decoded in reader.iter_decoded_messages(
                    topics=None, log_time_order=True):
                if keep(channel.topic):
                    messages.setdefault(channel.topic, []).append((message.log_time, decoded))
                    count += 1
        return BagData(path, messages, metadata, warnings, complete)
    except Exception as exc:  # noqa: BLE001 - fall back to the record-by-record reader
        first_problem = f"{type(exc).__name__}: {exc}"
    complete = False
    messages, metadata, count = {}, {}, 0
    last_ns = None
    try:
        with open(path, "rb") as fh:
            reader = NonSeekingReader(fh, decoder_factories=_decoder_factories())
            for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
                if keep(channel.topic):
                    messages.setdefault(channel.topic, []).append((message.log_time, decoded))
                    count += 1
                last_ns = message.log_time if last_ns is None else max(last_ns, message.log_time)
        problem = None
    except Exception as exc:  # noqa: BLE001
        problem = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
    try:
        with open(path, "rb") as fh:
            for m in NonSeekingReader(fh).iter_metadata():
                metadata[m.name] = dict(m.metadata)
    except Exception:  # noqa: BLE001 - metadata after the damage is lost with it
        pass
    upto = f" up to log time {last_ns / 1e9:.3f} s" if last_ns is not None else ""
    if problem:
        warnings.append(f"{path}: the file is truncated or damaged ({problem}); using the {count} "
                        f"messages readable before that{upto}")
    else:
        warnings.append(f"{path}: the file has no intact summary ({first_problem}), probably because the "
                        f"recorder was killed; read {count} messages in file order{upto}")
    for msgs in messages.values():
        msgs.sort(key=lambda m: m[0])
    return BagData(path, messages, metadata, warnings, complete)
