"""Gain sets of the control laws: YAML (``data/gains.yaml``) → validated gain tables.

A gain table has one row per gain channel and the columns [k_min, k_max, β, η] of the slider
concave factor (spec §7). A constant gain k is stored as [k, k, 1, 1]; the kernels then read k_max.
Row order: Passive/C-Passive [Q1, Q2, Q3(3), Q4(3)]; PD/C-PD [k_pos, k_vel, K_p(3), K_d(3), K_ω(3)];
HippoCampus [position_gain, velocity_gain, feed_forward, K_p(3), K_d(3)] (docs/hippocampus.md).
"""
from __future__ import annotations

import math
import os
from typing import Any, Mapping

import numpy as np

from .laws import LAW_IDS
from .params import read_yaml

DEFAULT_GAINS_FILE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data", "gains.yaml")

PASSIVE_CHANNELS = (("Q1", 1), ("Q2", 1), ("Q3", 3), ("Q4", 3))
PD_CHANNELS = (("k_pos", 1), ("k_vel", 1), ("K_p", 3), ("K_d", 3), ("K_omega", 3))
HIPPOCAMPUS_CHANNELS = (("position_gain", 1), ("velocity_gain", 1), ("feed_forward", 1), ("K_p", 3), ("K_d", 3))
CHANNELS = {"pd": PD_CHANNELS, "concave_pd": PD_CHANNELS,
            "passive": PASSIVE_CHANNELS, "concave_passive": PASSIVE_CHANNELS, "hippocampus": HIPPOCAMPUS_CHANNELS,
            "hippocampus_tuned": HIPPOCAMPUS_CHANNELS}
ZERO_ALLOWED = ("K_omega", "feed_forward", "K_d")   # channels where 0 is a valid gain (a term switched off)


def _zero_allowed(law: str, name: str) -> bool:
    return name == "K_omega" or (CHANNELS[law] is HIPPOCAMPUS_CHANNELS and name in ZERO_ALLOWED)


def table_rows(law: str) -> int:
    """The number of rows of ``law``'s gain table."""
    return sum(n for _, n in CHANNELS[law])
CONCAVE_LAWS = ("concave_passive", "concave_pd")


class GainError(ValueError):
    """A gain is missing or out of range; the message names it and the valid range."""


def check_law(law: str) -> str:
    if law not in LAW_IDS:
        raise GainError(f"unknown control law '{law}'; valid laws: {', '.join(LAW_IDS)}")
    return law


def _row(entry: Any, name: str, law: str, allow_zero: bool) -> list:
    """One table row from a number or a {k_min, k_max, beta, eta} mapping, validated."""
    if isinstance(entry, Mapping):
        missing = [k for k in ("k_min", "k_max", "beta", "eta") if k not in entry]
        if missing:
            raise GainError(f"{law}: gain '{name}' needs k_min, k_max, beta, eta; missing {', '.join(missing)}")
        row = [entry["k_min"], entry["k_max"], entry["beta"], entry["eta"]]
    else:
        row = [entry, entry, 1.0, 1.0]
    for v in row:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise GainError(f"{law}: gain '{name}' must be finite numbers, got {entry!r}")
    k_min, k_max, beta, eta = (float(v) for v in row)
    low_ok = (k_min >= 0.0) if allow_zero else (k_min > 0.0)
    if not low_ok:
        rng = "k >= 0" if allow_zero else "k > 0"
        raise GainError(f"{law}: gain '{name}' = {k_min!r} is out of range (valid: {rng})")
    if k_max < k_min:
        raise GainError(f"{law}: gain '{name}' has k_max = {k_max} < k_min = {k_min}; a concave factor "
                        "must fall from k_max at zero storage to k_min (valid: k_max >= k_min)")
    if beta <= 0.0 or eta <= 0.0:
        raise GainError(f"{law}: gain '{name}' needs beta > 0 and eta > 0, got beta = {beta}, eta = {eta}")
    return [k_min, k_max, beta, eta]


def gain_table(law: str, spec: Mapping[str, Any]) -> np.ndarray:
    """Build the gain table of ``law`` from its YAML mapping (values may be given as {value: ...})."""
    check_law(law)
    rows = []
    for name, n in CHANNELS[law]:
        if name not in spec:
            raise GainError(f"{law}: missing gain '{name}'")
        entry = spec[name]
        if isinstance(entry, Mapping) and "value" in entry:
            entry = entry["value"]
        entries = entry if isinstance(entry, (list, tuple)) else [entry]
        if len(entries) != n:
            raise GainError(f"{law}: gain '{name}' needs {n} value(s), got {len(entries)}")
        if law not in CONCAVE_LAWS and any(isinstance(e, Mapping) for e in entries):
            raise GainError(f"{law}: gain '{name}' must be constant (a concave factor belongs to "
                            f"{' or '.join(CONCAVE_LAWS)})")
        allow_zero = _zero_allowed(law, name)
        for i, e in enumerate(entries):
            rows.append(_row(e, name if n == 1 else f"{name}[{i}]", law, allow_zero))
    table = np.array(rows, dtype=float)
    assert table.shape[0] == table_rows(law)
    return table


def is_concave_channel(law: str, name: str) -> bool:
    """Whether channel ``name`` of ``law`` is a concave factor (4 numbers per entry) or a constant."""
    return law in CONCAVE_LAWS and name != "K_omega"


def channel_spec(law: str, name: str, values) -> list:
    """The YAML-style entries of one channel from its flat parameter values (a ROS double array:
    k_min, k_max, beta, eta per entry for a concave factor, one constant per entry otherwise),
    validated: raises GainError naming the law and the gain."""
    n = dict(CHANNELS[check_law(law)])[name]
    values = list(values)
    if is_concave_channel(law, name):
        if len(values) != 4 * n:
            raise GainError(f"{law}: gain '{name}' needs {4 * n} values (k_min, k_max, beta, eta per channel), "
                            f"got {len(values)}")
        entries = [dict(zip(("k_min", "k_max", "beta", "eta"), values[4 * i:4 * i + 4])) for i in range(n)]
    else:
        if len(values) != n:
            raise GainError(f"{law}: gain '{name}' needs {n} value(s), got {len(values)}")
        entries = values
    for i, e in enumerate(entries):
        _row(e, name if n == 1 else f"{name}[{i}]", law, _zero_allowed(law, name))
    return entries


def channel_values(law: str, name: str, table: np.ndarray) -> list:
    """The flat parameter values of channel ``name`` in a gain table (the inverse of ``channel_spec``)."""
    row = 0
    for ch, n in CHANNELS[law]:
        if ch == name:
            block = table[row:row + n]
            return [float(v) for v in (block.reshape(-1) if is_concave_channel(law, name) else block[:, 1])]
        row += n
    raise GainError(f"{law}: no gain '{name}'")


def load_gains(path: str | None = None) -> dict:
    """All laws' gain tables from the YAML file (default: the authors' gains)."""
    path = path or DEFAULT_GAINS_FILE
    doc = read_yaml(path, "gain file", GainError)
    if not isinstance(doc, Mapping):
        raise GainError(f"gain file '{path}' must map law names to gain sets")
    out = {}
    for law, spec in doc.items():
        check_law(law)
        try:
            out[law] = gain_table(law, spec)
        except GainError as exc:
            raise GainError(f"gain file '{path}': {exc}") from None
    return out


def resolve_gain_table(law: str, gains=None) -> np.ndarray:
    """The gain table of ``law`` from a table (validated like a YAML set), a YAML-style mapping, or
    None for the default gains: the one place the node, the headless runner and the tests resolve gains."""
    check_law(law)
    if gains is None:
        return default_gain_table(law)
    if isinstance(gains, np.ndarray):
        G = np.ascontiguousarray(gains, dtype=float)
        rows = table_rows(law)
        if G.shape != (rows, 4):
            raise GainError(f"{law}: a gain table needs shape ({rows}, 4), got {G.shape}")
        for i, row in enumerate(G):
            _row({"k_min": row[0], "k_max": row[1], "beta": row[2], "eta": row[3]}, f"row {i}", law,
                 allow_zero=True)
        return G
    return gain_table(law, gains)


def default_gain_table(law: str) -> np.ndarray:
    tables = load_gains()
    check_law(law)
    if law not in tables:
        raise GainError(f"the default gain file has no gains for '{law}'")
    return tables[law]
