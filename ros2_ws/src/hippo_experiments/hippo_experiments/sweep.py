"""Sweeps over references, disturbance, control rates and laws (paper Remark 1), headless.

Every (a_x, a_y, disturbance, rate, law) is an independent job: ``run_sweep`` hands the jobs to any
executor with a ``map`` (default: a process pool over every core, after compiling once), so a
larger executor (a cluster's) plugs in without touching the science. A cell (a_x, a_y,
disturbance, rate) is won by the law with the smallest mean error after 20 s. The CLI runs the jobs
through ``campaign.run_campaign`` (the local pool, a local Dask cluster or a tcp:// scheduler, with
a resumable store).
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from typing import Iterable, List

import numpy as np

from hippo_core.gains import check_law
from hippo_core.laws import LAW_LABELS
from hippo_core.reference import InfinityReference

from .campaign import add_engine_options, check_engine_options, run_or_report
from .headless import Scenario, ScenarioError, run, warm_up
from .headless_cli import (add_design_options, add_sensing_options, add_trajectory_options, design_from_args,
                           sensing_from_args, trajectory_from_args)
from hippo_core.metrics import METRIC_KEYS

DEFAULT_LAWS = ("pd", "passive", "concave_passive")


def _job(s: Scenario) -> dict:
    r = run(s)
    out = r.summary()
    out["peak_ref_speed"] = (InfinityReference(s.ax, s.ay, s.z_rate, s.period).peak_speed() if s.trajectory == "infinity"
                             else s.reference.feasibility(combined=False).peak_speed)
    return out


def grid(ax: Iterable[float], ay: Iterable[float], disturbances: Iterable[bool], rates: Iterable[float],
         laws: Iterable[str], **common) -> List[Scenario]:
    return [Scenario(law=law, disturbance=d, mode="sampled", rate_hz=float(rate), ax=float(a), ay=float(b), **common)
            for d in disturbances for rate in rates for a in ax for b in ay for law in laws]


def run_sweep(scenarios: List[Scenario], executor=None, progress=None) -> List[dict]:
    """Results in the order of ``scenarios``; ``executor`` needs ``map(fn, iterable)``."""
    for s in scenarios:
        s.validate()
    own = executor is None
    if own:
        import multiprocessing as mp

        warm_up()
        executor = ProcessPoolExecutor(max_workers=os.cpu_count() or 1, mp_context=mp.get_context("fork"))
    try:
        out = []
        for i, res in enumerate(executor.map(_job, scenarios, chunksize=max(1, len(scenarios) // 64))):
            out.append(res)
            if progress:
                progress(i + 1, len(scenarios))
        return out
    finally:
        if own:
            executor.shutdown()


def cells(results: List[dict]) -> List[dict]:
    """One record per (a_x, a_y, disturbance, rate): each law's mean error after 20 s and the winner."""
    table = {}
    for r in results:
        key = (r["ax"], r["ay"], r["disturbance"], r["rate_hz"])
        c = table.setdefault(key, {"ax": r["ax"], "ay": r["ay"], "disturbance": r["disturbance"], "rate_hz": r["rate_hz"],
                                   "peak_ref_speed": r["peak_ref_speed"], "errors": {}})
        e = r["mean_after_20s"]
        c["errors"][r["law"]] = e if e is not None and math.isfinite(e) else math.inf
    for c in table.values():
        c["winner"] = min(c["errors"], key=c["errors"].get)
    return list(table.values())


def heatmaps(cell_list: List[dict], out_dir: str, laws) -> List[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap

    from .figures import COLORS

    paths = []
    axs = sorted({c["ax"] for c in cell_list})
    ays = sorted({c["ay"] for c in cell_list})
    for d in sorted({c["disturbance"] for c in cell_list}):
        for rate in sorted({c["rate_hz"] for c in cell_list}):
            sub = {(c["ax"], c["ay"]): c for c in cell_list if c["disturbance"] == d and c["rate_hz"] == rate}
            fig, axes = plt.subplots(1, 1 + len(laws), figsize=(4.2 * (1 + len(laws)), 3.8))
            win = np.full((len(ays), len(axs)), np.nan)
            for i, b in enumerate(ays):
                for j, a in enumerate(axs):
                    if (a, b) in sub:
                        win[i, j] = list(laws).index(sub[(a, b)]["winner"])
            cmap = ListedColormap([COLORS.get(l, "grey") for l in laws])
            axes[0].imshow(win, origin="lower", cmap=cmap, vmin=-0.5, vmax=len(laws) - 0.5, aspect="auto")
            for i, b in enumerate(ays):
                for j, a in enumerate(axs):
                    c = sub.get((a, b))
                    if c:
                        axes[0].text(j, i, f"{LAW_LABELS[c['winner']]}\n{c['peak_ref_speed']:.2f} m/s", ha="center",
                                     va="center", fontsize=7)
            axes[0].set_title(f"winner (dist {d}, {rate:g} Hz)", fontsize=9)
            for k, law in enumerate(laws):
                ax = axes[k + 1]
                m = np.full((len(ays), len(axs)), np.nan)
                for i, b in enumerate(ays):
                    for j, a in enumerate(axs):
                        c = sub.get((a, b))
                        if c and law in c["errors"]:
                            m[i, j] = c["errors"][law]
                im = ax.imshow(np.log10(np.clip(m, 1e-3, 1e2)), origin="lower", cmap="viridis", vmin=-2, vmax=1,
                               aspect="auto")
                for i in range(len(ays)):
                    for j in range(len(axs)):
                        if np.isfinite(m[i, j]):
                            ax.text(j, i, f"{m[i, j]:.3f}", ha="center", va="center", fontsize=7, color="w")
                ax.set_title(f"{LAW_LABELS[law]}: mean error after 20 s [m]", fontsize=9)
                fig.colorbar(im, ax=ax, label="log10 m", fraction=0.046)
            for ax in axes:
                ax.set_xticks(range(len(axs)), [f"{a:g}" for a in axs])
                ax.set_yticks(range(len(ays)), [f"{b:g}" for b in ays])
                ax.set_xlabel("a_x [m]")
            axes[0].set_ylabel("a_y [m]")
            fig.tight_layout()
            path = os.path.join(out_dir, f"sweep_dist-{d}_{rate:g}Hz.png")
            fig.savefig(path, dpi=110)
            plt.close(fig)
            paths.append(path)
    return paths


def _floats(text: str) -> List[float]:
    try:
        vals = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got '{text}'") from None
    if not vals or not all(math.isfinite(v) for v in vals):
        raise argparse.ArgumentTypeError(f"expected finite numbers, got '{text}'")
    return vals


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="sweep.sh", description=(
        "Headless sweep over infinity references (a_x, a_y), disturbance, control rates and laws, on every "
        "core: a table of the winning law per cell, heat maps, CSV and JSON (the paper's Remark 1)."))
    ap.add_argument("--ax", type=_floats, default=[2.0, 3.0, 4.0, 5.0], help="a_x values, m (default 2,3,4,5)")
    ap.add_argument("--ay", type=_floats, default=[4.0, 6.0, 8.0, 10.0], help="a_y values, m (default 4,6,8,10)")
    ap.add_argument("--disturbance", choices=["off", "on", "both"], default="both")
    ap.add_argument("--rate", type=_floats, default=[100.0], help="control rates, Hz (default 100)")
    ap.add_argument("--law", default=",".join(DEFAULT_LAWS), help="comma-separated laws (default pd,passive,concave_passive)")
    ap.add_argument("--duration", type=float, default=100.0, help="s per run (default 100)")
    add_design_options(ap)                       # headless.sh's: --design, --published, --estimator-noise, ...
    add_trajectory_options(ap)                   # another mission: the a_x, a_y axes are the infinity curve's
    ap.add_argument("--odom-noise", default="none", metavar="PROFILE",
                    help="odometry noise of every run: none, good, tank, harsh or 'sp,sa_deg,sv,sr_deg' (default: none)")
    ap.add_argument("--motor-lag", default="0", metavar="S", help="the motors' lag in s, or 'UP,DOWN' (default: 0)")
    ap.add_argument("--mismatch", type=float, default=0.0, metavar="F", help="model mismatch fraction (default: 0)")
    ap.add_argument("--seed", type=int, default=0, metavar="N", help="seed of noise and mismatch (default: 0)")
    ap.add_argument("--vehicle", metavar="FILE|NAME", default=None,
                    help="the controller's model and the plant: a vehicle YAML or hippocampus (default), hippo3")
    ap.add_argument("--plant-vehicle", metavar="FILE|NAME", default=None,
                    help="the plant's own vehicle (default: --vehicle)")
    add_sensing_options(ap)
    ap.add_argument("--out", metavar="DIR", default=None, help="write sweep.csv, sweep.jsonl and heat maps here")
    ap.add_argument("--json", action="store_true", help="one JSON object per run on stdout (the table on stderr)")
    add_engine_options(ap)
    args = ap.parse_args(argv)
    laws = [l.strip() for l in args.law.split(",") if l.strip()]
    try:
        for law in laws:
            check_law(law)
    except ValueError as exc:
        print(f"sweep.sh: error: {exc}", file=sys.stderr)
        return 2
    if any(r <= 0 for r in args.rate) or not args.duration > 0:
        print("sweep.sh: error: rates and duration must be positive", file=sys.stderr)
        return 2
    bad = check_engine_options(args, "sweep.sh")
    if bad:
        print(f"sweep.sh: error: {bad}", file=sys.stderr)
        return 2
    dists = {"off": [False], "on": [True], "both": [False, True]}[args.disturbance]
    try:
        design = design_from_args(args)          # the builder headless.sh and the controller node use
        sensing = sensing_from_args(args)        # the vehicle's own senses (docs/sensing.md)
        mission = trajectory_from_args(args)
    except ValueError as exc:
        print(f"sweep.sh: error: {exc}", file=sys.stderr)
        return 2
    if "trajectory" in mission:                  # another mission: one cell of the a_x, a_y axes
        args.ax, args.ay = args.ax[:1], args.ay[:1]
    for k in ("ax", "ay"):                       # --trajectory-param ax=... of the infinity curve: that one value
        if k in mission:
            setattr(args, k, [mission.pop(k)])
    scen = grid(args.ax, args.ay, dists, args.rate, laws, duration=args.duration, **mission,
                design=design, log_rate_hz=1.0,
                odom_noise=args.odom_noise, motor_lag=args.motor_lag, mismatch=args.mismatch, seed=args.seed,
                vehicle_file=args.vehicle, plant_vehicle_file=args.plant_vehicle, sensing=sensing, estimator_process=args.estimator_process)
    try:
        for sc in scen:
            sc.validate()
    except ScenarioError as exc:
        print(f"sweep.sh: error: {exc}", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    last = [0.0]

    def progress(p):
        now = time.perf_counter()
        if now - last[0] > 2.0 or p["done"] == p["total"]:
            last[0] = now
            extra = f", {p['failed']} failed" if p["failed"] else ""
            extra += f", {p['skipped']} from the store" if p["skipped"] else ""
            extra += f", ETA {p['eta']:.0f} s" if p["eta"] is not None and p["done"] < p["total"] else ""
            print(f"[sweep] {p['done']}/{p['total']} runs ({now - t0:.1f} s{extra})", file=sys.stderr, flush=True)

    camp, rc = run_or_report(args, scen, "[sweep]", progress=progress)
    results = [r for r in camp.results if r is not None]
    if not results:
        print("sweep.sh: error: no finished runs to report", file=sys.stderr)
        return rc or 1
    cl = cells(results)
    head = f"{'dist':<4} {'rate':>6} {'a_x':>5} {'a_y':>5} {'v_peak':>7} " + "".join(f"{LAW_LABELS[l]:>11}" for l in laws) + "  winner"
    lines = [head, "-" * len(head)]
    for c in cl:
        lines.append(f"{c['disturbance']:<4} {c['rate_hz']:>6g} {c['ax']:>5g} {c['ay']:>5g} {c['peak_ref_speed']:>7.3f} "
                     + "".join(f"{c['errors'][l]:>11.4f}" if l in c["errors"] else f"{'-':>11}" for l in laws)
                     + f"  {LAW_LABELS[c['winner']]}" + ("" if all(l in c["errors"] for l in laws) else " (of the finished)"))
    table = "\n".join(lines)
    print(table, file=sys.stderr if args.json else sys.stdout)
    if args.json:
        for r in results:
            print(json.dumps(r))
    if args.out:
        os.makedirs(args.out, exist_ok=True)
        with open(os.path.join(args.out, "sweep.csv"), "w", newline="") as fh:
            w = csv.writer(fh)
            keys = ["law", "disturbance", "rate_hz", "ax", "ay", "peak_ref_speed"] + list(METRIC_KEYS)
            w.writerow(keys)
            for r in results:
                w.writerow([r[k] for k in keys])
        with open(os.path.join(args.out, "sweep.jsonl"), "w") as fh:
            for r in results:
                fh.write(json.dumps(r) + "\n")
        with open(os.path.join(args.out, "cells.json"), "w") as fh:
            json.dump(cl, fh, indent=1, default=lambda v: None)
        for p in heatmaps(cl, args.out, laws):
            print(f"[sweep] wrote {p}", file=sys.stderr)
    print(f"[sweep] {len(results)} runs in {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    return rc


if __name__ == "__main__":
    sys.exit(main())
