"""Metrics table and a Markdown report (with PNG figures) for any set of recorded runs."""
from __future__ import annotations

import csv
import os
from typing import List, Sequence

from hippo_experiments.figures import error_figure, storage_gain_figure, torque_figure, trajectory_figure

from .analysis import ANALYSIS_KEYS, TICK_SHORT, TICK_TOPICS, RunData

COLUMNS = ("label",) + ANALYSIS_KEYS
TICKS_HEAD = "bag ticks " + "/".join(TICK_SHORT[t] for t in TICK_TOPICS)


def _fmt(v, w=12):
    return "-".rjust(w) if v is None else f"{v:{w}.4f}"


def _ticks_run(r: RunData) -> str:
    return "?" if r.ticks_run is None else str(r.ticks_run)


def _trajectory_name(r: RunData) -> str:
    return r.trajectory.name if r.trajectory is not None else str(r.run_info.get("trajectory", "?")).partition(":")[0]


def table(runs: Sequence[RunData]) -> str:
    """One row per run: the metrics, the ticks the run had and the ticks the bag holds per topic
    (odometry/setpoint/motor_commands/controller_state/motor_torques; a trailing ! marks a gap)."""
    head = (f"{'run':<34}" + "".join(f"{k:>21}" for k in ANALYSIS_KEYS) + f"{'run ticks':>11}"
            + f"  {TICKS_HEAD}")
    lines = [head, "-" * len(head)]
    for r in runs:
        m = r.metrics()
        lines.append(f"{r.label:<34}" + "".join(_fmt(m[k], 21) for k in ANALYSIS_KEYS) + f"{_ticks_run(r):>11}"
                     + f"  {r.ticks_bag_text}{'' if r.complete else ' !'}")
    return "\n".join(lines)


def write_csv(runs: Sequence[RunData], path: str) -> str:
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["bag", "law", "disturbance", "rate_hz", "ticks"] + list(ANALYSIS_KEYS) + ["ticks_run"]
                   + [f"ticks_{t}" for t in TICK_TOPICS] + ["complete"])
        for r in runs:
            s = r.summary()
            w.writerow([s["bag"], s["law"], s["disturbance"], s["rate_hz"], s["ticks"]]
                       + ["" if s[k] is None else repr(s[k]) for k in ANALYSIS_KEYS]
                       + ["" if r.ticks_run is None else r.ticks_run]
                       + [r.ticks_bag.get(t, 0) for t in TICK_TOPICS] + [str(r.complete).lower()])
    return path


def write_report(runs: Sequence[RunData], out_dir: str, title: str = "hippo runs") -> str:
    """report.md with the table, the figures and each run's settings, in ``out_dir``."""
    os.makedirs(out_dir, exist_ok=True)
    figs: List[str] = []
    groups = {}
    for r in runs:
        groups.setdefault(r.disturbance, []).append(r)
    for dist, rs in sorted(groups.items()):
        names = sorted({_trajectory_name(r) for r in rs})
        figs.append(trajectory_figure(rs, os.path.join(out_dir, f"trajectories_dist-{dist}.png"),
                                      f"Trajectories ({', '.join(names)}), disturbance {dist}"))
        figs.append(error_figure(rs, os.path.join(out_dir, f"error_dist-{dist}.png"),
                                 f"Tracking error, disturbance {dist}"))
    figs.append(torque_figure(runs, os.path.join(out_dir, "motor_torques.png")))
    figs.append(storage_gain_figure(runs, os.path.join(out_dir, "storage_and_gains.png")))
    lines = [f"# {title}", "", "| run | " + " | ".join(ANALYSIS_KEYS) + f" | run ticks | {TICKS_HEAD} |",
             "|---|" + "---|" * (len(ANALYSIS_KEYS) + 2)]
    for r in runs:
        m = r.metrics()
        lines.append(f"| {r.label} | " + " | ".join("-" if m[k] is None else f"{m[k]:.4f}" for k in ANALYSIS_KEYS)
                     + f" | {_ticks_run(r)} | {r.ticks_bag_text}{'' if r.complete else ' (incomplete)'} |")
    lines += ["", "Errors are ‖X − X_ref‖ in m at every control tick (mean/max after 20 s, mean over the last 20 s);",
              "saturation_fraction is the share of ticks whose requested motor command exceeds the limit;",
              "control_effort is the mean over ticks of Σ T_i² of the applied motor torques;",
              "run ticks are the ticks t_0..t_N the run had (from its metadata); bag ticks are the distinct",
              "tick stamps the bag holds on odometry/setpoint/motor_commands/controller_state/motor_torques",
              "(motor_torques: one per step, N).", ""]
    for f in figs:
        lines += [f"![{os.path.basename(f)}]({os.path.basename(f)})", ""]
    lines += ["## Looking at a run", "",
              "Each run is a bag directory (rosbag2's layout, listed below). To see one in Foxglove, open its",
              "`.mcap` (Open local file(s)) and import the layout `foxglove/hippo.json` of the hippo repository",
              "(Layouts → Import from file): the 3D view (frame `map`, ENU) with the hull, the reference path and",
              "point, the error norm, V1..V4 and the gains in use, the motor torques against their limits and the",
              "saturation flag.", "",
              "## Runs", ""]
    for r in runs:
        lines.append(f"### {r.label}")
        lines.append(f"- bag directory: `{r.path}` (rosbag2 layout: metadata.yaml + .mcap)" if os.path.isdir(r.path)
                     else f"- bag: `{r.path}`")
        if r.trajectory is not None:
            tr = r.trajectory
            lines.append(f"- trajectory ({r.trajectory_source}): {tr.spec()} " + " ".join(tr.param_args()))
            lines.append(f"- feasibility: {tr.feasibility().report()}")
            if r.setpoint_deviation is not None:
                lines.append(f"- setpoints against the trajectory's X_ref(t): at most {r.setpoint_deviation:.3g} m apart")
        for k, v in sorted(r.run_info.items()):
            lines.append(f"- {k}: {v}" if k != "waypoints" else f"- waypoints: {len(v)} points")
        ctl = r.metadata.get("parameters:/controller") or next(
            (v for k, v in r.metadata.items() if k.endswith("/controller")), None)
        if ctl:
            law = ctl.get("control_law")
            gains = {k: v for k, v in ctl.items() if law and k.startswith(f"{law}.")}
            lines.append(f"- controller gains ({law}): " + ", ".join(f"{k.split('.', 1)[1]} = {v}" for k, v in sorted(gains.items())))
        if r.law_switches:
            lines.append("- law switches: " + "; ".join(f"t = {t:.2f} s {a} → {b}" for t, a, b in r.law_switches))
        for w in r.warnings:
            lines.append(f"- warning: {w}")
        lines.append("")
    path = os.path.join(out_dir, "report.md")
    with open(path, "w") as fh:
        fh.write("\n".join(lines))
    return path
