"""Measurement: the three laws on each mission family, without and with a 0.2 m/s current (docs/trajectories.md §5).

Headless, sampled at 100 Hz, robust design, ``tank`` odometry noise, no disturbance, a few seeds; the
metric is the mean error after the first 20 s. Per family and water: the median over seeds of each law,
C-Passive's wins, and the lawnmower's peak error around its turns. Also circles at 1.0 m/s of several
radii, to check the steady-turn envelope a_max(V) of docs/trajectories.md §4 in closed loop.
Run: scripts/bench.sh missions   (HIPPO_BENCH_DURATION 60 s, HIPPO_BENCH_SEEDS 3)
"""
import json
import os
import sys
import tempfile

import numpy as np

from hippo_core.design import make_design
from hippo_core.laws import LAW_LABELS
from hippo_experiments.headless import Scenario, run_many

DURATION = float(os.environ.get("HIPPO_BENCH_DURATION", "60"))
SEEDS = range(int(os.environ.get("HIPPO_BENCH_SEEDS", "3")))
LAWS = ("pd", "passive", "concave_passive")
ROBUST = make_design("robust")


def families(tmp):
    wp = os.path.join(tmp, "box.csv")
    with open(wp, "w") as fh:
        fh.write("x,y,z\n0,0,0\n6,1,0.3\n7,5,0.6\n1,4,0.3\n0,0,0\n")
    return {"circle r3 v0.8": ("circle", ("radius=3", "speed=0.8")),
            "helix r2 v0.6 0.05 m/s down": ("helix", ("radius=2", "speed=0.6", "pitch=1.0472")),
            "lawnmower 8 m legs r1.5 v0.7": ("lawnmower", ("legs=4", "leg=8", "spacing=3", "turn_radius=1.5",
                                                           "speed=0.7")),
            "waypoints box v0.6 a0.3": (f"waypoints:{wp}", ("speed=0.6", "accel=0.3"))}


WATERS = {"still": ("", ""), **{f"0.2 m/s to {h} deg": (f"0.2,{h}", "") for h in range(0, 360, 45)},
          "Gauss-Markov about 0.2 m/s to 45 deg": ("0.2,45", "0.1,0.05")}


def turn_peaks(res):
    """The lawnmower's error peak at each turn (the max of the error in the turn's ± 3 s)."""
    tr = res.scenario.reference
    d = tr.description
    starts = [d[4 + i * 8] for i in range(int(d[1])) if int(d[5 + i * 8]) == 1]
    peaks = []
    for t0 in starts:
        if t0 < 10.0:
            continue
        w = (res.t >= t0 - 3.0) & (res.t <= t0 + 3.0 + np.pi * 1.5 / 2 / 0.7)
        if w.any():
            peaks.append(float(np.max(res.error[w])))
    return peaks


def main():
    out = {"duration_s": DURATION, "seeds": list(SEEDS), "cells": []}
    with tempfile.TemporaryDirectory() as tmp:
        fam = families(tmp)
        scen = [Scenario(law=law, mode="sampled", duration=DURATION, design=ROBUST, odom_noise="tank", seed=seed,
                         trajectory=spec, trajectory_params=params, current=cur, current_walk=walk, log_rate_hz=1.0)
                for (spec, params) in fam.values() for (cur, walk) in WATERS.values() for law in LAWS for seed in SEEDS]
        res = run_many(scen, keep_results=True)
        i = 0
        for fname in fam:
            for wname in WATERS:
                cell = {"family": fname, "water": wname, "laws": {}}
                per_seed = {}
                for law in LAWS:
                    errs, peaks = [], []
                    for seed in SEEDS:
                        r = res[i]
                        i += 1
                        errs.append(r.metrics["mean_after_20s"])
                        per_seed.setdefault(seed, {})[law] = errs[-1]
                        if fname.startswith("lawnmower"):
                            peaks += turn_peaks(r)
                    cell["laws"][law] = {"median": float(np.median(errs)), "max": float(np.max(errs))}
                    if peaks:
                        cell["laws"][law]["turn_peak_p90"] = float(np.percentile(peaks, 90))
                cell["cpassive_wins"] = sum(min(v, key=v.get) == "concave_passive" for v in per_seed.values())
                out["cells"].append(cell)
        env = [Scenario(law="concave_passive", mode="sampled", duration=DURATION, design=ROBUST, odom_noise="tank",
                        trajectory="circle", trajectory_params=(f"radius={R}", "speed=1.0"), log_rate_hz=1.0)
               for R in (2.5, 3.0, 3.5, 4.0, 5.0)]
        out["envelope_circles_v1"] = [
            {"radius": float(s.trajectory_params[0].split("=")[1]),
             "lateral_fraction": round(s.reference.feasibility().lateral_fraction, 3),
             "mean_after_20s": r.metrics["mean_after_20s"], "saturation_fraction": r.metrics["saturation_fraction"]}
            for s, r in zip(env, run_many(env, keep_results=True))]
    print(json.dumps(out))
    lines = ["| family | water | " + " | ".join(LAW_LABELS[law] for law in LAWS) + " | C-Passive best |", "|---" * 6 + "|"]
    for c in out["cells"]:
        lines.append(f"| {c['family']} | {c['water']} | "
                     + " | ".join(f"{c['laws'][law]['median']:.4f}" for law in LAWS)
                     + f" | {c['cpassive_wins']}/{len(SEEDS)} |")
    print("\n".join(lines), file=sys.stderr)


if __name__ == "__main__":
    main()
