"""Metrics and time series of a recorded run, from the bag alone (no ROS environment).

The metrics use the definitions of the headless runner (``hippo_core.metrics``) on the recorded ticks,
the trajectory is the bag's own (``trajectory_of``), the odometry becomes the state through
``hippo_core.conventions``, and every topic is checked for completeness on the tick grid: the
definitions, the order in which the trajectory and the tick count are looked for, and the warnings
are in docs/modules.md#hippo_baganalysis.
"""
from __future__ import annotations

import dataclasses
import json
import os
from typing import Dict, List, Optional, Tuple

import numpy as np

from hippo_core.conventions import YawUnwrapper, ns_from_stamp, odometry_problem, odometry_values, state_from_odometry
from hippo_core.laws import LAW_LABELS
from hippo_core.metrics import METRIC_KEYS, error_metrics, saturation_fraction
from hippo_core.reference import PAPER_AX, PAPER_AY, PAPER_PERIOD, PAPER_Z_RATE
from hippo_core.trajectories import (Trajectory, TrajectoryError, build_trajectory, parse_spec, trajectory_from_path,
                                     waypoints_trajectory)

from .reader import BagData, BagError, read_bag

REQUIRED = ("odometry", "setpoint")
TOPICS = ("odometry", "ground_truth/odometry", "setpoint", "motor_commands", "motor_torques", "controller_state",
          "/parameter_events", "path")
# topics whose messages the analysis reads (undecodable: the bag cannot be analysed)
ANALYSED = ("odometry", "setpoint", "motor_commands", "motor_torques", "controller_state")
# topic → the last tick index it carries, relative to the run's step count N (N + offset)
TICK_TOPICS = {"odometry": 0, "setpoint": 0, "motor_commands": 0, "controller_state": 0, "motor_torques": -1}
TICK_SHORT = {"odometry": "odo", "setpoint": "sp", "motor_commands": "cmd", "controller_state": "st",
              "motor_torques": "trq"}
ANALYSIS_KEYS = METRIC_KEYS + ("control_effort",)
SETPOINT_TOLERANCE = 1e-6   # m: setpoints farther than this from the trajectory's X_ref are not its setpoints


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
    ticks_run: Optional[int] = None                                       # ticks the run had (k = 0..N), None: unknown
    ticks_source: str = ""                                                # where ticks_run comes from
    ticks_bag: Dict[str, int] = dataclasses.field(default_factory=dict)   # topic → distinct tick stamps in the bag
    missing_ticks: Dict[str, int] = dataclasses.field(default_factory=dict)  # topic → ticks of the run it lacks
    trajectory: Optional[Trajectory] = None                               # the run's, from the bag (trajectory_of)
    trajectory_source: str = ""                                           # where in the bag it comes from
    setpoint_deviation: Optional[float] = None                            # max |setpoint − X_ref(t)| (m)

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

    @property
    def complete(self) -> bool:
        """The bag holds every tick of the run on every tick topic (False also when the count is unknown)."""
        return self.ticks_run is not None and not any(self.missing_ticks.values())

    @property
    def ticks_bag_text(self) -> str:
        """The bag's tick counts as odo/sp/cmd/st/trq."""
        return "/".join(str(self.ticks_bag.get(t, 0)) for t in TICK_TOPICS)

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
        out["ticks_run"] = self.ticks_run
        out["ticks_bag"] = dict(self.ticks_bag)
        out["missing_ticks"] = dict(self.missing_ticks)
        out["complete"] = self.complete
        out["trajectory"] = None if self.trajectory is None else {**self.trajectory.metadata(),
                                                                  "source": self.trajectory_source}
        out["feasibility"] = None if self.trajectory is None else self.trajectory.feasibility().report()
        out["setpoint_deviation_m"] = self.setpoint_deviation
        out["law_switches"] = len(self.law_switches)
        out["warnings"] = list(self.warnings)
        return out


def _num(v):
    try:
        return float(v)
    except (TypeError, ValueError):
        return None


def _unique(pairs):
    """Keep the first message of each stamp (retransmitted ticks are recorded twice)."""
    seen = {}
    for ns, v in pairs:
        seen.setdefault(ns, v)
    ks = sorted(seen)
    return ks, [seen[k] for k in ks]


def _json_values(values: dict) -> dict:
    out = {}
    for k, v in values.items():
        try:
            out[k] = json.loads(v)
        except (TypeError, ValueError):
            out[k] = v
    return out


def _node_parameters(metadata: dict, node: str) -> Optional[dict]:
    """The parameters of ``node`` (any namespace) as the recorder stored them, or None."""
    for k, v in metadata.items():
        if k.startswith("parameters:") and (k.endswith("/" + node) or k == "parameters:" + node):
            return _json_values(v)
    return None


def trajectory_of(run_info: dict, metadata: dict, paths=()) -> Tuple[Optional[Trajectory], str, Optional[str]]:
    """(the run's trajectory, where it comes from, a warning or None), from the bag alone: the reference
    node's parameters, else the run metadata (launch.sh's), else the infinity curve of ax, ay. A waypoint
    file that is gone is read from the points the run metadata keeps (``waypoints``); a ``path``
    trajectory (a Path received at run time) is rebuilt from the Path messages the bag recorded on
    ``path`` (``paths``, in log order) by the nodes' own builder (``trajectories.trajectory_from_path``):
    the last valid one, as the nodes keep the last valid Path (a warning when the run had several)."""
    ref = _node_parameters(metadata, "reference") or {}
    if ref.get("trajectory"):
        spec, params, source = str(ref["trajectory"]), str(ref.get("trajectory_params") or ""), "the reference node's parameters"
        infinity = [ref.get(k) for k in ("ax", "ay", "z_rate", "period")]
    elif run_info.get("trajectory"):
        spec, params, source = str(run_info["trajectory"]), run_info.get("trajectory_params") or "", "'hippo_run'"
        infinity = [run_info.get("ax"), run_info.get("ay"), None, None]
    else:
        spec, params = "infinity", ""
        infinity = [ref.get("ax", run_info.get("ax")), ref.get("ay", run_info.get("ay")), ref.get("z_rate"), ref.get("period")]
        source = "the infinity curve (the bag names no trajectory)"
    if isinstance(params, (list, tuple)):
        params = ",".join(str(p) for p in params)
    name, file = parse_spec(spec)
    if name == "path":
        return _path_trajectory(paths, params, source)
    base = (PAPER_AX, PAPER_AY, PAPER_Z_RATE, PAPER_PERIOD)
    infinity = tuple(_num(v) if _num(v) is not None else b for v, b in zip(infinity, base))
    points = run_info.get("waypoints")
    try:
        if name == "waypoints" and points and not (file and os.path.isfile(file)):
            return (waypoints_trajectory(points, [p for p in str(params).split(",") if p.strip()],
                                         source=f"the points in 'hippo_run' (of {file or 'no file'})"),
                    source + " and the points in 'hippo_run'", None)
        return build_trajectory(spec, params, infinity), source, None
    except (TrajectoryError, ValueError) as exc:
        return None, source, f"its trajectory {spec} ({source}) cannot be rebuilt: {exc}"


def _path_trajectory(paths, params, source) -> Tuple[Optional[Trajectory], str, Optional[str]]:
    """The ``path`` trajectory of the recorded Paths (see ``trajectory_of``)."""
    if not paths:
        return None, source, (f"its trajectory is a Path received at run time ({source}) and the bag holds no "
                              "message on 'path': it cannot be rebuilt")
    valid, bad = [], []
    for msg in paths:
        try:
            valid.append(trajectory_from_path(msg, str(params)))
        except (TrajectoryError, ValueError) as exc:
            bad.append(str(exc))
    if not valid:
        return None, source, f"none of the {len(paths)} Paths on 'path' is valid ({bad[-1]}): the trajectory cannot be rebuilt"
    where = f"{source} and the Path on 'path' of stamp {float(valid[-1].description[4]):.3f} s"
    why = None
    if len(valid) > 1:
        why = (f"the run received {len(valid)} valid Paths on 'path'; the trajectory is the last one's (the earlier ones "
               "were in use before it arrived)")
    return valid[-1], where, why


def setpoint_deviation(trajectory: Trajectory, t: np.ndarray, ref: np.ndarray) -> Optional[float]:
    """max over the ticks of |setpoint − X_ref(t)| (m), None without ticks."""
    if not t.size:
        return None
    return float(np.max(np.linalg.norm(trajectory.sample_many(t)[:, 0:3] - ref, axis=1)))


def run_grid(run_info: dict, metadata: dict) -> Tuple[Optional[int], Optional[int], str]:
    """(N steps, period in ns, source) of the run from its metadata; (None, period or None, "") if unknown."""
    sim = next((v for k, v in metadata.items() if k.startswith("parameters:") and k.endswith("/simulator")), None)
    sim = _json_values(sim) if sim else {}
    period_ns = None
    rate = _num(run_info.get("rate_hz"))
    if rate and rate > 0:
        period_ns = int(round(1e9 / rate))
    elif (_num(sim.get("control_period")) or 0) > 0:
        period_ns = int(round(_num(sim["control_period"]) * 1e9))
    if not period_ns:
        return None, None, ""
    ticks = run_info.get("ticks")
    if isinstance(ticks, int) and not isinstance(ticks, bool) and ticks >= 0:
        return ticks, period_ns, f"the simulator's tick count {ticks}"
    dur = _num(run_info.get("duration_s"))
    if dur is not None and dur > 0:
        return int(round(dur * 1e9 / period_ns)), period_ns, f"{dur:g} s at {1e9 / period_ns:g} Hz in 'hippo_run'"
    dur = _num(sim.get("duration"))
    if dur is not None and dur > 0:
        return (int(round(dur * 1e9 / period_ns)), period_ns,
                f"the simulator's parameters: {dur:g} s at {1e9 / period_ns:g} Hz")
    return None, period_ns, ""


def _ranges(ks: np.ndarray, period_ns: int, most: int = 3) -> str:
    """'t = 0.12–0.15 s, 2.17–3.00 s and 2 more ranges' for the tick indices ks (sorted)."""
    if ks.size == 0:
        return ""
    breaks = np.flatnonzero(np.diff(ks) != 1)
    starts = np.concatenate(([ks[0]], ks[breaks + 1]))
    ends = np.concatenate((ks[breaks], [ks[-1]]))
    parts = []
    for a, b in zip(starts[:most], ends[:most]):
        ta, tb = a * period_ns / 1e9, b * period_ns / 1e9
        parts.append(f"{ta:.2f} s" if a == b else f"{ta:.2f}–{tb:.2f} s")
    more = f" and {starts.size - most} more ranges" if starts.size > most else ""
    return "t = " + ", ".join(parts) + more


def tick_counts(stamps: Dict[str, list], n_steps: Optional[int], period_ns: Optional[int]):
    """(distinct tick stamps per topic, missing ticks per topic, missing tick indices per topic)."""
    have, missing, where = {}, {}, {}
    for topic, off in TICK_TOPICS.items():
        ns = np.unique(np.asarray(stamps.get(topic, []), dtype=np.int64))
        if period_ns is None:
            have[topic] = int(ns.size)
            continue
        on_grid = ns[(ns % period_ns) == 0] // period_ns
        if n_steps is not None:
            last = n_steps + off
            on_grid = on_grid[(on_grid >= 0) & (on_grid <= last)]
            gap = np.setdiff1d(np.arange(max(last + 1, 0), dtype=np.int64), on_grid, assume_unique=True)
            missing[topic], where[topic] = int(gap.size), gap
        have[topic] = int(on_grid.size)
    return have, missing, where


def _fields(path: str, topic: str, fn):
    """``fn()``, turning a decoded message without the expected fields into a BagError naming the bag."""
    try:
        return fn()
    except (AttributeError, TypeError, ValueError, IndexError, KeyError) as exc:
        raise BagError(f"{path}: the messages on {topic} do not have the fields the analysis reads "
                       f"({type(exc).__name__}: {exc}); the bag's schema for {topic} is damaged or of another "
                       "message version") from None


def load_run(path: str) -> RunData:
    """Read a bag and line up its ticks; raises BagError when it holds no usable run at all."""
    bag: BagData = read_bag(path, TOPICS)
    warnings = list(bag.warnings)
    for topic in ANALYSED:
        why = bag.undecodable_reason(topic)
        if why and not bag.topic(topic):
            raise BagError(f"{path}: the messages on {topic} cannot be decoded: {why}")
    missing = [t for t in REQUIRED if not bag.topic(t)]
    if missing:
        present = ", ".join(bag.topics_present) or "none"
        msg = f"{path}: the bag has no messages on {', '.join(missing)} (topics present: {present})"
        if len(missing) == len(REQUIRED):
            raise BagError(msg)
        warnings.append(msg)
    run_info = {}
    if "hippo_run" in bag.metadata:
        run_info = _json_values(bag.metadata["hippo_run"])
    else:
        warnings.append(f"{path}: no 'hippo_run' metadata; the run is labelled from its messages")

    yaw = YawUnwrapper()
    # the metrics use the true state where the simulator published it (noisy odometry), else the odometry
    truth = "ground_truth/odometry" if bag.topic("ground_truth/odometry") else "odometry"
    odo_ns, odo = _fields(path, "odometry", lambda: _unique((ns_from_stamp(m.header.stamp), m)
                                                             for _, m in bag.topic(truth)))
    good_ns, states, bad = [], [], []
    for ns, m in zip(odo_ns, odo):
        problem = _fields(path, "odometry", lambda m=m: odometry_problem(odometry_values(m)))
        if problem:
            bad.append((ns, problem))
            continue
        good_ns.append(ns)
        states.append(state_from_odometry(m, yaw))
    if bad:
        warnings.append(f"{path}: {len(bad)} odometry messages are not a state ({bad[0][1]} at t = "
                        f"{bad[0][0] / 1e9:.3f} s{', ...' if len(bad) > 1 else ''}); skipped them")
    sp_ns, sp = _fields(path, "setpoint", lambda: _unique((ns_from_stamp(m.header.stamp), m)
                                                          for _, m in bag.topic("setpoint")))
    sp_map = _fields(path, "setpoint", lambda: {ns: (float(m.position.x), float(m.position.y), float(m.position.z))
                                                for ns, m in zip(sp_ns, sp)})
    paths = _fields(path, "path", lambda: [m for _, m in bag.topic("path")])
    trajectory, tr_source, why = trajectory_of(run_info, bag.metadata, paths)
    if why:
        warnings.append(f"{path}: {why}")
    ctl = _node_parameters(bag.metadata, "controller") or {}
    if not sp_ns and good_ns and trajectory is not None and not tr_source.startswith("the infinity curve") \
            and ctl.get("reference_time_origin", "stamp") == "stamp":
        # no setpoints (an any-source controller without the reference node): the reference is the
        # trajectory the bag names, at the odometry's stamps, as the controller evaluated it
        sp_map = {ns: tuple(float(c) for c in row) for ns, row in
                  zip(good_ns, trajectory.sample_many(np.array(good_ns, dtype=np.int64) / 1e9)[:, 0:3])}
        warnings.append(f"{path}: the error is taken against the trajectory {trajectory.spec()} ({tr_source}) at the "
                        "odometry's stamps, as an any-source controller evaluates it")
    idx = [i for i, ns in enumerate(good_ns) if ns in sp_map]
    if good_ns and sp_ns and len(idx) < len(good_ns):
        warnings.append(f"{path}: {len(good_ns) - len(idx)} odometry ticks have no setpoint of the same stamp")
    t = np.array([good_ns[i] for i in idx], dtype=np.int64) / 1e9
    state = np.array([states[i] for i in idx]).reshape(-1, 12)
    ref = np.array([sp_map[good_ns[i]] for i in idx]).reshape(-1, 3)
    error = np.linalg.norm(ref - state[:, 0:3], axis=1) if len(idx) else np.zeros(0)

    ap_ns, ap = _fields(path, "motor_torques", lambda: _unique((ns_from_stamp(m.header.stamp), list(m.torque))
                                                               for _, m in bag.topic("motor_torques")))
    cm_ns, cm = _fields(path, "motor_commands", lambda: _unique((ns_from_stamp(m.header.stamp), list(m.torque))
                                                                for _, m in bag.topic("motor_commands")))

    def controller_state():
        st_ns, st = _unique((ns_from_stamp(m.header.stamp), m) for _, m in bag.topic("controller_state"))
        return (st_ns, [str(m.law) for m in st], np.array([list(m.storage) for m in st], dtype=float).reshape(-1, 4),
                np.array([list(m.gains) for m in st], dtype=float).reshape(-1, 8),
                np.array([bool(m.saturating) for m in st], dtype=bool))

    st_ns, laws, storage, gains, saturating = _fields(path, "controller_state", controller_state)
    applied = np.array([a for a in ap if len(a) == 4]).reshape(-1, 4)
    commands = np.array([c for c in cm if len(c) == 4]).reshape(-1, 4)
    switches, last = [], None
    for ns, law in zip(st_ns, laws):
        if last is not None and law != last:
            switches.append((ns / 1e9, last, law))
        last = law

    # completeness: the run's ticks against the bag's stamps, per topic
    n_steps, period_ns, source = run_grid(run_info, bag.metadata)
    have, lack, where = tick_counts({"odometry": odo_ns, "setpoint": sp_ns, "motor_commands": cm_ns,
                                     "controller_state": st_ns, "motor_torques": ap_ns}, n_steps, period_ns)
    ticks_run = None if n_steps is None else n_steps + 1
    if ticks_run is None:
        warnings.append(f"{path}: the bag does not say how many ticks the run had (no duration_s and rate_hz in "
                        "'hippo_run', no simulator parameters); its completeness is not checked")
    elif any(lack.values()):
        parts = [f"{topic} {have[topic]} of {ticks_run + off} (missing {_ranges(where[topic], period_ns)})"
                 for topic, off in TICK_TOPICS.items() if lack[topic]]
        warnings.append(f"{path}: incomplete: the run had {ticks_run} ticks ({source}); the bag holds "
                        + "; ".join(parts))
    deviation = None if trajectory is None or not sp_ns else setpoint_deviation(trajectory, t, ref)
    if deviation is not None and deviation > SETPOINT_TOLERANCE:
        warnings.append(f"{path}: the setpoints are up to {deviation:.3g} m from the trajectory {trajectory.spec()} "
                        f"({tr_source}): they are not its setpoints")
    return RunData(
        path=path, metadata=bag.metadata, run_info=run_info, warnings=warnings, t=t, state=state, ref=ref,
        error=error, t_applied=np.array(ap_ns) / 1e9, applied=applied, t_cmd=np.array(cm_ns) / 1e9,
        commands=commands, t_state=np.array(st_ns) / 1e9, laws=laws, storage=storage, gains=gains,
        saturating=saturating, law_switches=switches, ticks_run=ticks_run, ticks_source=source,
        ticks_bag=have, missing_ticks=lack, trajectory=trajectory, trajectory_source=tr_source,
        setpoint_deviation=deviation)
