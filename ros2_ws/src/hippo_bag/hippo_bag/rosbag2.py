"""rosbag2's bag layout (Jazzy), without rosbag2: the bag directory, ``metadata.yaml``, the ``rosbag2``
MCAP metadata record and the QoS text of the channels. Pure (PyYAML only, no rclpy).

Topics, parameters, modes and formats in full: docs/modules.md#rosbag2-layout.
"""
from __future__ import annotations

import os
import re
from typing import Dict, Iterable, List, Optional

import yaml

VERSION = 9                      # BagMetadata::version in Jazzy
STORAGE_IDENTIFIER = "mcap"
METADATA_FILE = "metadata.yaml"
SERIALIZATION_FORMAT = "cdr"
INT64_MAX = 2 ** 63 - 1
# RMW_DURATION_INFINITE as rmw_time_t {sec, nsec} (what an infinite deadline etc. is written as)
INFINITE_TIME = {"sec": 9223372036, "nsec": 854775807}
HISTORY = ("system_default", "keep_last", "keep_all", "unknown")
RELIABILITY = ("system_default", "reliable", "best_effort", "unknown", "best_available")
DURABILITY = ("system_default", "transient_local", "volatile", "unknown", "best_available")
LIVELINESS = ("system_default", "automatic", "manual_by_node", "manual_by_topic", "unknown", "best_available")
QOS_KEYS = ("history", "depth", "reliability", "durability", "deadline", "lifespan", "liveliness",
            "liveliness_lease_duration", "avoid_ros_namespace_conventions")


# ---- the bag directory -----------------------------------------------------------------------------

def bag_directory(path: str) -> str:
    """The bag directory for a recording path: ``x.mcap`` names the directory ``x`` (a recording is a
    directory now; the suffix of the former single-file path is dropped), anything else is the directory."""
    path = path.rstrip("/") or path
    return path[:-5] if path.endswith(".mcap") and len(os.path.basename(path)) > 5 else path


def storage_file_name(directory: str, index: int = 0) -> str:
    """``<basename>_<index>.mcap``: the name of a bag directory's storage file, as rosbag2 names it."""
    return f"{os.path.basename(os.path.abspath(directory))}_{index}.mcap"


def _own_files(directory: str) -> List[str]:
    base = re.escape(os.path.basename(os.path.abspath(directory)))
    return [f for f in os.listdir(directory) if f == METADATA_FILE or re.fullmatch(base + r"_\d+\.mcap", f)]


def is_bag_directory(path: str) -> bool:
    """A directory with a ``metadata.yaml`` or a ``<basename>_N.mcap`` (a bag whose recorder was killed
    before it wrote metadata.yaml)."""
    return os.path.isdir(path) and bool(_own_files(path))


def prepare_directory(directory: str) -> None:
    """Make the bag directory (and its parents). An existing bag directory is replaced (its metadata.yaml
    and storage files removed: as a recording to an existing .mcap file overwrote it); an existing empty
    directory is used; anything else at the path is an error (``FileExistsError``), nothing is removed."""
    if os.path.lexists(directory) and not os.path.isdir(directory):
        raise FileExistsError(f"{directory}: exists and is not a directory; cannot record a bag directory there")
    if os.path.isdir(directory):
        own = _own_files(directory)
        other = sorted(set(os.listdir(directory)) - set(own))
        if other:
            raise FileExistsError(f"{directory}: exists and is not a bag directory (it holds {', '.join(other[:3])}"
                                  f"{' ...' if len(other) > 3 else ''}); not overwriting it")
        for f in own:
            os.remove(os.path.join(directory, f))
    os.makedirs(directory, exist_ok=True)


# ---- QoS --------------------------------------------------------------------------------------------

def time_dict(ns: Optional[int]) -> dict:
    """rmw_time_t as rosbag2 writes it; None or ≥ INT64_MAX ns: infinite."""
    if ns is None or ns >= INT64_MAX:
        return dict(INFINITE_TIME)
    return {"sec": int(ns) // 1_000_000_000, "nsec": int(ns) % 1_000_000_000}


def _policy(value, names, what):
    if isinstance(value, str):
        v = value.lower()
        if v not in names:
            raise ValueError(f"unknown {what} policy '{value}'")
        return v
    i = int(value)
    if not 0 <= i < len(names):
        raise ValueError(f"unknown {what} policy {value}")
    return names[i]


def qos_profile(history, depth: int, reliability, durability, deadline_ns=None, lifespan_ns=None,
                liveliness="automatic", liveliness_lease_duration_ns=None,
                avoid_ros_namespace_conventions: bool = False) -> dict:
    """One offered QoS profile in rosbag2's version-9 form. Policies are rmw names ('keep_last') or the
    numbers of rmw's enums (rclpy's ``HistoryPolicy`` etc. have the same numbers)."""
    return {
        "history": _policy(history, HISTORY, "history"),
        "depth": int(depth),
        "reliability": _policy(reliability, RELIABILITY, "reliability"),
        "durability": _policy(durability, DURABILITY, "durability"),
        "deadline": time_dict(deadline_ns),
        "lifespan": time_dict(lifespan_ns),
        "liveliness": _policy(liveliness, LIVELINESS, "liveliness"),
        "liveliness_lease_duration": time_dict(liveliness_lease_duration_ns),
        "avoid_ros_namespace_conventions": bool(avoid_ros_namespace_conventions),
    }


class _Dumper(getattr(yaml, "CSafeDumper", yaml.SafeDumper)):
    """libyaml's emitter where PyYAML has it (the same text, about 5x faster: a bag's metadata.yaml and its
    channels' QoS are dumped at every close), else PyYAML's own."""


_Dumper.add_representer(type(None), lambda d, _: d.represent_scalar("tag:yaml.org,2002:null", "~"))


def dump(obj) -> str:
    """YAML in block style, keys in the given order (the form of yaml-cpp's output that rosbag2 reads)."""
    return yaml.dump(obj, Dumper=_Dumper, default_flow_style=False, sort_keys=False, allow_unicode=True, width=4096)


def qos_text(profiles: Iterable[dict]) -> str:
    """The channel metadata ``offered_qos_profiles``: the profiles as YAML text ('[]' for none)."""
    profiles = list(profiles)
    return dump(profiles).rstrip("\n") if profiles else "[]"


# ---- BagMetadata --------------------------------------------------------------------------------------

def bag_metadata(file_name: str, topics: List[dict], starting_ns: Optional[int], ending_ns: Optional[int],
                 ros_distro: str = "", custom_data: Optional[Dict[str, str]] = None) -> dict:
    """BagMetadata (version 9) of a one-file bag. ``topics``: [{name, type, offered_qos_profiles (list of
    profiles), type_description_hash, message_count}]. Without messages, starting_time is INT64_MAX and the
    duration 0 (as rosbag2 leaves them)."""
    count = sum(int(t["message_count"]) for t in topics)
    start = INT64_MAX if starting_ns is None else int(starting_ns)
    duration = 0 if starting_ns is None or ending_ns is None else int(ending_ns) - int(starting_ns)
    return {
        "version": VERSION,
        "storage_identifier": STORAGE_IDENTIFIER,
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": count,
        "topics_with_message_count": [
            {"topic_metadata": {"name": t["name"], "type": t["type"], "serialization_format": SERIALIZATION_FORMAT,
                                "offered_qos_profiles": list(t["offered_qos_profiles"]),
                                "type_description_hash": t.get("type_description_hash", "")},
             "message_count": int(t["message_count"])} for t in topics],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [file_name],
        "files": [{"path": file_name, "starting_time": {"nanoseconds_since_epoch": start},
                   "duration": {"nanoseconds": duration}, "message_count": count}],
        "custom_data": dict(custom_data) if custom_data else None,
        "ros_distro": ros_distro,
    }


def metadata_file_text(metadata: dict) -> str:
    return dump({"rosbag2_bagfile_information": metadata})


def write_metadata_file(directory: str, metadata: dict) -> str:
    """``<directory>/metadata.yaml`` (written to a temporary name, then renamed: never half a file)."""
    path = os.path.join(directory, METADATA_FILE)
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write(metadata_file_text(metadata))
    os.replace(tmp, path)
    return path


def read_metadata_file(directory: str) -> dict:
    """The BagMetadata of ``<directory>/metadata.yaml`` (ValueError naming the problem)."""
    path = os.path.join(directory, METADATA_FILE)
    with open(path, "r", encoding="utf-8") as fh:
        try:
            doc = yaml.safe_load(fh)
        except yaml.YAMLError as exc:
            raise ValueError(f"{path}: not YAML ({exc})") from None
    if not isinstance(doc, dict) or not isinstance(doc.get("rosbag2_bagfile_information"), dict):
        raise ValueError(f"{path}: no 'rosbag2_bagfile_information' mapping")
    return doc["rosbag2_bagfile_information"]


def schema_problems(metadata: dict) -> List[str]:
    """What rosbag2's decoder (``convert<BagMetadata>::decode`` for version 9, rosbag2_storage/yaml.hpp and
    qos.cpp) would reject or misread in ``metadata``; [] if it accepts it."""
    out: List[str] = []

    def need(d, key, types, where):
        if not isinstance(d, dict) or key not in d:
            out.append(f"{where}: '{key}' is missing")
            return None
        v = d[key]
        if not isinstance(v, types) or (isinstance(v, bool) and types is not bool):
            out.append(f"{where}: '{key}' is {type(v).__name__} {v!r}")
            return None
        return v

    def uint(d, key, where):
        v = need(d, key, int, where)
        if v is not None and v < 0:
            out.append(f"{where}: '{key}' is negative")

    def tm(d, key, where):
        v = need(d, key, dict, where)
        if v is not None:
            uint(v, "sec", f"{where}.{key}")
            uint(v, "nsec", f"{where}.{key}")

    v = need(metadata, "version", int, "metadata")
    if v is not None and v != VERSION:
        out.append(f"metadata: version {v}, not {VERSION} (Jazzy)")
    need(metadata, "storage_identifier", str, "metadata")
    uint(need(metadata, "duration", dict, "metadata") or {"nanoseconds": 0}, "nanoseconds", "duration")
    uint(need(metadata, "starting_time", dict, "metadata") or {"nanoseconds_since_epoch": 0},
         "nanoseconds_since_epoch", "starting_time")
    uint(metadata, "message_count", "metadata")
    for i, t in enumerate(need(metadata, "topics_with_message_count", list, "metadata") or []):
        where = f"topics_with_message_count[{i}]"
        uint(t, "message_count", where)
        tmd = need(t, "topic_metadata", dict, where) or {}
        where += ".topic_metadata"
        for k in ("name", "type", "serialization_format", "type_description_hash"):
            need(tmd, k, str, where)
        for j, q in enumerate(need(tmd, "offered_qos_profiles", list, where) or []):
            qw = f"{where}.offered_qos_profiles[{j}]"
            for key, names in (("history", HISTORY), ("reliability", RELIABILITY), ("durability", DURABILITY),
                               ("liveliness", LIVELINESS)):
                p = need(q, key, str, qw)
                if p is not None and p not in names:
                    out.append(f"{qw}: {key} '{p}' is not one of rmw's names")
            uint(q, "depth", qw)
            for key in ("deadline", "lifespan", "liveliness_lease_duration"):
                tm(q, key, qw)
            need(q, "avoid_ros_namespace_conventions", bool, qw)
    for k in ("compression_format", "compression_mode", "ros_distro"):
        need(metadata, k, str, "metadata")
    for i, p in enumerate(need(metadata, "relative_file_paths", list, "metadata") or []):
        if not isinstance(p, str):
            out.append(f"relative_file_paths[{i}] is not a string")
    for i, f in enumerate(need(metadata, "files", list, "metadata") or []):
        where = f"files[{i}]"
        need(f, "path", str, where)
        uint(need(f, "starting_time", dict, where) or {"nanoseconds_since_epoch": 0}, "nanoseconds_since_epoch",
             where + ".starting_time")
        uint(need(f, "duration", dict, where) or {"nanoseconds": 0}, "nanoseconds", where + ".duration")
        uint(f, "message_count", where)
    if "custom_data" not in metadata:
        out.append("metadata: 'custom_data' is missing")
    elif metadata["custom_data"] is not None and not (
            isinstance(metadata["custom_data"], dict)
            and all(isinstance(k, str) and isinstance(v, str) for k, v in metadata["custom_data"].items())):
        out.append("metadata: 'custom_data' is not a map of strings")
    return out
