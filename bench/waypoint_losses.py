"""Measurement: where C-Passive loses a waypoint mission to Passive (docs/trajectories.md §6, *The waypoint
cells that lose*).

Reads a missions campaign (``scripts/robustness.sh --preset missions --families waypoints --out DIR``:
draws.csv, missions.json), reruns Passive and C-Passive of every cell C-Passive did not win and of as many
won cells (headless, the campaign's settings: robust design, tank noise, 100 Hz, 100 s), and splits C-Passive's
excess error over Passive's, e_CP(t) − e_P(t) after 20 s, by where it arises: within ±NEAR s of a waypoint
passage (a knot of the spline), on the ticks C-Passive saturates, and where the sample asks for more than
half of the motors at once (``trajectories.combined_fractions``, on 10 Hz samples).
Run: python bench/waypoint_losses.py DIR [NEAR_S]   (prints one JSON object)
"""
import csv
import json
import os
import sys

import numpy as np

NEAR = 1.5


def _cells(out_dir):
    err = {}
    with open(os.path.join(out_dir, "draws.csv")) as fh:
        for r in csv.DictReader(fh):
            err.setdefault((r["condition"], int(r["seed"])), {})[r["law"]] = float(r["error"])
    with open(os.path.join(out_dir, "missions.json")) as fh:
        missions = {(m["condition"], int(m["seed"])): m for m in json.load(fh)}
    return err, missions


def _knots(d, horizon):
    """The knot times of a spline description over [0, horizon] (the waypoint passages; repeating if closed)."""
    from hippo_core.trajectories import PIECE_WIDTH, TABLE_HEADER

    n, period = int(d[1]), float(d[2])
    k = np.array([d[TABLE_HEADER + i * PIECE_WIDTH] for i in range(n)])
    if period > 0:
        reps = int(horizon // period) + 2
        k = (k[None, :] + period * np.arange(reps)[:, None]).ravel()
    return k[k <= horizon]


def _run(m, law):
    from hippo_core.design import make_design
    from hippo_experiments.headless import Scenario, run

    s = Scenario(law=law, mode="sampled", duration=100.0, design=make_design("robust"), odom_noise="tank",
                 trajectory="waypoints", waypoints=tuple(tuple(p) for p in m["waypoints"]),
                 trajectory_params=tuple(m["trajectory_params"]), seed=int(m["seed"]),
                 current=m.get("current") or "", current_walk=m.get("current_walk") or "", log_rate_hz=10.0)
    return s, run(s)


def main():
    from hippo_core.params import load_vehicle
    from hippo_core.trajectories import combined_fractions

    out_dir = sys.argv[1]
    near = float(sys.argv[2]) if len(sys.argv) > 2 else NEAR
    err, missions = _cells(out_dir)
    lost = sorted(c for c, e in err.items() if min(e, key=e.get) != "concave_passive")
    won = sorted(c for c, e in err.items() if min(e, key=e.get) == "concave_passive")[:len(lost)]
    P = load_vehicle().packed()
    rows = []
    for cell in lost + won:
        m = missions[cell]
        s, rp = _run(m, "passive")
        _, rc = _run(m, "concave_passive")
        keep = rc.t >= 20.0
        t, de = rc.t[keep], (rc.error - rp.error)[keep]
        knots = _knots(s.reference.description, 100.0)
        near_k = np.min(np.abs(t[:, None] - knots[None, :]), axis=1) <= near
        sat = rc.saturated[keep]
        ref = s.reference.sample_many(t)
        speed = np.linalg.norm(ref[:, 3:6], axis=1)
        tt = np.arange(20.0, 100.0 + 1e-9, 0.1)
        rs = s.reference.sample_many(tt)
        comb = np.interp(t, tt, combined_fractions(rs[:, 3:6], rs[:, 6:9], P))
        hard = comb > 0.5
        pos = np.clip(de, 0.0, None)
        total = float(pos.sum()) or 1.0
        rows.append({
            "condition": cell[0], "seed": cell[1], "lost": cell in lost,
            "errors": {k: round(v, 5) for k, v in err[cell].items()},
            "excess_mean_m": round(float(de.mean()), 5),
            "sat_cp": round(float(sat.mean()), 3), "sat_p": round(float(rp.saturated[keep].mean()), 3),
            "near_knot_time_share": round(float(near_k.mean()), 3),
            "near_knot_excess_share": round(float(pos[near_k].sum()) / total, 3),
            "saturated_time_share": round(float(sat.mean()), 3),
            "saturated_excess_share": round(float(pos[sat].sum()) / total, 3),
            "hard_time_share": round(float(hard.mean()), 3),
            "hard_excess_share": round(float(pos[hard].sum()) / total, 3),
            "speed_min": round(float(speed.min()), 3), "speed_max": round(float(speed.max()), 3),
            "combined_fraction": m.get("combined_fraction"), "vertical_fraction": m.get("vertical_fraction"),
            "params": m["trajectory_params"],
        })
    print(json.dumps({"near_s": near, "cells": rows}))


if __name__ == "__main__":
    main()
