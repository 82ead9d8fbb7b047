"""Metrics and time series of a recorded run, from the bag alone (no ROS environment).

The metrics use the definitions of the headless runner (``hippo_core.metrics``) on the
recorded ticks: e(t_k) = ‖X(t_k) − X_ref(t_k)‖ from the odometry and the setpoint of the same
stamp; the saturation fraction from ``controller_state.saturating``; plus

    control_effort   mean over the applied ticks of Σ_i T_i² (applied motor torques, motor units²)
"""
from __future__ import annotations

import dataclasses
import json
from typing import List, Optional

import numpy as np

from hippo_core.laws import LAW_LABELS
from hippo_core.metrics import METRIC_KEYS, error_metrics, saturation_fraction
from hippo_core.conventions import YawUnwrapper, euler_from_quaternion

from .reader import BagData, BagError, read_bag

REQUIRED = ("odometry", "setpoint")
TOPICS = ("odometry", "setpoint", "motor_commands", "motor_torques", "controller_state", "/parameter_events")
ANALYSIS_KEYS = METRIC_KEYS + ("control_effort",)


def control_effort(applied: np.ndarray) -> Optional[float]:
    """Mean over ticks of Σ_i T_i² of the applied motor torques (None without samples)."""
    applied = np.asarray(applied, dtype=float)
    if applied.size == 0:
        return None
    return float(np.mean(np.sum(applied ** 2, axis=1)))


@dataclasses.dataclass
class RunData:
    path: str
    metadata: dict
    run_info: dict
    warnings: List[str]
    t: np.ndarray            # (n,) tick times with odometry and setpoint [s]
    state: np.ndarray        # (n, 12)
    ref: np.ndarray          # (n, 3)
    error: np.ndarray        # (n,)
    t_applied: np.ndarray
    applied: np.ndarray      # (m, 4)
    t_cmd: np.ndarray
    commands: np.ndarray     # (c, 4)
    t_state: np.ndarray
    laws: List[str]
    storage: np.ndarray      # (s, 4)
    gains: np.ndarray        # (s, 8)
    saturating: np.ndarray   # (s,)
    law_switches: List[tuple]

    @property
    def law(self) -> str:
        return self.run_info.get("law") or (self.laws[0] if self.laws else "?")

    @property
    def disturbance(self) -> str:
        return self.run_info.get("disturbance", "?")

    @property
    def label(self) -> str:
        rate = self.run_info.get("rate_hz")
        rate = f", {float(rate):g} Hz" if rate not in (None, "") else ""
        return f"{LAW_LABELS.get(self.law, self.law)} (dist {self.disturbance}{rate})"

    @property
    def xyz(self) -> np.ndarray:
        return self.state[:, 0:3]

    @property
    def ref_xyz(self) -> np.ndarray:
        return self.ref

    def metrics(self) -> dict:
        # errors on the ticks with odometry and setpoint, saturation on the ticks with a controller state
        m = error_metrics(self.t, self.error) if self.t.size else {k: None for k in METRIC_KEYS}
        m["saturation_fraction"] = saturation_fraction(self.saturating)
        m["control_effort"] = control_effort(self.applied)
        return m

    def summary(self) -> dict:
        out = {"bag": self.path, "law": self.law, "disturbance": self.disturbance,
               "rate_hz": _num(self.run_info.get("rate_hz")), "mode": self.run_info.get("mode"),
               "duration_s": float(self.t[-1]) if self.t.size else None, "ticks": int(self.t.size)}
        out.update(self.metrics())
        out["law_switches"] = len(self.law_switches)
        out["warnings"] = list(self.warnings)
        return out


def _num(v):
    try:
        return float(v)
    except (TypeError, ValueError):
        return None


def _stamp(msg) -> int:
    st = msg.header.stamp
    return int(st.sec) * 1_000_000_000 + int(st.nanosec)


def _unique(pairs):
    """Keep the first message of each stamp (retransmitted ticks are recorded twice)."""
    seen = {}
    for ns, v in pairs:
        seen.setdefault(ns, v)
    ks = sorted(seen)
    return ks, [seen[k] for k in ks]


def load_run(path: str) -> RunData:
    """Read a bag and line up its ticks; raises BagError when it holds no usable run at all."""
    bag: BagData = read_bag(path, TOPICS)
    warnings = list(bag.warnings)
    missing = [t for t in REQUIRED if not bag.topic(t)]
    if missing:
        present = ", ".join(bag.topics_present) or "none"
        msg = f"{path}: the bag has no messages on {', '.join(missing)} (topics present: {present})"
        if len(missing) == len(REQUIRED):
            raise BagError(msg)
        warnings.append(msg)
    run_info = {}
    if "hippo_run" in bag.metadata:
        for k, v in bag.metadata["hippo_run"].items():
            try:
                run_info[k] = json.loads(v)
            except ValueError:
                run_info[k] = v
    else:
        warnings.append(f"{path}: no 'hippo_run' metadata; the run is labelled from its messages")

    yaw = YawUnwrapper()
    odo_ns, odo = _unique((_stamp(m), m) for _, m in bag.topic("odometry"))
    states = []
    for m in odo:
        p, q, tw = m.pose.pose.position, m.pose.pose.orientation, m.twist.twist
        phi, th, psi = euler_from_quaternion(q.x, q.y, q.z, q.w)
        states.append([p.x, p.y, p.z, phi, th, yaw(psi), tw.linear.x, tw.linear.y, tw.linear.z,
                       tw.angular.x, tw.angular.y, tw.angular.z])
    sp_ns, sp = _unique((_stamp(m), m) for _, m in bag.topic("setpoint"))
    sp_map = {ns: (m.position.x, m.position.y, m.position.z) for ns, m in zip(sp_ns, sp)}
    idx = [i for i, ns in enumerate(odo_ns) if ns in sp_map]
    if odo_ns and sp_ns and len(idx) < len(odo_ns):
        warnings.append(f"{path}: {len(odo_ns) - len(idx)} odometry ticks have no setpoint of the same stamp")
    t = np.array([odo_ns[i] for i in idx], dtype=np.int64) / 1e9
    state = np.array([states[i] for i in idx]).reshape(-1, 12)
    ref = np.array([sp_map[odo_ns[i]] for i in idx]).reshape(-1, 3)
    error = np.linalg.norm(ref - state[:, 0:3], axis=1) if len(idx) else np.zeros(0)

    ap_ns, ap = _unique((_stamp(m), list(m.torque)) for _, m in bag.topic("motor_torques"))
    cm_ns, cm = _unique((_stamp(m), list(m.torque)) for _, m in bag.topic("motor_commands"))
    st_ns, st = _unique((_stamp(m), m) for _, m in bag.topic("controller_state"))
    applied = np.array([a for a in ap if len(a) == 4]).reshape(-1, 4)
    commands = np.array([c for c in cm if len(c) == 4]).reshape(-1, 4)
    switches, last = [], None
    for ns, m in zip(st_ns, st):
        if last is not None and m.law != last:
            switches.append((ns / 1e9, last, m.law))
        last = m.law
    return RunData(
        path=path, metadata=bag.metadata, run_info=run_info, warnings=warnings, t=t, state=state, ref=ref,
        error=error, t_applied=np.array(ap_ns) / 1e9, applied=applied, t_cmd=np.array(cm_ns) / 1e9,
        commands=commands, t_state=np.array(st_ns) / 1e9, laws=[m.law for m in st],
        storage=np.array([list(m.storage) for m in st]).reshape(-1, 4),
        gains=np.array([list(m.gains) for m in st]).reshape(-1, 8),
        saturating=np.array([bool(m.saturating) for m in st], dtype=bool), law_switches=switches)
