"""A documented random search of the HippoCampus cascade's gains on the paper's reference (issue 18,
docs/hippocampus.md §10): ``python -m hippo_experiments.tune [--trials N] [--seed S]``.

Stage 1: ``--trials`` log-uniform draws of position_gain, velocity_gain, K_p and K_d (per axis) and a
uniform feed_forward in [0, 1]; stage 2: ``--refine`` draws around the best so far (each gain × e^(0.3 n),
n standard normal; feed_forward + 0.1 n, within [0, 1]). Each trial is scored by the mean error after
20 s of the paper scenario (100 Hz, 100 s, robust design, tank noise, noise seed 0); with ``--objective
robust`` by the mean of that and of two more runs, with the disturbance and with mismatch F = 0.2
(draw 0). ``--vehicle hippo3`` searches on another vehicle (plant and model; docs/hippocampus.md §11). The best gain set is then checked on seeds 1..9 of the same conditions and printed (the
entries of ``gains.yaml``'s ``hippocampus_tuned``).
"""
from __future__ import annotations

import argparse
import json

import numpy as np

from hippo_core.design import make_design
from hippo_core.gains import default_gain_table
from hippo_experiments.headless import Scenario, run

BOUNDS = {"position_gain": (0.3, 30.0), "velocity_gain": (0.3, 30.0), "K_p": (1.0, 100.0), "K_d": (0.1, 10.0)}


def draw(rng) -> dict:
    g = {k: float(np.exp(rng.uniform(np.log(lo), np.log(hi)))) for k, (lo, hi) in BOUNDS.items()
         if k in ("position_gain", "velocity_gain")}
    g["feed_forward"] = float(rng.uniform(0.0, 1.0))
    for k in ("K_p", "K_d"):
        lo, hi = BOUNDS[k]
        g[k] = [float(np.exp(rng.uniform(np.log(lo), np.log(hi)))) for _ in range(3)]
    return g


def perturb(g: dict, rng) -> dict:
    out = {k: float(g[k] * np.exp(0.3 * rng.standard_normal())) for k in ("position_gain", "velocity_gain")}
    out["feed_forward"] = float(np.clip(g["feed_forward"] + 0.1 * rng.standard_normal(), 0.0, 1.0))
    for k in ("K_p", "K_d"):
        out[k] = [float(v * np.exp(0.3 * rng.standard_normal())) for v in g[k]]
    return out


def table(g: dict) -> np.ndarray:
    G = default_gain_table("hippocampus").copy()
    vals = [g["position_gain"], g["velocity_gain"], g["feed_forward"], *g["K_p"], *g["K_d"]]
    G[:, 0] = G[:, 1] = vals
    return G


CONDITIONS = {"nominal": ({},), "robust": ({}, {"disturbance": True}, {"mismatch": 0.2})}


def trial(g: dict, seed: int = 0, objective: str = "nominal", vehicle=None) -> float:
    """The mean error after 20 s of one gain set over the objective's conditions (inf when a run diverged)."""
    errs = []
    for extra in CONDITIONS[objective]:
        r = run(Scenario(law="hippocampus", mode="sampled", duration=100.0, design=make_design("robust"),
                         odom_noise="tank", seed=seed, vehicle_file=vehicle, **extra), gains=table(g))
        errs.append(r.metrics["mean_after_20s"] if r.diverged_at is None else float("inf"))
    return float(np.mean(errs))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m hippo_experiments.tune", description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=int, default=200)
    ap.add_argument("--refine", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0, help="seed of the search's draws")
    ap.add_argument("--objective", choices=tuple(CONDITIONS), default="nominal")
    ap.add_argument("--vehicle", default=None, metavar="FILE|NAME", help="the vehicle (default: the paper's)")
    args = ap.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    sets, errs = [], []
    for i in range(args.trials + args.refine):
        g = draw(rng) if i < args.trials else perturb(sets[int(np.argmin(errs))], rng)
        sets.append(g)
        errs.append(trial(g, 0, args.objective, args.vehicle))
        if (i + 1) % 25 == 0:
            print(f"[tune] {i + 1}/{args.trials + args.refine} trials, best {min(errs):.4f} m", flush=True)
    best = int(np.argmin(errs))
    check = np.array([trial(sets[best], seed, args.objective, args.vehicle) for seed in range(1, 10)])
    print(json.dumps({"best_trial": best, "error_seed0_m": errs[best], "check_seeds_1_9_m": check.round(4).tolist(),
                      "gains": sets[best]}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
