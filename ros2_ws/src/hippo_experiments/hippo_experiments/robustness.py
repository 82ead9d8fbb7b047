"""Robustness campaign (issue 10): Monte Carlo draws of a plant that is not the model, per law.

Topics, parameters, modes and formats in full: docs/modules.md#robustness-campaign.
"""
from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import math
import os
import sys
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from hippo_core.design import SampledDesign, motor_lag, noise_sigmas
from hippo_core.gains import check_law
from hippo_core.laws import LAW_LABELS
from hippo_core.sensing import load_sensing, sensing_overrides

from . import headless_cli
from .campaign import add_engine_options, check_engine_options, run_or_report, stderr_progress
from .headless import Scenario
from .mission_draws import CURRENT_SPEED, FAMILIES, WATERS, draw_current, draw_mission

LAWS = ("pd", "passive", "concave_passive")
CPASSIVE = "concave_passive"
METRIC = "mean_after_20s"
SATURATION = "saturation_fraction"

_DESIGN_FIELDS = {f.name: f for f in dataclasses.fields(SampledDesign)}


# ---- conditions and presets -------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class Condition:
    """One setting of the imperfections; ``draws`` seeds of it (one if nothing in it is random)."""

    name: str
    odom_noise: str = "none"
    motor_lag: str = "0"
    model_motor_lag: float = 0.0
    mismatch: float = 0.0
    disturbance: bool = False
    rate_hz: float = 100.0
    draws: int = 1
    sensing: str = "ideal"            # what the vehicle measures (issue 19: mocap, vision, a YAML file)
    outages: bool = True              # the profile's random outages (False: none)
    outage_window: tuple = (0.0, 0.0)   # a scripted outage (start, length) s
    estimator_process: str = "nominal"  # the estimator's process noise (hippo_core.estimator)
    family: str = ""                  # issue 22: a random mission of this family per seed (mission_draws)
    water: str = "still"              # ... in this water: still, current (0.2 m/s), walk (Gauss–Markov about it)
    vision: tuple = ()                # the --vision-* overrides (rate, delay, sigma, outage; None: the profile's)

    def random(self, bias_walk=(0.0, 0.0, 0.0, 0.0)) -> bool:
        return (any(noise_sigmas(self.odom_noise)) or self.mismatch > 0.0 or any(bias_walk)
                or self.sensing != "ideal" or bool(self.family))

    def sensing_profile(self):
        """The condition's SensingProfile (``hippo_core.sensing``), its outages as set here."""
        prof = load_sensing(self.sensing)
        if prof.ideal:
            return prof
        prof = sensing_overrides(prof, *self.vision)
        ch = {"outage_window": tuple(float(v) for v in self.outage_window)}
        if not self.outages:
            ch.update(outage_every=0.0, outage_length=0.0)
        return prof.replace(**ch)

    def seeds(self, seed0: int = 0, bias_walk=(0.0, 0.0, 0.0, 0.0)) -> List[int]:
        return list(range(seed0, seed0 + (max(1, self.draws) if self.random(bias_walk) else 1)))

    def describe(self) -> str:
        lag = motor_lag(self.motor_lag)
        if self.sensing != "ideal":
            parts = [f"sensing {self.sensing}" + ("" if self.outages else " (no outages)")]
            if self.rate_hz < 100.0:
                parts.append(f"IMU and depth at {self.rate_hz:g} Hz")
            if self.estimator_process != "nominal":
                parts.append(f"estimator process noise {self.estimator_process}")
            if self.outage_window[1] > 0:
                parts.append(f"one outage of {self.outage_window[1]:g} s at {self.outage_window[0]:g} s")
            parts += [f"{flag} {v}" for flag, v in zip(VISION_FLAGS, self.vision) if v is not None]
        else:
            parts = [f"noise {self.odom_noise}"]
        if self.family:
            water = {"still": "still water", "current": f"{CURRENT_SPEED:g} m/s current, random heading",
                     "walk": f"Gauss-Markov current about {CURRENT_SPEED:g} m/s, random heading"}[self.water]
            parts.insert(0, f"random {self.family} missions, {water}")
        if any(lag):
            parts.append(f"motor lag {self.motor_lag} s (controller assumes {self.model_motor_lag:g} s)")
        if self.mismatch:
            parts.append(f"mismatch F={self.mismatch:g}")
        parts.append("disturbance" if self.disturbance else "no disturbance")
        parts.append(f"{self.rate_hz:g} Hz")
        return ", ".join(parts)


def _pair(name: str, **kw) -> List[Condition]:
    """The condition without and with the disturbance."""
    return [Condition(name, disturbance=False, **kw), Condition(name + "_dist", disturbance=True, **kw)]


ALL_AT_ONCE = dict(odom_noise="tank", motor_lag="0.05", model_motor_lag=0.025, mismatch=0.2, disturbance=True,
                   draws=50)   # the controller's lag 50 % off (it assumes 25 ms of the plant's 50 ms)

TARGET_CONDITIONS = (
    _pair("none") + _pair("good", odom_noise="good", draws=10) + _pair("tank", odom_noise="tank", draws=10)
    + _pair("harsh", odom_noise="harsh", draws=10)
    + _pair("lag50_known", motor_lag="0.05", model_motor_lag=0.05)
    + _pair("lag20_unknown", motor_lag="0.02", model_motor_lag=0.0)
    + _pair("mismatch0.2", mismatch=0.2, draws=50)
    + [Condition("all_dist", **ALL_AT_ONCE), Condition("all_dist_50Hz", rate_hz=50.0, **ALL_AT_ONCE)]
)

QUICK_CONDITIONS = (
    Condition("none"),
    Condition("tank", odom_noise="tank", draws=2),
    Condition("tank_dist", odom_noise="tank", disturbance=True, draws=2),
    Condition("lag50_known", motor_lag="0.05", model_motor_lag=0.05),
    Condition("mismatch0.2_dist", mismatch=0.2, disturbance=True, draws=2),
)

SENSING_ALL_AT_ONCE = dict(sensing="vision", motor_lag="0.05", model_motor_lag=0.025, mismatch=0.2,
                          disturbance=True, draws=50, estimator_process="robust")   # a plant known to be off
SENSING_CONDITIONS = (
    _pair("mocap", sensing="mocap", draws=10) + _pair("vision", sensing="vision", draws=10)
    + [Condition("vision_steady", sensing="vision", outages=False, draws=10),
       Condition("vision_outage40", sensing="vision", outages=False, outage_window=(40.0, 5.0), draws=10),
       Condition("vision_all_dist", **SENSING_ALL_AT_ONCE),
       Condition("vision_all_dist_50Hz", rate_hz=50.0, **SENSING_ALL_AT_ONCE)]
)

MISSION_CONDITIONS = tuple(Condition(f"{fam}_{water}", odom_noise="tank", family=fam, water=water, draws=50)
                           for fam in FAMILIES for water in WATERS)

PRESETS = {
    "targets": (tuple(TARGET_CONDITIONS), 100.0, "issue 10's targets: 100 s runs, 10 seeds per noise "
                                                 "profile, 50 mismatch draws, all at once at 100 and 50 Hz"),
    "quick": (QUICK_CONDITIONS, 25.0, "a few draws of 25 s (for tests and a first look)"),
    "sensing": (SENSING_CONDITIONS, 100.0, "issue 19's targets: the vehicle's own senses (mocap, vision, one "
                                           "5 s outage, everything at once at 100 and 50 Hz)"),
    "missions": (MISSION_CONDITIONS, 100.0, "issue 22's targets: 50 random feasible missions per family (circle, "
                                            "helix, lawnmower, waypoints) in still water, a 0.2 m/s current and a "
                                            "Gauss-Markov current; tank noise, robust design"),
}


# ---- targets ---------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class Target:
    """One line of issue 10's targets on one condition. ``kind``:
    ``median`` / ``max`` / ``sat_median``: C-Passive's figure <= ``value``;
    ``win``: C-Passive's win fraction >= ``value``;
    ``best_median``: C-Passive's median is the lowest of the laws;
    ``vs_passive``: C-Passive's median <= Passive's;
    ``within``: every law's median within ``value`` (relative) of its median in condition ``ref``;
    ``vs_passive_ratio``: C-Passive's median <= ``value`` × Passive's;
    ``not_lost``: no law whose median in ``ref`` is below ``LOST`` m has a median above it here;
    ``recovery``: in every seed C-Passive's mean error over 10–15 s after the outage of this condition
    ends is within ``value`` (relative) of the same seed's in ``ref`` (the condition without it)."""

    condition: str
    kind: str
    value: float = 0.0
    ref: Optional[str] = None
    at: float = 0.0            # ``recovery``: start of the 5 s window compared (s)


LOST = 0.5   # m: a mean error after 20 s above it has lost the reference
WINDOW = 5.0  # s: the windows of a sensed run's ``error_5s`` (headless RunResult.summary)

SENSING_TARGETS = (
    Target("mocap", "median", 0.008), Target("mocap_dist", "median", 0.030),
    Target("mocap", "win", 1.0), Target("mocap_dist", "win", 1.0),
    Target("mocap", "vs_passive_ratio", 0.6), Target("mocap_dist", "vs_passive_ratio", 0.6),
    Target("vision", "median", 0.030), Target("vision_dist", "median", 0.050),
    Target("vision", "sat_median", 0.20), Target("vision", "win", 1.0), Target("vision_dist", "win", 1.0),
    Target("vision_outage40", "not_lost", ref="vision_steady"),
    Target("vision_outage40", "recovery", 0.20, ref="vision_steady", at=55.0),
    Target("vision_all_dist", "win", 0.90), Target("vision_all_dist", "median", 0.10),
    Target("vision_all_dist_50Hz", "win", 0.90), Target("vision_all_dist_50Hz", "median", 0.10),
)

TARGETS = (
    Target("none", "median", 0.018), Target("none_dist", "median", 0.037),
    Target("good", "within", 0.20, "none"), Target("good_dist", "within", 0.20, "none_dist"),
    Target("tank", "median", 0.030), Target("tank", "sat_median", 0.10), Target("tank", "win", 1.0),
    Target("tank_dist", "median", 0.050), Target("tank_dist", "win", 1.0),
    Target("harsh", "best_median"), Target("harsh", "median", 0.10),
    Target("harsh_dist", "best_median"), Target("harsh_dist", "median", 0.12),
    Target("lag50_known", "median", 0.020), Target("lag50_known_dist", "median", 0.040),
    Target("lag20_unknown", "vs_passive"), Target("lag20_unknown_dist", "vs_passive"),
    Target("mismatch0.2", "win", 0.95), Target("mismatch0.2", "max", 0.30),
    Target("mismatch0.2_dist", "win", 0.95), Target("mismatch0.2_dist", "max", 0.30),
    Target("all_dist", "win", 0.90), Target("all_dist", "median", 0.08),
    Target("all_dist_50Hz", "win", 0.90), Target("all_dist_50Hz", "median", 0.08),
)


def mission_targets(conditions: Sequence[Condition]) -> List[Target]:
    """Issue 22's targets on each mission condition: C-Passive best in >= 90 % of the draws; its median
    <= 0.03 m in still water, <= 0.05 m in a current; in a current no C-Passive run loses the reference."""
    out = []
    for c in conditions:
        if c.family:
            out += [Target(c.name, "win", 0.90), Target(c.name, "median", 0.03 if c.water == "still" else 0.05)]
            if c.water != "still":
                out.append(Target(c.name, "max", LOST))
    return out


def evaluate_target(t: Target, stats: dict, win: dict) -> Optional[dict]:
    """``{condition, target, measured, pass}`` of one target, or None if its conditions are not in the
    report (or C-Passive is not among the laws)."""
    st = stats.get(t.condition)
    if st is None or CPASSIVE not in st:
        return None
    cp = st[CPASSIVE]
    if t.kind in ("median", "max", "sat_median"):
        what = {"median": "median", "max": "max", "sat_median": "saturation fraction median"}[t.kind]
        m = cp[t.kind]
        text, measured, ok = f"C-Passive {what} <= {t.value:g}", m, m is not None and m <= t.value
    elif t.kind == "win":
        w = win.get(t.condition, {}).get("fraction")
        text, measured, ok = f"C-Passive best in >= {100 * t.value:g} % of draws", w, w is not None and w >= t.value
    elif t.kind == "best_median":
        others = [st[l]["median"] for l in st if l != CPASSIVE]
        m = cp["median"]
        best_other = min(others) if others else None
        text = "C-Passive median the lowest of the laws (next best)"
        measured = m
        ok = m is not None and best_other is not None and m < best_other
        return {"condition": t.condition, "target": text, "measured": measured, "pass": ok,
                "compared_with": best_other}
    elif t.kind == "vs_passive":
        if "passive" not in st:
            return None
        p = st["passive"]["median"]
        m = cp["median"]
        return {"condition": t.condition, "target": "C-Passive median <= Passive median", "measured": m,
                "compared_with": p, "pass": m is not None and p is not None and m <= p}
    elif t.kind == "vs_passive_ratio":
        if "passive" not in st:
            return None
        p, m = st["passive"]["median"], cp["median"]
        ok = m is not None and p is not None and m <= t.value * p
        return {"condition": t.condition, "target": f"C-Passive median <= {t.value:g} x Passive median",
                "measured": m, "compared_with": p, "pass": bool(ok)}
    elif t.kind == "not_lost":
        ref = stats.get(t.ref)
        if ref is None:
            return None
        kept = [law for law in st if ref.get(law, {}).get("median") is not None and ref[law]["median"] <= LOST]
        worst = max((st[law]["median"] if st[law]["median"] is not None else math.inf) for law in kept) if kept else None
        text = f"no law that keeps the reference in '{t.ref}' loses it (largest median of those, <= {LOST:g} m)"
        measured, ok = worst, worst is not None and worst <= LOST
    elif t.kind == "recovery":
        ref = stats.get(t.ref, {}).get(CPASSIVE)
        if ref is None:
            return None
        i = int(t.at // WINDOW)
        mine, theirs = cp.get("windows", {}), ref.get("windows", {})
        ratios = [mine[sd][i] / theirs[sd][i] - 1.0 for sd in mine
                  if sd in theirs and len(mine[sd]) > i and len(theirs[sd]) > i and theirs[sd][i] > 0]
        m = max(ratios) if ratios else None
        text = (f"C-Passive's error over {t.at:g}-{t.at + WINDOW:g} s within {100 * t.value:g} % of '{t.ref}' in "
                f"every seed (largest relative excess)")
        measured, ok = m, m is not None and m <= t.value
    elif t.kind == "within":
        ref = stats.get(t.ref)
        if ref is None:
            return None
        devs = []
        for law, s in st.items():
            r = ref.get(law, {}).get("median")
            if r is None or s["median"] is None or not r > 0:
                devs.append(math.inf)
            else:
                devs.append(abs(s["median"] / r - 1.0))
        m = max(devs) if devs else None
        text = f"every law's median within {100 * t.value:g} % of '{t.ref}' (largest relative deviation)"
        measured, ok = m, m is not None and m <= t.value
    else:
        raise ValueError(f"unknown target kind {t.kind!r}")
    return {"condition": t.condition, "target": text, "measured": measured, "pass": bool(ok)}


# ---- jobs ------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class Job:
    condition: str
    seed: int
    law: str
    scenario: Scenario
    mission: Optional[dict] = None     # a mission condition's draw (mission_draws), its current included


def jobs(conditions: Sequence[Condition], laws: Sequence[str] = LAWS, base: Optional[dict] = None,
         seed0: int = 0, design_of: Optional[Callable[[float], SampledDesign]] = None) -> List[Job]:
    """Every (condition, seed, law) as a job; ``base``: further Scenario fields (duration, design, ...);
    ``design_of(model_motor_lag)``: the design for the condition's assumed motor lag (default: the
    base design with that lag as its ``model_motor_lag``)."""
    base = dict(base or {})
    out = []
    for c in conditions:
        for seed in c.seeds(seed0, base.get("bias_walk", (0.0, 0.0, 0.0, 0.0))):
            for law in laws:
                kw = dict(base, law=law, disturbance=c.disturbance, mode="sampled", rate_hz=float(c.rate_hz),
                          odom_noise=c.odom_noise, motor_lag=c.motor_lag, mismatch=float(c.mismatch), seed=seed,
                          sensing=c.sensing_profile(), estimator_process=c.estimator_process)
                kw.setdefault("log_rate_hz", 1.0)   # metrics only, as headless.sh without --out
                kw["design"] = (design_of(c.model_motor_lag) if design_of is not None else
                                dataclasses.replace(base.get("design", SampledDesign()),
                                                    model_motor_lag=motor_lag(c.model_motor_lag)))
                mission = None
                if c.family:
                    mission = dict(draw_mission(c.family, seed), water=c.water, sensing=c.sensing)
                    mission["current"], mission["current_walk"] = draw_current(c.water, seed)
                    kw.update({k: mission[k] for k in ("trajectory", "trajectory_params", "waypoints", "current",
                                                       "current_walk")})
                out.append(Job(c.name, seed, law, Scenario(**kw), mission))
    return out


# ---- statistics ------------------------------------------------------------------------------

def _err(result: Optional[dict], key: str = METRIC) -> float:
    v = None if result is None else result.get(key)
    return float(v) if v is not None and math.isfinite(float(v)) else math.inf


def draw_rows(job_list: Sequence[Job], results: Sequence[Optional[dict]], failed: Sequence[bool]) -> List[dict]:
    """One row per job that has an outcome (finished or failed; jobs not run are left out)."""
    rows = []
    for j, r, f in zip(job_list, results, failed):
        if r is None and not f:
            continue
        rows.append({"condition": j.condition, "seed": j.seed, "law": j.law,
                     "error": _err(r), "saturation": (None if r is None else r.get(SATURATION)),
                     "failed": bool(f), "diverged_at_s": (None if r is None else r.get("diverged_at_s")),
                     "error_5s": (None if r is None else r.get("error_5s")), "mission": j.mission})
    return rows


def _stat(values: Sequence[float], q: float) -> Optional[float]:
    """numpy's default (linear) percentile, also where infinite errors are involved (numpy's
    interpolation gives NaN from inf − inf or 0·inf there): inf when it interpolates towards one."""
    if not len(values):
        return None
    v = np.sort(np.asarray(values, dtype=float))
    if np.all(np.isfinite(v)):
        return float(np.percentile(v, q))
    pos = q / 100.0 * (v.size - 1)
    lo, hi = int(math.floor(pos)), int(math.ceil(pos))
    t = pos - lo
    if t == 0.0 or v[lo] == v[hi]:
        return float(v[lo])
    return math.inf if not math.isfinite(v[hi]) else float(v[lo] + t * (v[hi] - v[lo]))


def statistics(rows: Sequence[dict], conditions: Sequence[str], laws: Sequence[str]) -> Tuple[dict, dict]:
    """``stats[condition][law]`` = {n, failed, median, p90, max, sat_median} of the errors over the
    draws; ``win[condition]`` = {draws, wins, fraction}: C-Passive's lowest-error draws among the
    draws that every law finished or failed (a failed or diverged run counts as an infinite error,
    ties are not wins)."""
    stats: Dict[str, dict] = {}
    win: Dict[str, dict] = {}
    for c in conditions:
        cr = [r for r in rows if r["condition"] == c]
        stats[c] = {}
        for law in laws:
            lr = [r for r in cr if r["law"] == law]
            errs = [r["error"] for r in lr]
            sats = [r["saturation"] for r in lr if r["saturation"] is not None]
            stats[c][law] = {"n": len(lr), "failed": sum(r["failed"] for r in lr),
                             "median": _stat(errs, 50), "p90": _stat(errs, 90), "max": _stat(errs, 100),
                             "sat_median": _stat(sats, 50)}
            windows = {r["seed"]: r["error_5s"] for r in lr if r.get("error_5s")}
            if windows:
                stats[c][law]["windows"] = windows
        if CPASSIVE in laws and len(laws) > 1:
            by_seed: Dict[int, dict] = {}
            for r in cr:
                by_seed.setdefault(r["seed"], {})[r["law"]] = r["error"]
            complete = [d for d in by_seed.values() if all(l in d for l in laws)]
            wins = sum(1 for d in complete if d[CPASSIVE] < min(d[l] for l in laws if l != CPASSIVE))
            win[c] = {"draws": len(complete), "wins": wins,
                      "fraction": (wins / len(complete)) if complete else None}
    return stats, win


# ---- report ----------------------------------------------------------------------------------

def _f(v, w=8, d=4) -> str:
    if v is None:
        return "-".rjust(w)
    if v == math.inf:
        return "inf".rjust(w)
    return f"{v:{w}.{d}f}"


def report_text(conditions: Sequence[Condition], laws: Sequence[str], stats: dict, win: dict,
                targets: Sequence[dict], note: str = "") -> str:
    lines = [f"mean position error after 20 s [m] over the draws ({note})" if note else
             "mean position error after 20 s [m] over the draws"]
    head = f"{'condition':<20} {'law':<10} {'draws':>5} {'median':>8} {'p90':>8} {'max':>8} {'sat.med':>8} {'failed':>6}"
    lines += [head, "-" * len(head)]
    for c in conditions:
        st = stats[c.name]
        for i, law in enumerate(laws):
            s = st[law]
            lines.append(f"{(c.name if i == 0 else ''):<20} {LAW_LABELS.get(law, law):<10} {s['n']:>5d} "
                         f"{_f(s['median'])} {_f(s['p90'])} {_f(s['max'])} {_f(s['sat_median'], 8, 3)} {s['failed']:>6d}")
        w = win.get(c.name)
        wtxt = "" if not w or w["fraction"] is None else f"; C-Passive best in {w['wins']}/{w['draws']} draws ({w['fraction']:.2f})"
        lines.append(f"{'':<20} ({c.describe()}{wtxt})")
    if targets:
        lines += ["", "targets:"]
        for t in targets:
            mark = "PASS" if t["pass"] else "FAIL"
            extra = f" vs {_f(t['compared_with'], 0)}" if t.get("compared_with") is not None else ""
            lines.append(f"  [{mark}] {t['condition']:<20} {t['target']}: measured {_f(t['measured'], 0)}{extra}")
        n_pass = sum(t["pass"] for t in targets)
        lines.append(f"  {n_pass} of {len(targets)} targets met")
    return "\n".join(lines)


def _json_num(v):
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def _clean(obj):
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    return _json_num(obj)


def markdown_table(conditions: Sequence[Condition], laws: Sequence[str], stats: dict, win: dict,
                   targets: Sequence[dict], meta: dict) -> str:
    """The campaign as a Markdown table (what the README and docs quote): per condition the median of
    each law, C-Passive's p90, max, saturation and win fraction, and the targets of that condition."""
    design = (meta.get("design") or {}).get("preset", "?")
    head = ["condition", "draws"] + [f"{LAW_LABELS.get(law, law)} median" for law in laws]
    cp = CPASSIVE in laws
    if cp:
        head += ["C-Passive p90 / max", "C-Passive sat.", "C-Passive best", "targets"]
    lines = [f"<!-- scripts/robustness.sh --preset {meta.get('preset')} --design {design}: "
             f"{meta.get('n_reported')} runs, mean error after 20 s [m] -->",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    by_cond = {}
    for t in targets:
        by_cond.setdefault(t["condition"], []).append(t)
    for c in conditions:
        st = stats[c.name]
        cells = [c.name, str(st[laws[0]]["n"])] + [_f(st[law]["median"], 0).strip() for law in laws]
        if cp:
            s_cp = st[CPASSIVE]
            w = win.get(c.name) or {}
            marks = "; ".join(f"{'✓' if t['pass'] else '✗'} {t['target']}" for t in by_cond.get(c.name, []))
            cells += [f"{_f(s_cp['p90'], 0).strip()} / {_f(s_cp['max'], 0).strip()}",
                      _f(s_cp["sat_median"], 0, 2).strip(),
                      f"{w.get('wins', '–')}/{w.get('draws', '–')}", marks or "–"]
        lines.append("| " + " | ".join(cells) + " |")
    met = sum(1 for t in targets if t["pass"])
    lines.append("")
    lines.append(f"{met} of {len(targets)} targets met.")
    return "\n".join(lines) + "\n"


def _mission_cell(v) -> str:
    """A mission field in a CSV cell: k=v parameters joined by ',', points as 'x y z;x y z;...'."""
    if v is None:
        return ""
    if isinstance(v, (tuple, list)):
        return ";".join(" ".join(f"{c:g}" for c in e) if isinstance(e, (tuple, list)) else str(e) for e in v) \
            if v and isinstance(v[0], (tuple, list)) else ",".join(str(e) for e in v)
    return str(v)


def rerun_command(m: dict, meta: dict, out_dir: str) -> str:
    """headless.sh's command line of one mission draw for one law (LAW); a waypoint draw's points are
    written to ``out_dir``/missions/FAMILY-seedN.csv (x,y,z) for it."""
    spec = m["trajectory"]
    if m.get("waypoints"):
        path = os.path.join(out_dir, "missions", f"{m['family']}-seed{m['seed']}.csv")
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "w") as fh:
            fh.write("x,y,z\n" + "".join(",".join(f"{c!r}" for c in p) + "\n" for p in m["waypoints"]))
        spec += f":{path}"
    cmd = ["scripts/headless.sh", "--mode", "sampled", "--law", "LAW",
           "--design", str((meta.get("design") or {}).get("preset", "robust")),
           "--odom-noise", "tank", "--seed", str(m["seed"]), "--duration", f"{meta.get('duration_s', 100.0):g}",
           "--trajectory", spec] + [a for p in m["trajectory_params"] for a in ("--trajectory-param", p)]
    if m.get("sensing", "ideal") != "ideal":
        cmd += ["--sensing", str(m["sensing"])]
    if m.get("current"):
        cmd += ["--current", m["current"]]
    if m.get("current_walk"):
        cmd += ["--current-walk", m["current_walk"]]
    return " ".join(cmd)


def write_outputs(out_dir: str, conditions: Sequence[Condition], laws: Sequence[str], rows: Sequence[dict],
                  stats: dict, win: dict, targets: Sequence[dict], meta: dict) -> List[str]:
    from .figures import robustness_boxplots

    os.makedirs(out_dir, exist_ok=True)
    paths = []
    p = os.path.join(out_dir, "robustness.csv")
    with open(p, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["condition", "law", "draws", "median", "p90", "max", "sat_median", "failed",
                    "cpassive_win_fraction", "odom_noise", "motor_lag", "model_motor_lag",
                    "mismatch", "disturbance", "rate_hz"])
        for c in conditions:
            for law in laws:
                s = stats[c.name][law]
                w.writerow([c.name, law, s["n"], s["median"], s["p90"], s["max"], s["sat_median"], s["failed"],
                            (win.get(c.name) or {}).get("fraction"), c.odom_noise, c.motor_lag, c.model_motor_lag,
                            c.mismatch, c.disturbance, c.rate_hz])
    paths.append(p)
    p = os.path.join(out_dir, "draws.csv")
    with open(p, "w", newline="") as fh:
        w = csv.writer(fh)
        keys = ["condition", "seed", "law", "error", "saturation", "failed", "diverged_at_s"]
        mkeys = ["trajectory", "trajectory_params", "waypoints", "current", "current_walk"]
        missions = any(r.get("mission") for r in rows)
        w.writerow(keys + (mkeys if missions else []))
        for r in rows:
            m = r.get("mission") or {}
            w.writerow([r[k] for k in keys] + ([_mission_cell(m.get(k)) for k in mkeys] if missions else []))
    paths.append(p)
    if missions:
        p = os.path.join(out_dir, "missions.json")
        seen = {}
        for r in rows:
            if r.get("mission"):
                seen.setdefault((r["condition"], r["seed"]), dict(r["mission"], condition=r["condition"],
                                                                 rerun=rerun_command(r["mission"], meta, out_dir)))
        with open(p, "w") as fh:
            json.dump(_clean(list(seen.values())), fh, indent=1)
        paths.append(p)
    p = os.path.join(out_dir, "robustness.json")
    with open(p, "w") as fh:
        json.dump(_clean({**meta, "laws": list(laws), "metric": METRIC,
                          "conditions": [dataclasses.asdict(c) for c in conditions],
                          "stats": stats, "win": win, "targets": list(targets)}), fh, indent=1)
    paths.append(p)
    p = os.path.join(out_dir, "robustness.md")
    with open(p, "w") as fh:
        fh.write(markdown_table(conditions, laws, stats, win, targets, meta))
    paths.append(p)
    groups = [(c.name, c.describe(), {law: [r["error"] for r in rows if r["condition"] == c.name and r["law"] == law]
                                      for law in laws}) for c in conditions]
    paths.append(robustness_boxplots(groups, laws, os.path.join(out_dir, "robustness.png")))
    return paths


# ---- command line ----------------------------------------------------------------------------

EPILOG = """\
examples:
  scripts/robustness.sh                                  # --preset targets: issue 10's table (~800 runs of 100 s)
  scripts/robustness.sh --preset quick --out /tmp/rq     # 24 short runs
  scripts/robustness.sh --preset targets --workers 2     # on a local Dask cluster
  scripts/robustness.sh --preset targets --report-only   # the tables and plots again from the store
  scripts/robustness.sh --preset targets --design robust --out runs/robustness/robust   # another design
  scripts/robustness.sh --odom-noise good tank --mismatch 0 0.2 --disturbance both --draws 20 \\
      --motor-lag 0.05 --model-motor-lag plant plant*0.5 --guidance velocity --out runs/my-grid

conditions (a custom grid is the product of --odom-noise x --motor-lag x --model-motor-lag x
--mismatch x --disturbance x --rate; each condition with noise or mismatch runs --draws seeds, the
others one):
  --model-motor-lag takes seconds, 'plant' (the controller knows the plant's lag) or 'plant*K'
  (K times the plant's lag, e.g. plant*0.5: 50 % off).

presets:
  targets  none, good, tank, harsh (10 seeds each), motor lag 50 ms known and 20 ms unknown, mismatch
           F = 0.2 (50 draws), each without and with disturbance; everything at once (tank noise, 50 ms
           lag that the controller takes for 25 ms, F = 0.2, disturbance; 50 draws) at 100 and 50 Hz
  quick    none, tank (2 seeds, without/with disturbance), 50 ms lag known, mismatch 0.2 with
           disturbance (2 draws); 25 s runs
  sensing  issue 19's targets, the vehicle's own senses (docs/sensing.md): mocap and vision (10 seeds,
           without/with disturbance), vision without random outages and with one 5 s outage at 40 s
           (10 seeds), everything at once with vision (50 ms lag taken for 25 ms, F = 0.2, disturbance;
           50 draws) at 100 and 50 Hz
  missions issue 22's targets (docs/trajectories.md §6): 50 random feasible missions per family
           (circle, helix, lawnmower, waypoints in a 10 x 5 x 2 m box), each in still water, a 0.2 m/s
           current toward a random heading and a Gauss-Markov current about it; tank noise, the robust
           design unless --design is given; --sensing PROFILE... flies them with the vehicle's own senses,
           --rate HZ... at other control rates, --families FAMILY... only some families. The draws (and a headless.sh line to rerun each) are in missions.json and draws.csv

report: per condition and law the median, p90 and max over the draws of the mean position error
after 20 s (m), the median saturation fraction, failed runs, and C-Passive's win fraction (draws in
which it has the lowest error of the laws; same seed = same noise and mismatch draw for every law).
With the targets, sensing and missions presets each of the issue's targets is printed next to the
measured figure, PASS or FAIL. Exit code: 0; 1 if runs failed; 130 after Ctrl-C (the finished runs are kept; rerun the same
command to compute the rest).
"""

# options of headless.sh that set the scenario of every run (argparse dest -> Scenario field)
SHARED_SCENARIO_OPTIONS = {"duration": "duration", "ax": "ax", "ay": "ay", "z_rate": "z_rate", "period": "period",
                           "substep": "max_substep", "injection": "injection", "saturation": "saturation",
                           "delay": "delay_ticks", "predict": "predict", "bias_walk": "bias_walk",
                           "plant_vehicle": "plant_vehicle_file", "vehicle": "vehicle_file", "trajectory": "trajectory",
                           "trajectory_param": "trajectory_params", "current": "current",
                           "current_walk": "current_walk", "current_max": "current_max",
                           "thrusters": "thrusters", "allocation": "allocation"}
DESIGN_SWITCHES = ("preset", "published", "no_governor")   # preset: headless.sh's --design
# headless.sh's single overrides of a sensing profile, applied to every condition with one (Condition.vision)
VISION_DESTS = ("vision_rate", "vision_delay", "vision_sigma", "vision_outage")
VISION_FLAGS = tuple("--" + d.replace("_", "-") for d in VISION_DESTS)
# this command line's own options (grid axes): a headless option of the same name is not taken over
GRID_DESTS = ("law", "disturbance", "rate", "odom_noise", "motor_lag", "model_motor_lag", "mismatch", "seed", "sensing")


def _shared_actions():
    """headless.sh's argparse actions for the design (``DESIGN_SWITCHES`` and every option whose dest
    names a SampledDesign field) and for ``SHARED_SCENARIO_OPTIONS``: (design actions, scenario actions)."""
    hp = headless_cli.build_parser()
    design, scen = [], []
    for a in hp._actions:
        if a.dest in GRID_DESTS:
            continue
        if a.dest in DESIGN_SWITCHES or (a.dest in _DESIGN_FIELDS and a.dest != "governor"):
            design.append(a)
        elif a.dest in SHARED_SCENARIO_OPTIONS or a.dest in VISION_DESTS:
            scen.append(a)
    return design, scen


def _add_shared_options(ap: argparse.ArgumentParser) -> None:
    """headless.sh's own argparse actions (same flags, types, choices, defaults and help)."""
    design, scen = _shared_actions()
    gd = ap.add_argument_group("controller design (as in headless.sh)")
    gs = ap.add_argument_group("scenario of every run (as in headless.sh)")
    for a in design:
        gd._add_action(a)
    for a in scen:
        if a.dest == "duration":
            a.default = None
            a.help = "simulated time per run in s (default: the preset's, 100 s; 25 s for quick)"
        gs._add_action(a)


def design_from_args(ns, model_motor_lag: float = 0.0) -> SampledDesign:
    """The SampledDesign of the design options with the controller assuming ``model_motor_lag``:
    headless_cli's ``design_from_args`` (the builder headless.sh and the node use) on these options,
    this command line's grid axes left out and the assumed lag given as headless.sh's --model-motor-lag."""
    opts = {k: v for k, v in vars(ns).items() if k not in GRID_DESTS}
    return headless_cli.design_from_args(argparse.Namespace(**opts, model_motor_lag=repr(float(model_motor_lag))))


def base_from_args(ns) -> dict:
    base = {field: getattr(ns, dest) for dest, field in SHARED_SCENARIO_OPTIONS.items() if hasattr(ns, dest)}
    if isinstance(base.get("bias_walk"), str):
        base["bias_walk"] = headless_cli._bias_walk(base["bias_walk"])
    base.pop("trajectory", None)
    base.pop("trajectory_params", None)
    base.update(headless_cli.trajectory_from_args(ns))     # infinity's parameters go to ax, ay, z_rate, period
    base["design"] = design_from_args(ns)
    return base


def design_factory(ns) -> Callable[[float], SampledDesign]:
    """``model_motor_lag -> SampledDesign`` for the options ``ns`` (cached per lag)."""
    cache: Dict[float, SampledDesign] = {}

    def of(lag: float) -> SampledDesign:
        if lag not in cache:
            cache[lag] = design_from_args(ns, lag)
        return cache[lag]

    return of


def _model_lag(spec: str, plant_lag: str) -> float:
    text = str(spec).strip()
    if text == "plant" or text.startswith("plant*"):
        k = float(text[6:]) if text.startswith("plant*") else 1.0
        return k * motor_lag(plant_lag)[0]
    v = float(text)
    if not (math.isfinite(v) and 0.0 <= v <= 10.0):
        raise ValueError(f"--model-motor-lag '{spec}': seconds in [0, 10], 'plant' or 'plant*K'")
    return v


def custom_conditions(ns) -> List[Condition]:
    dists = {"off": [False], "on": [True], "both": [False, True]}[ns.disturbance or "off"]
    out = []
    for rate, sensing in ((r, sn) for r in (ns.rate or [100.0]) for sn in (ns.sensing or ["ideal"])):
        for noise in ns.odom_noise or ["none"]:
            for lag in ns.motor_lag or ["0"]:
                for ml in ns.model_motor_lag or ["0"]:
                    for f in ns.mismatch or [0.0]:
                        for d in dists:
                            m = _model_lag(ml, lag)
                            name = f"noise-{noise}" if sensing == "ideal" else f"sensing-{load_sensing(sensing).name}"
                            if any(motor_lag(lag)):
                                name += f"_lag{lag}_model{m:g}"
                            if f:
                                name += f"_F{f:g}"
                            name += ("_dist" if d else "") + f"_{rate:g}Hz"
                            out.append(Condition(name, odom_noise=noise, motor_lag=lag, model_motor_lag=m,
                                                 mismatch=f, disturbance=d, rate_hz=rate, draws=ns.draws or 10,
                                                 sensing=sensing,
                                                 estimator_process=getattr(ns, "estimator_process", None) or "nominal"))
    return out


def with_vision_overrides(conditions: Sequence[Condition], args) -> List[Condition]:
    """``--vision-rate/-delay/-sigma/-outage`` on every condition that has a sensing profile (a preset's
    conditions without random outages, ``vision_steady`` and the scripted one, keep none); an error when
    none has one, as headless.sh's for ``--sensing ideal``."""
    vision = tuple(getattr(args, d, None) for d in VISION_DESTS)
    if all(v is None for v in vision):
        return list(conditions)
    if all(c.sensing == "ideal" for c in conditions):
        raise ValueError("the --vision-* overrides need a condition with a sensing profile other than 'ideal' "
                         "(--sensing PROFILE, or --preset sensing)")
    return [dataclasses.replace(c, vision=vision) if c.sensing != "ideal" else c for c in conditions]


def preset_conditions(preset: str, args) -> Tuple[List[Condition], float]:
    """A preset's conditions as the options change them (--draws; for ``missions`` --families, and --sensing and
    --rate: one set of its conditions per profile and rate, named ``…_PROFILE``, ``…_50Hz``; --estimator-process),
    and its run duration."""
    conditions, duration, _ = PRESETS[preset]
    families = getattr(args, "families", None)
    if families:
        if preset != "missions":
            raise ValueError("--families belongs to --preset missions")
        conditions = [c for c in conditions if c.family in families]
    if args.draws is not None:
        conditions = [dataclasses.replace(c, draws=args.draws) for c in conditions]
    if preset == "missions" and args.sensing:
        conditions = [dataclasses.replace(c, sensing=sn, name=c.name + ("" if sn == "ideal" else
                                                                         f"_{load_sensing(sn).name}"))
                      for sn in args.sensing for c in conditions]
    if preset == "missions" and getattr(args, "rate", None):      # the same draws at other control rates
        conditions = [dataclasses.replace(c, rate_hz=float(hz), name=c.name + ("" if hz == 100.0 else f"_{hz:g}Hz"))
                      for hz in args.rate for c in conditions]
    if getattr(args, "estimator_process", "nominal") not in (None, "nominal"):
        # a process noise asked for on the command line replaces the preset's, where there is an estimator
        conditions = [dataclasses.replace(c, estimator_process=args.estimator_process) if c.sensing != "ideal"
                      else c for c in conditions]
    return list(conditions), duration


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="robustness.sh", formatter_class=argparse.RawDescriptionHelpFormatter, epilog=EPILOG,
        description="Monte Carlo robustness campaign (issue 10): seeds x odometry noise x motor lag x the "
                    "controller's assumed motor lag x mismatch x disturbance x law, each draw an independent job "
                    "on the campaign runner (local pool, Dask); per law and condition the median, p90 and max "
                    "of the mean error after 20 s, C-Passive's win fraction, CSV/JSON and box plots.")
    ap.add_argument("--preset", dest="campaign", choices=sorted(PRESETS), default=None,
                    help="named conditions (default: targets, unless a grid option below is given)")
    g = ap.add_argument_group("custom grid (instead of a preset)")
    g.add_argument("--odom-noise", nargs="+", metavar="PROFILE",
                   help="noise profiles: none, good, tank, harsh or 'sp,sa_deg,sv,sr_deg' (default: none)")
    g.add_argument("--motor-lag", nargs="+", metavar="S", help="plant motor lags, s or 'UP,DOWN' (default: 0)")
    g.add_argument("--model-motor-lag", nargs="+", metavar="S",
                   help="the motor lag the controller assumes: s, 'plant' or 'plant*K' (default: 0)")
    g.add_argument("--mismatch", nargs="+", type=headless_cli.number("--mismatch"), metavar="F",
                   help="mismatch fractions (default: 0)")
    g.add_argument("--disturbance", choices=["off", "on", "both"], default=None, help="(default: off)")
    g.add_argument("--rate", nargs="+", type=headless_cli.positive_float("--rate"), metavar="HZ",
                   help="control rates (default: 100)")
    g.add_argument("--sensing", nargs="+", metavar="PROFILE",
                   help="what the vehicle measures: ideal, mocap, vision, apriltag or a profile YAML (default: ideal; "
                        "docs/sensing.md)")
    ap.add_argument("--families", nargs="+", choices=FAMILIES, metavar="FAMILY", default=None,
                    help="--preset missions: only these families (" + ", ".join(FAMILIES) + "; default: all)")
    ap.add_argument("--draws", type=int, metavar="N", default=None,
                    help="seeds per random condition (default: the preset's; 10 for a custom grid)")
    ap.add_argument("--seed0", type=int, default=0, metavar="S", help="first seed (draws use S, S+1, ...; default 0)")
    ap.add_argument("--law", default=",".join(LAWS), help="comma-separated laws (default: pd,passive,concave_passive)")
    ap.add_argument("--out", metavar="DIR", default=None,
                    help="campaign directory: store, CSV, JSON, box plots (default: runs/robustness/PRESET)")
    _add_shared_options(ap)
    add_engine_options(ap)
    return ap


def main(argv=None) -> int:
    ap = build_parser()
    args = ap.parse_args(argv)
    grid_keys = ["odom_noise", "motor_lag", "model_motor_lag", "mismatch", "disturbance", "rate", "sensing"]
    if args.campaign == "missions":
        grid_keys.remove("sensing")      # the missions flown with the vehicle's own senses
        grid_keys.remove("rate")         # ... and at other control rates
        if not any(a == "--design" or a.startswith("--design=") for a in (sys.argv[1:] if argv is None else argv)):
            args.preset = "robust"        # the targets are the robust design's
    grid_given = any(getattr(args, k) is not None for k in grid_keys)
    if args.campaign and grid_given:
        print("robustness.sh: error: give --preset or grid options (--odom-noise, --motor-lag, ...), not both",
              file=sys.stderr)
        return 2
    laws = [l.strip() for l in args.law.split(",") if l.strip()]
    try:
        for law in laws:
            check_law(law)
        if args.draws is not None and args.draws < 1:
            raise ValueError("--draws must be at least 1")
        if grid_given:
            conditions = custom_conditions(args)
            duration, preset = 100.0, "custom"
        else:
            preset = args.campaign or "targets"
            conditions, duration = preset_conditions(preset, args)
        conditions = with_vision_overrides(conditions, args)
        if args.duration is not None:
            duration = args.duration
        args.out = args.out or os.path.join("runs", "robustness", preset)
        bad = check_engine_options(args, "robustness.sh")
        if bad:
            raise ValueError(bad)
        base = base_from_args(args)
        base["duration"] = duration
        job_list = jobs(conditions, laws, base, args.seed0, design_of=design_factory(args))
        for j in job_list:
            j.scenario.validate()
            _ = j.scenario.n_steps
    except (ValueError, OSError) as exc:   # ScenarioError is a ValueError
        print(f"robustness.sh: error: {exc}", file=sys.stderr)
        return 2
    if duration <= 20.0:
        print("robustness.sh: warning: runs of 20 s or less have no error after 20 s", file=sys.stderr)
    print(f"[robustness] {preset}: {len(conditions)} conditions, {len(job_list)} runs of {duration:g} s "
          f"({len(laws)} laws)",
          file=sys.stderr, flush=True)
    camp, rc = run_or_report(args, [j.scenario for j in job_list], "[robustness]",
                             progress=stderr_progress("[robustness]"))
    failed = [i in camp.errors for i in range(len(job_list))]
    rows = draw_rows(job_list, camp.results, failed)
    if not rows:
        print("robustness.sh: error: no finished runs to report", file=sys.stderr)
        return rc or 1
    names = [c.name for c in conditions]
    stats, win = statistics(rows, names, laws)
    preset_targets = {"sensing": SENSING_TARGETS, "missions": mission_targets(conditions)}.get(preset, TARGETS)
    targets = [t for t in (evaluate_target(tg, stats, win) for tg in preset_targets if tg.condition in names) if t]
    note = f"preset {preset}, {duration:g} s runs"
    if preset == "missions" and (duration != 100.0 or any(c.draws != 50 for c in conditions)):
        note += "; targets are issue 22's, for 100 s runs and 50 missions per family and water"
    elif preset not in ("targets", "sensing", "missions") and targets:
        note += "; targets are issue 10's, for 100 s and the targets' draws"
    text = report_text(conditions, laws, stats, win, targets, note)
    print(text, flush=True)
    missing = camp.summary["missing"]
    meta = {"preset": preset, "duration_s": duration, "seed0": args.seed0, "n_runs": len(job_list),
            "n_reported": len(rows), "n_missing": missing,
            "design": dataclasses.asdict(base["design"]),
            "campaign": {k: v for k, v in camp.summary.items() if k != "elapsed_s"}}
    for p in write_outputs(args.out, conditions, laws, rows, stats, win, targets, meta):
        print(f"[robustness] wrote {p}", file=sys.stderr)
    if missing:
        print(f"[robustness] {missing} runs are not in the store yet: the report covers the others",
              file=sys.stderr)
    return rc


if __name__ == "__main__":
    sys.exit(main())
