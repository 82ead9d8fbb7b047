"""Reading hippo bags without a ROS environment (mcap + mcap-ros2-support).

``read_bag(path)`` returns every readable message of the requested topics, decoded, and the MCAP
metadata. It never gives up on a file that has readable data:

* a finished file whose summary is intact (the footer's summary CRC matches) is read chunk by chunk
  through the summary's chunk index, with CRCs checked: a damaged chunk costs only its own messages
  (reported in ``warnings``, naming the file);
* a file whose summary section is damaged (summary CRC mismatch; the mcap library does not check it)
  is read from the start record by record, with the schemas and channels of the data section: the
  summary's copies are not used (a damaged schema there would decode messages wrongly or not at all);
* a file without summary or footer (the writer was killed) is read from the start record by record
  (file order) up to the first unreadable record, which is reported;
* a topic whose messages cannot be decoded (no usable schema) is reported in ``undecodable``;
* a file that is not MCAP at all, a directory that is not a bag, or a missing path raises
  :class:`BagError` naming it.

A bag is a bag directory as rosbag2 writes it (``metadata.yaml`` + ``<name>_0.mcap``, see ``rosbag2``) or
a single .mcap file. A directory is read through its metadata.yaml (``BagData.bag_metadata``; the files of
``relative_file_paths``); without metadata.yaml (the recorder was killed before it closed the bag) or with
an unreadable one, every ``<name>_N.mcap`` in it is read, with a warning.
"""
from __future__ import annotations

import contextlib
import dataclasses
import io
import os
import struct
import zlib
from typing import Dict, Iterable, List, Optional, Tuple

from . import rosbag2

MCAP_MAGIC = b"\x89MCAP0\r\n"
_FOOTER_OPCODE = 0x02
_FOOTER_LEN = 1 + 8 + 8 + 8 + 4            # opcode, record length, summary_start, summary_offset_start, summary_crc


class BagError(RuntimeError):
    """The file cannot be read as a bag at all (missing, a directory, not MCAP, no usable run)."""


@dataclasses.dataclass
class BagData:
    path: str
    messages: Dict[str, List[Tuple[int, object]]]      # topic → [(log_time_ns, decoded message)]
    metadata: Dict[str, Dict[str, str]]
    warnings: List[str]
    complete: bool                                       # every record read, through an intact summary
    topics_present: List[str] = dataclasses.field(default_factory=list)   # every topic with a message, wanted or not
    undecodable: Dict[str, str] = dataclasses.field(default_factory=dict)  # wanted topic → why its messages failed
    summary_intact: bool = True                          # the summary passed its CRC (or had none to check)
    bag_metadata: Optional[dict] = None                  # a bag directory's metadata.yaml (rosbag2's BagMetadata)

    def _match(self, mapping, name):
        """The topic ``name`` with or without a namespace: the shortest recorded topic that is it or ends
        in '/name' ('odometry' is /ns/odometry, not /ns/ground_truth/odometry)."""
        hits = [t for t in mapping if t == name or t.endswith("/" + name.lstrip("/"))]
        if not hits:
            return None, None
        t = min(hits, key=len)
        return t, mapping[t]

    def topic(self, name: str) -> List[Tuple[int, object]]:
        return self._match(self.messages, name)[1] or []

    def undecodable_reason(self, name: str) -> Optional[str]:
        """Why the messages of topic ``name`` (with or without namespace) could not be decoded, or None."""
        return self._match(self.undecodable, name)[1]


def _decoder_factories():
    from mcap_ros2.decoder import DecoderFactory

    return [DecoderFactory()]


def _check_magic(path: str) -> None:
    if os.path.isdir(path):
        raise BagError(f"{path}: is a directory, not a bag directory (no metadata.yaml and no "
                       f"{rosbag2.storage_file_name(path)}); give a bag directory or an .mcap file")
    if not os.path.isfile(path):
        raise BagError(f"{path}: no such file")
    with open(path, "rb") as fh:
        head = fh.read(len(MCAP_MAGIC))
    if head != MCAP_MAGIC:
        raise BagError(f"{path}: not an MCAP file (it does not start with the MCAP magic bytes)")


def _footer(fh) -> Optional[Tuple[int, int, int, int]]:
    """(summary_start, summary_offset_start, summary_crc, footer_offset) of a finished file, or None."""
    fh.seek(0, io.SEEK_END)
    size = fh.tell()
    if size < 2 * len(MCAP_MAGIC) + _FOOTER_LEN:
        return None
    fh.seek(size - len(MCAP_MAGIC) - _FOOTER_LEN)
    tail = fh.read(_FOOTER_LEN + len(MCAP_MAGIC))
    if tail[0] != _FOOTER_OPCODE:        # (a damaged closing magic alone still leaves the CRC to check)
        return None
    length, start, offset_start, crc = struct.unpack_from("<QQQI", tail, 1)
    if length != 20:
        return None
    return start, offset_start, crc, size - len(MCAP_MAGIC) - _FOOTER_LEN


def summary_crc_problem(fh) -> Optional[str]:
    """Why the summary section fails the footer's summary CRC (None: it passes, or the file has no CRC).

    The CRC covers every byte from the start of the summary section up to and including the
    footer's summary_offset_start field (MCAP spec); ``mcap``'s readers never check it.
    """
    ft = _footer(fh)
    if ft is None:
        return None                       # no footer: the caller reads record by record anyway
    start, _, expected, footer_at = ft
    if expected == 0:
        return None                       # written without CRCs: nothing to check
    begin = start if start else footer_at
    if not 0 < begin <= footer_at:
        return f"the footer's summary offset {start} is outside the file"
    fh.seek(begin)
    crc, left = 0, footer_at + _FOOTER_LEN - 4 - begin
    while left > 0:
        block = fh.read(min(left, 1 << 20))
        if not block:
            break
        crc = zlib.crc32(block, crc)
        left -= len(block)
    if crc != expected:
        return f"its CRC is {crc:08x}, the footer says {expected:08x}"
    return None


class _Collector:
    """Decodes the messages of the wanted topics and keeps track of what could not be decoded."""

    def __init__(self, keep):
        self.keep = keep
        self.factory = _decoder_factories()[0]
        self.messages: Dict[str, List[Tuple[int, object]]] = {}
        self.metadata: Dict[str, Dict[str, str]] = {}
        self.present: set = set()
        self.schemas: Dict[int, object] = {}
        self.channels: Dict[int, object] = {}
        self._decoders: Dict[int, object] = {}          # channel id → decoder function, or a str: why none
        self.failed: Dict[str, List] = {}                # topic → [count, first reason]
        self.orphans = 0                                 # messages whose channel record was lost
        self.count = 0
        self.last_ns: Optional[int] = None

    def _decoder(self, channel):
        if channel.id in self._decoders:
            return self._decoders[channel.id]
        schema = self.schemas.get(channel.schema_id)
        captured = io.StringIO()
        try:
            if schema is None:
                raise LookupError(f"no schema record with id {channel.schema_id}")
            with contextlib.redirect_stderr(captured), contextlib.redirect_stdout(captured):
                dec = self.factory.decoder_for(channel.message_encoding, schema)
            if dec is None:
                raise LookupError(f"no decoder for message encoding '{channel.message_encoding}' with schema "
                                  f"encoding '{schema.encoding}'")
        except Exception as exc:  # noqa: BLE001 - an undecodable channel is reported, not fatal
            said = captured.getvalue().strip().splitlines()
            dec = f"{type(exc).__name__}: {exc}" + (f" ({said[-1].strip()[:200]})" if said else "")
        self._decoders[channel.id] = dec
        return dec

    def message(self, msg, channel=None):
        channel = channel if channel is not None else self.channels.get(msg.channel_id)
        if channel is None:
            self.orphans += 1
            return
        self.present.add(channel.topic)
        self.last_ns = msg.log_time if self.last_ns is None else max(self.last_ns, msg.log_time)
        if not self.keep(channel.topic):
            return
        dec = self._decoder(channel)
        if not isinstance(dec, str):
            try:
                self.messages.setdefault(channel.topic, []).append((msg.log_time, dec(msg.data)))
                self.count += 1
                return
            except Exception as exc:  # noqa: BLE001
                dec = f"{type(exc).__name__}: {exc}"
        entry = self.failed.setdefault(channel.topic, [0, dec])
        entry[0] += 1

    def undecodable(self) -> Dict[str, str]:
        out = {}
        for topic, (n, why) in self.failed.items():
            ok = len(self.messages.get(topic, []))
            out[topic] = f"{n} of {n + ok} messages cannot be decoded ({why})"
        return out

    def result(self, path, warnings, complete, summary_intact):
        for msgs in self.messages.values():
            msgs.sort(key=lambda m: m[0])
        if self.orphans:
            warnings.append(f"{path}: {self.orphans} messages belong to channels whose channel record was lost; "
                            "skipped them")
        for topic, why in self.undecodable().items():
            warnings.append(f"{path}: topic {topic}: {why}")
        return BagData(path, self.messages, self.metadata, warnings, complete, sorted(self.present),
                       self.undecodable(), summary_intact)


def read_bag(path: str, topics: Optional[Iterable[str]] = None) -> BagData:
    """Decode the messages of ``topics`` (names with or without namespace; None: all) and the metadata of
    a bag directory or an .mcap file."""
    if os.path.isdir(path) and rosbag2.is_bag_directory(path):
        return _read_directory(path, topics)
    return _read_file(path, topics)


def _read_directory(path: str, topics) -> BagData:
    warnings: List[str] = []
    meta, files = None, None
    own = sorted((f for f in os.listdir(path) if f.endswith(".mcap")
                  and f.startswith(os.path.basename(os.path.abspath(path)) + "_")),
                 key=lambda f: (len(f), f))
    if os.path.isfile(os.path.join(path, rosbag2.METADATA_FILE)):
        try:
            meta = rosbag2.read_metadata_file(path)
            problems = rosbag2.schema_problems(meta)
            if problems:
                warnings.append(f"{path}: metadata.yaml does not follow rosbag2's schema ({problems[0]}"
                                f"{f'; {len(problems) - 1} more' if len(problems) > 1 else ''})")
            files = [os.path.basename(str(f)) for f in meta.get("relative_file_paths") or []]
        except (OSError, ValueError, AttributeError, TypeError) as exc:
            warnings.append(f"{path}: metadata.yaml cannot be read ({exc}); read the .mcap files in the directory")
            meta = None
    else:
        warnings.append(f"{path}: no metadata.yaml (the recorder did not close the bag, e.g. it was killed); "
                        f"read {', '.join(own) or 'no .mcap file'} directly")
    if not files:
        files = own
    if not files:
        raise BagError(f"{path}: a bag directory without any .mcap file")
    parts = []
    for f in files:
        fp = os.path.join(path, f)
        if not os.path.isfile(fp):
            warnings.append(f"{path}: {f}, listed in metadata.yaml, is missing")
            continue
        parts.append(_read_file(fp, topics))
    if not parts:
        raise BagError(f"{path}: none of its .mcap files ({', '.join(files)}) exists")
    first = parts[0]
    if len(parts) == 1:
        out = first
    else:
        out = BagData(path, {}, {}, [], all(p.complete for p in parts), [], {}, all(p.summary_intact for p in parts))
        for p in parts:
            for t, m in p.messages.items():
                out.messages.setdefault(t, []).extend(m)
            out.metadata.update(p.metadata)
            out.warnings.extend(p.warnings)
            out.undecodable.update(p.undecodable)
        out.topics_present = sorted({t for p in parts for t in p.topics_present})
        for m in out.messages.values():
            m.sort(key=lambda x: x[0])
    out.path = path
    out.warnings = warnings + out.warnings
    out.bag_metadata = meta
    if meta is None or len(parts) < len(files):
        out.complete = False
    return out


def _read_file(path: str, topics: Optional[Iterable[str]] = None) -> BagData:
    from mcap.reader import make_reader
    from mcap.records import Channel, Chunk, DataEnd, Footer, Message, Metadata, Schema
    from mcap.stream_reader import StreamReader, breakup_chunk

    _check_magic(path)
    wanted = None if topics is None else {t.lstrip("/") for t in topics}

    def keep(topic: str) -> bool:
        if wanted is None:
            return True
        bare = topic.lstrip("/")
        return bare in wanted or any(bare.endswith("/" + w) for w in wanted)

    warnings: List[str] = []
    col = _Collector(keep)

    # 1. an intact summary (its CRC checked): read chunk by chunk, so one damaged chunk costs only its
    #    own messages
    summary, first_problem, crc_problem = None, None, None
    try:
        with open(path, "rb") as fh:
            crc_problem = summary_crc_problem(fh)
            if crc_problem is None:
                fh.seek(0)
                summary = make_reader(fh).get_summary()
    except Exception as exc:  # noqa: BLE001
        first_problem = f"{type(exc).__name__}: {exc}"
    if crc_problem:
        warnings.append(f"{path}: the summary section is damaged ({crc_problem}); ignored it and read the data "
                        "section record by record, with the schemas and channels stored there")
    if summary is not None and summary.chunk_indexes:
        col.schemas, col.channels = dict(summary.schemas), dict(summary.channels)
        bad = []
        with open(path, "rb") as fh:
            try:
                for m in make_reader(fh).iter_metadata():
                    col.metadata[m.name] = dict(m.metadata)
            except Exception as exc:  # noqa: BLE001
                warnings.append(f"{path}: the metadata could not be read ({type(exc).__name__}: {exc})")
            for ci in sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset):
                try:
                    fh.seek(ci.chunk_start_offset)
                    rec = next(iter(StreamReader(fh, skip_magic=True, emit_chunks=True, validate_crcs=True).records))
                    if not isinstance(rec, Chunk):
                        raise ValueError("no chunk at its indexed offset")
                    records = breakup_chunk(rec, validate_crc=True)
                except Exception as exc:  # noqa: BLE001
                    bad.append((ci, f"{type(exc).__name__}: {exc}"))
                    continue
                for r in records:
                    if isinstance(r, Message) and r.channel_id in summary.channels:
                        col.message(r)
        if bad:
            t0 = min(ci.message_start_time for ci, _ in bad) / 1e9
            t1 = max(ci.message_end_time for ci, _ in bad) / 1e9
            warnings.append(f"{path}: {len(bad)} of {len(summary.chunk_indexes)} chunks are damaged ({bad[0][1]}); "
                            f"skipped their messages (log times {t0:.3f}–{t1:.3f} s), used every other message")
        return col.result(path, warnings, not bad, True)

    # 2. no summary (the writer was killed) or an unusable one: record by record, in file order, with
    #    the data section's own schema and channel records; a damaged chunk is skipped if the records
    #    around it are still framed, else reading stops there
    problem, bad_chunks = None, 0
    try:
        with open(path, "rb") as fh:
            for rec in StreamReader(fh, skip_magic=False, emit_chunks=True, validate_crcs=True).records:
                if isinstance(rec, Chunk):
                    try:
                        inner = breakup_chunk(rec, validate_crc=True)
                    except Exception:  # noqa: BLE001
                        bad_chunks += 1
                        continue
                else:
                    inner = [rec]
                for r in inner:
                    if isinstance(r, Schema):
                        col.schemas[r.id] = r
                    elif isinstance(r, Channel):
                        col.channels[r.id] = r
                    elif isinstance(r, Message):
                        col.message(r)
                    elif isinstance(r, Metadata):
                        col.metadata[r.name] = dict(r.metadata)
                if isinstance(rec, (DataEnd, Footer)):
                    break                      # the summary section follows: not needed, maybe damaged
    except Exception as exc:  # noqa: BLE001
        problem = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
    upto = f" up to log time {col.last_ns / 1e9:.3f} s" if col.last_ns is not None else ""
    if bad_chunks:
        warnings.append(f"{path}: {bad_chunks} chunks are damaged; skipped their messages")
    if problem:
        warnings.append(f"{path}: the file is truncated or damaged ({problem}); using the {col.count} "
                        f"messages readable before that{upto}")
    elif first_problem:
        warnings.append(f"{path}: the file has no intact summary ({first_problem}), probably because the "
                        f"recorder was killed; read {col.count} messages in file order{upto}")
    complete = problem is None and first_problem is None and crc_problem is None and not bad_chunks
    return col.result(path, warnings, complete, crc_problem is None)
