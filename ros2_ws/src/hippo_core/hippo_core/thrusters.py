"""Thruster profiles of the plant and of the controller's allocation (docs/hippocampus.md §7).

A :class:`ThrusterProfile` says how a motor command becomes thrust: ``ideal`` (the thrust is the
command, today's plant), ``hippocampus`` (the stack's quadratic curve with its dead band, reverse
thrust at 0.78 of forward, a rotor lag and a transport delay; values and provenance in
``data/thrusters.yaml``), or a YAML file of the fields. ``curve_array`` packs the curve for the kernels
(``hippo_core.actuators``: ``curve_thrust`` and its inverse ``curve_command``).
"""
from __future__ import annotations

import dataclasses
import math
import os
from typing import Optional, Tuple

import numpy as np

from .actuators import C_SIZE, HIPPOCAMPUS_CURVE
from .params import read_yaml

THRUSTERS_FILE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data", "thrusters.yaml")


@dataclasses.dataclass(frozen=True)
class ThrusterProfile:
    """A thruster model; ``curve`` None is the ideal thruster (the other fields then unused)."""

    name: str = "ideal"
    curve: Optional[Tuple[float, float, float]] = None   # (a, b, c): F(n) = a n² + b n + c [N], n in rev/s
    n_max: float = 50.0                  # rev/s at the command 1
    reverse: float = 1.0                 # reverse thrust over forward thrust at the same |command|
    lag: float = 0.0                     # s, first-order time constant of the rotor speed
    delay: float = 0.0                   # s, transport delay from command to rotor

    @property
    def ideal(self) -> bool:
        return self.curve is None

    def validate(self) -> None:
        if self.curve is None:
            return
        if len(self.curve) != 3 or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in self.curve):
            raise ValueError(f"thrusters '{self.name}': curve needs 3 finite numbers a, b, c, got {self.curve!r}")
        a, b, c = self.curve
        if not (math.isfinite(self.n_max) and self.n_max > 0):
            raise ValueError(f"thrusters '{self.name}': n_max must be a positive number of rev/s, got {self.n_max!r}")
        if a < 0 or (a == 0 and b <= 0) or a * self.n_max ** 2 + b * self.n_max + c <= 0:
            raise ValueError(f"thrusters '{self.name}': the curve F(n) = {a} n² + {b} n + {c} must rise to a "
                             f"positive thrust at n_max = {self.n_max} (a >= 0, and b > 0 when a = 0)")
        n = np.linspace(0.0, self.n_max, 201)
        if np.any(np.diff(np.maximum(a * n * n + b * n + c, 0.0)) < 0):
            raise ValueError(f"thrusters '{self.name}': the thrust F(n) must not fall on [0, n_max]")
        if not (math.isfinite(self.reverse) and 0 < self.reverse <= 1):
            raise ValueError(f"thrusters '{self.name}': reverse must be in (0, 1], got {self.reverse!r}")
        for name in ("lag", "delay"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and 0 <= v <= 1.0):
                raise ValueError(f"thrusters '{self.name}': {name} must be in [0, 1] s, got {v!r}")

    def delay_ticks(self, period: float) -> int:
        """The transport delay in whole ticks of ``period`` s (rounded)."""
        return int(round(self.delay / period)) if self.curve is not None else 0

    def curve_array(self) -> np.ndarray:
        """The kernels' curve array (``hippo_core.actuators`` C_*): a, b, c, n_max, zero threshold, reverse."""
        C = np.zeros(C_SIZE)
        if self.curve is not None:
            C[:] = (*self.curve, self.n_max, HIPPOCAMPUS_CURVE[4], self.reverse)
        return C

    def fields(self) -> dict:
        """The profile as the fields of a profile file (``load_thrusters`` of a file of them gives it back)."""
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name != "name"}
        out["curve"] = None if self.curve is None else [float(v) for v in self.curve]
        return out

    def replace(self, **changes) -> "ThrusterProfile":
        out = dataclasses.replace(self, **changes)
        out.validate()
        return out


def _profile(name: str, section: dict, where: str) -> ThrusterProfile:
    fields = {f.name for f in dataclasses.fields(ThrusterProfile)} - {"name"}
    unknown = sorted(set(section) - fields - {"base"})
    if unknown:
        raise ValueError(f"{where}: unknown field(s) {', '.join(unknown)}; valid: {', '.join(sorted(fields))}")
    kw = {}
    for k, v in section.items():
        if k == "base":
            continue
        v = v.get("value") if isinstance(v, dict) else v
        if k == "curve":
            kw[k] = None if v is None else tuple(float(x) for x in v)
        else:
            kw[k] = float(v)
    base = section.get("base")
    start = THRUSTER_PROFILES[str(base)] if base is not None and str(base) in THRUSTER_PROFILES else ThrusterProfile()
    if base is not None and str(base) not in THRUSTER_PROFILES:
        raise ValueError(f"{where}: 'base' must be one of {', '.join(THRUSTER_PROFILES)}")
    p = dataclasses.replace(start, name=name, **kw)
    try:
        p.validate()
    except ValueError as exc:
        raise ValueError(f"{where}: {exc}") from None
    return p


def _builtin() -> dict:
    doc = read_yaml(THRUSTERS_FILE, "thruster file")
    return {name: _profile(name, sec, f"thruster file '{THRUSTERS_FILE}', '{name}'") for name, sec in doc.items()}


THRUSTER_PROFILES = {}
THRUSTER_PROFILES.update(_builtin())


def load_thrusters(spec) -> ThrusterProfile:
    """A profile name (``THRUSTER_PROFILES``), a YAML file of fields (``base:`` names the profile it starts
    from, default ideal), or a ThrusterProfile."""
    if isinstance(spec, ThrusterProfile):
        spec.validate()
        return spec
    text = str(spec).strip()
    if text in THRUSTER_PROFILES:
        return THRUSTER_PROFILES[text]
    if not os.path.isfile(text):
        raise ValueError(f"thrusters '{spec}': give one of {', '.join(THRUSTER_PROFILES)} or a YAML file of a profile")
    doc = read_yaml(text, "thruster file")
    if not isinstance(doc, dict):
        raise ValueError(f"thruster file {text}: expected a mapping of profile fields")
    return _profile(os.path.splitext(os.path.basename(text))[0], dict(doc.get("thrusters", doc)), f"thruster file {text}")


def thruster_overrides(profile: ThrusterProfile, reverse=None, lag=None, delay=None, curve=None,
                       n_max=None) -> ThrusterProfile:
    """The single overrides of the command line (None keeps the field); ``curve`` 'A,B,C' or 3 numbers."""
    ch = {k: float(v) for k, v in (("reverse", reverse), ("lag", lag), ("delay", delay), ("n_max", n_max))
          if v is not None}
    if curve is not None:
        vals = curve.split(",") if isinstance(curve, str) else list(curve)
        try:
            ch["curve"] = tuple(float(v) for v in vals)
        except ValueError:
            raise ValueError(f"thruster curve '{curve}': give three numbers A,B,C") from None
    if not ch:
        return profile
    if profile.ideal and "curve" not in ch:
        raise ValueError("the thruster overrides need a curve: --thrusters hippocampus, a file, or --thruster-curve")
    return profile.replace(name=profile.name + "*", **ch)


__all__ = ["ThrusterProfile", "THRUSTER_PROFILES", "load_thrusters", "thruster_overrides"]
