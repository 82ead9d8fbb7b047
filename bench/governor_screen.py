"""Measurement: does C-Passive's saturation governor decide its lead in "everything at once" with vision
(issue 19; docs/sensing.md §4, *Everything at once: the governor, screened*)?

The condition of the sensing preset (`vision_all_dist`: vision, motors τ = 50 ms taken for 25 ms, mismatch
F = 0.2, the disturbance, estimator process `robust`; robust design; 100 Hz, 100 s, mean error after 20 s),
the campaign's own jobs (``hippo_experiments.robustness.jobs``), seeds SEED0..SEED0+N−1. Passive once, then
C-Passive with the design as it is and with each variant of its governor (only C-Passive has one, so
Passive's figures hold for every row). Prints per row: C-Passive's median and p90, in how many seeds it is
below Passive, and the median ratio C-Passive / Passive.
Run: python bench/governor_screen.py [SEED0 [N]]   (default 0 50; about 25 s per row on two idle cores)
"""
import dataclasses
import sys
import time

import numpy as np

from hippo_core.design import make_design
from hippo_experiments.headless import run_many
from hippo_experiments.robustness import SENSING_ALL_AT_ONCE, Condition, jobs

VARIANTS = {
    "as designed (τ_down 0.1 s, τ_up 1 s, Q3 pitch and yaw)": {},
    "no governor": dict(governor=False),
    "τ_up 3 s": dict(governor_tau_up=3.0),
    "τ_up 10 s": dict(governor_tau_up=10.0),
    "τ_up 30 s": dict(governor_tau_up=30.0),
    "τ_up 100 s": dict(governor_tau_up=100.0),
    "τ_down 0.05 s": dict(governor_tau_down=0.05),
    "τ_up 10 s, τ_down 0.2 s": dict(governor_tau_up=10.0, governor_tau_down=0.2),
    "+ Q3 roll": dict(governed_gains=("Q3.pitch", "Q3.yaw", "Q3.roll")),
    "+ Q2": dict(governed_gains=("Q3.pitch", "Q3.yaw", "Q2")),
    "+ Q4 pitch, yaw": dict(governed_gains=("Q3.pitch", "Q3.yaw", "Q4.pitch", "Q4.yaw")),
    "+ Q1": dict(governed_gains=("Q3.pitch", "Q3.yaw", "Q1")),
}


def errors(law, seed0, draws, **design):
    cond = Condition("vision_all_dist", **dict(SENSING_ALL_AT_ONCE, draws=draws))
    d = dataclasses.replace(make_design("robust"), **design)
    return np.array([r["mean_after_20s"] for r in run_many(
        [j.scenario for j in jobs([cond], laws=(law,), base=dict(duration=100.0, design=d), seed0=seed0)])])


def main():
    seed0 = int(sys.argv[1]) if len(sys.argv) > 1 else 0
    draws = int(sys.argv[2]) if len(sys.argv) > 2 else 50
    t = time.monotonic()
    p = errors("passive", seed0, draws)
    print(f"seeds {seed0}..{seed0 + draws - 1}; Passive median {np.median(p):.4f} m ({time.monotonic() - t:.0f} s)")
    print("| C-Passive's governor | median [m] | p90 [m] | best | median CP / P |")
    print("|---|---|---|---|---|")
    for name, over in VARIANTS.items():
        c = errors("concave_passive", seed0, draws, **over)
        print(f"| {name} | {np.median(c):.4f} | {np.percentile(c, 90):.4f} | {int(np.sum(c < p))}/{draws} | "
              f"{np.median(c / p):.3f} |", flush=True)


if __name__ == "__main__":
    main()
