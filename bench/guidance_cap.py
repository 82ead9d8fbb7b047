"""Measurement: where C-Passive's nominal floor under the robust design comes from, its guidance cap
Q1 ≤ 10 1/s (docs/hippocampus.md §10, *The floor is the guidance cap*).

C-Passive (robust design, assumed noise tank) with the cap of Q1 in the velocity command at 10 (the design's),
20 and 30 1/s, beside Passive (the design's cap) and ``hippocampus_tuned`` (the same robust design, so the same
estimator), on the paper scenario (headless, 100 Hz, 100 s, mean error after 20 s), seeds 0..N−1, in five
conditions: tank noise; with the paper's disturbance; mismatch F = 0.2; both; a 50 ms motor lag the design
knows. Prints one row per condition and controller: median and max error, median saturated share of ticks.
Run: python bench/guidance_cap.py [SEEDS]   (default 5; about 3 minutes on two idle cores)
"""
import collections
import sys

import numpy as np

from hippo_core.design import make_design
from hippo_experiments.headless import Scenario, run_many

CAPS = (10.0, 20.0, 30.0)
CONDITIONS = {
    "tank": dict(odom_noise="tank"),
    "tank, disturbance": dict(odom_noise="tank", disturbance=True),
    "tank, F = 0.2": dict(odom_noise="tank", mismatch=0.2),
    "tank, F = 0.2, disturbance": dict(odom_noise="tank", mismatch=0.2, disturbance=True),
    "tank, motor lag 50 ms known": dict(odom_noise="tank", motor_lag=0.05),
}


def scenarios(seeds):
    out = []
    for name, kw in CONDITIONS.items():
        lag = {"model_motor_lag": 0.05} if "motor_lag" in kw else {}
        for seed in range(seeds):
            for cap in CAPS:
                out.append(((name, f"C-Passive, Q1 <= {cap:g}"),
                            Scenario(law="concave_passive", mode="sampled", seed=seed,
                                     design=make_design("robust", guidance_gain=cap, **lag), **kw)))
            for law, label in (("passive", "Passive"), ("hippocampus_tuned", "HC-tuned")):
                out.append(((name, label), Scenario(law=law, mode="sampled", seed=seed,
                                                    design=make_design("robust", **lag), **kw)))
    return out


def main():
    seeds = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    sc = scenarios(seeds)
    res = run_many([s for _, s in sc])
    agg = collections.defaultdict(list)
    for (key, _), r in zip(sc, res):
        agg[key].append((r["mean_after_20s"], r["saturation_fraction"]))
    print(f"| condition ({seeds} seeds) | controller | median [m] | max [m] | saturated |")
    print("|---|---|---|---|---|")
    for (cond, ctl), v in agg.items():
        e = np.array([x[0] for x in v])
        s = np.array([x[1] for x in v])
        print(f"| {cond} | {ctl} | {np.median(e):.4f} | {e.max():.4f} | {np.median(s):.2f} |")


if __name__ == "__main__":
    main()
