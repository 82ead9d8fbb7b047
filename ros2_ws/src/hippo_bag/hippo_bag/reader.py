"""Reading hippo bags without a ROS environment (mcap + mcap-ros2-support).

``read_bag(path)`` returns every readable message of the requested topics, decoded, and the MCAP
metadata. It never gives up on a file that has readable data:

* a finished file is read chunk by chunk through its summary's chunk index, with CRCs checked: a
  damaged chunk costs only its own messages (reported in ``warnings``, naming the file);
* a file without summary or footer (the writer was killed) is read from the start record by record
  (non-seeking reader, file order) up to the first unreadable record, which is reported;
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
    complete: bool                                       # every record read, through an intact summary
    topics_present: List[str] = dataclasses.field(default_factory=list)   # every channel seen, wanted or not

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


def _decoders(channels, schemas):
    factory = _decoder_factories()[0]
    out = {}
    for cid, ch in channels.items():
        try:
            out[cid] = factory.decoder_for(ch.message_encoding, schemas.get(ch.schema_id))
        except Exception:  # noqa: BLE001 - an undecodable channel is skipped, not fatal
            out[cid] = None
    return out


def read_bag(path: str, topics: Optional[Iterable[str]] = None) -> BagData:
    """Decode the messages of ``topics`` (names with or without namespace; None: all) and the metadata."""
    from mcap.reader import NonSeekingReader, make_reader
    from mcap.records import Chunk, Message
    from mcap.stream_reader import StreamReader, breakup_chunk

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
    present: set = set()

    def add(channel, decoder, msg):
        present.add(channel.topic)
        if decoder is not None and keep(channel.topic):
            messages.setdefault(channel.topic, []).append((msg.log_time, decoder(msg.data)))

    # 1. an intact summary: read chunk by chunk, so one damaged chunk costs only its own messages
    summary, first_problem = None, None
    try:
        with open(path, "rb") as fh:
            summary = make_reader(fh).get_summary()
    except Exception as exc:  # noqa: BLE001
        first_problem = f"{type(exc).__name__}: {exc}"
    if summary is not None and summary.chunk_indexes:
        decoders = _decoders(summary.channels, summary.schemas)
        bad = []
        with open(path, "rb") as fh:
            try:
                for m in make_reader(fh).iter_metadata():
                    metadata[m.name] = dict(m.metadata)
            except Exception as exc:  # noqa: BLE001
                warnings.append(f"{path}: the metadata could not be read ({type(exc).__name__}: {exc})")
            for ci in sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset):
                try:
                    fh.seek(ci.chunk_start_offset)
                    rec = next(iter(StreamReader(fh, skip_magic=True, emit_chunks=True, validate_crcs=True).records))
                    if not isinstance(rec, Chunk):
                        raise ValueError("no chunk at its indexed offset")
                    for r in breakup_chunk(rec, validate_crc=True):
                        if isinstance(r, Message) and r.channel_id in summary.channels:
                            add(summary.channels[r.channel_id], decoders[r.channel_id], r)
                except Exception as exc:  # noqa: BLE001
                    bad.append((ci, f"{type(exc).__name__}: {exc}"))
        for ch in summary.channels.values():
            present.add(ch.topic)
        if bad:
            t0 = min(ci.message_start_time for ci, _ in bad) / 1e9
            t1 = max(ci.message_end_time for ci, _ in bad) / 1e9
            warnings.append(f"{path}: {len(bad)} of {len(summary.chunk_indexes)} chunks are damaged ({bad[0][1]}); "
                            f"skipped their messages (log times {t0:.3f}–{t1:.3f} s), used every other message")
        for msgs in messages.values():
            msgs.sort(key=lambda m: m[0])
        return BagData(path, messages, metadata, warnings, not bad, sorted(present))

    # 2. no summary (the writer was killed) or an unusable one: record by record, in file order
    count, last_ns, problem = 0, None, None
    try:
        with open(path, "rb") as fh:
            reader = NonSeekingReader(fh, validate_crcs=True, decoder_factories=_decoder_factories())
            for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
                present.add(channel.topic)
                if keep(channel.topic):
                    messages.setdefault(channel.topic, []).append((message.log_time, decoded))
                    count += 1
                last_ns = message.log_time if last_ns is None else max(last_ns, message.log_time)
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
    elif first_problem:
        warnings.append(f"{path}: the file has no intact summary ({first_problem}), probably because the "
                        f"recorder was killed; read {count} messages in file order{upto}")
    for msgs in messages.values():
        msgs.sort(key=lambda m: m[0])
    return BagData(path, messages, metadata, warnings, problem is None and first_problem is None, sorted(present))
