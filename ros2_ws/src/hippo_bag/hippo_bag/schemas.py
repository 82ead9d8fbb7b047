"""ROS 2 message definitions for MCAP schemas, as rosbag2 writes them (schema encoding ``ros2msg``).

The schema text of a type is its .msg file, followed for every type it depends on (each once,
depth-first in order of appearance) by a line of 80 ``=``, a line ``MSG: pkg/Type`` and that type's
.msg text. The .msg files are found under ``share/<pkg>/msg/`` of the prefixes in
``AMENT_PREFIX_PATH`` (no rclpy needed).
"""
from __future__ import annotations

import os
import re
from functools import lru_cache

SEPARATOR = "=" * 80
PRIMITIVES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
              "uint32", "int64", "uint64", "string", "wstring"}


class SchemaError(LookupError):
    pass


def _prefixes():
    return [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]


@lru_cache(maxsize=None)
def msg_text(pkg: str, name: str) -> str:
    """The text of ``share/<pkg>/msg/<name>.msg`` from the first prefix that has it."""
    for prefix in _prefixes():
        path = os.path.join(prefix, "share", pkg, "msg", name + ".msg")
        if os.path.isfile(path):
            with open(path, "r", encoding="utf-8") as fh:
                return fh.read()
    raise SchemaError(f"message definition {pkg}/msg/{name}.msg not found in AMENT_PREFIX_PATH")


def split_type(type_name: str):
    """'nav_msgs/msg/Odometry' or 'nav_msgs/Odometry' → ('nav_msgs', 'Odometry')."""
    parts = type_name.split("/")
    if len(parts) == 3 and parts[1] == "msg":
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise SchemaError(f"not a message type name: '{type_name}'")


def _field_types(pkg: str, text: str):
    """Complex field types of a .msg text as (pkg, Type), in order of appearance."""
    out = []
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        if re.match(r"^\S+\s+\w+\s*=", line):
            continue                                  # a constant "TYPE NAME=value" (primitives only)
        typ = line.split()[0]
        base = re.sub(r"\[.*\]$", "", typ)
        base = re.sub(r"<=\d+$", "", base)
        if base in PRIMITIVES:
            continue
        if base == "Header":
            out.append(("std_msgs", "Header"))
        elif "/" in base:
            out.append(split_type(base))
        else:
            out.append((pkg, base))
    return out


@lru_cache(maxsize=None)
def schema_text(type_name: str) -> str:
    """The concatenated definition of ``type_name`` (rosbag2's format)."""
    pkg, name = split_type(type_name)
    root = msg_text(pkg, name)
    seen, parts = set(), [root]

    def visit(p, n, text):
        for dp, dn in _field_types(p, text):
            if (dp, dn) in seen:
                continue
            seen.add((dp, dn))
            dtext = msg_text(dp, dn)
            parts.append(f"{SEPARATOR}\nMSG: {dp}/{dn}\n{dtext}")
            visit(dp, dn, dtext)

    visit(pkg, name, root)
    return "\n".join(p.rstrip("\n") for p in parts) + "\n"


@lru_cache(maxsize=None)
def type_hash(type_name: str) -> str:
    """The REP-2011 type hash ('RIHS01_...') of ``type_name`` from the ``share/<pkg>/msg/<Type>.json`` that
    rosidl installs beside the .msg (the hash rclpy reports for a publisher of that type); '' if there is
    no such file (a package built without type descriptions)."""
    import json

    pkg, name = split_type(type_name)
    full = f"{pkg}/msg/{name}"
    for prefix in _prefixes():
        path = os.path.join(prefix, "share", pkg, "msg", name + ".json")
        if os.path.isfile(path):
            try:
                with open(path, "r", encoding="utf-8") as fh:
                    doc = json.load(fh)
                return next((h["hash_string"] for h in doc.get("type_hashes", []) if h.get("type_name") == full), "")
            except (OSError, ValueError, KeyError, TypeError):
                return ""
    return ""
