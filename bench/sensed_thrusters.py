"""Measurement: the vehicle's own senses on the stack's thrusters (docs/hippocampus.md §12, *The sensing
estimator lags the rotor*).

``--sensing vision --thrusters hippocampus --allocation hippocampus --predict``, robust design, paper scenario
(headless, 100 Hz, mean error after 20 s), C-Passive and Passive, without and with the paper's disturbance,
seeds 0..N−1: median and max error, median saturated share of ticks, and the estimate's position and
velocity RMS error from the truth. The sensing estimator lags the rotor speed as the controller step does
(``rotor_over``), and the design for its output assumes the thrusters' 50 ms lag.
Run: python bench/sensed_thrusters.py [SEEDS] [DURATION_S]   (default 5 seeds, 60 s: about a minute on two idle cores)
"""
import collections
import sys

import numpy as np

from hippo_core.design import make_design
from hippo_experiments.headless import Scenario, run_many


def main():
    seeds = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    duration = float(sys.argv[2]) if len(sys.argv) > 2 else 60.0
    keys, scs = [], []
    for law, label in (("concave_passive", "C-Passive"), ("passive", "Passive")):
        for dist in (False, True):
            for seed in range(seeds):
                keys.append((label, "disturbance" if dist else "still"))
                scs.append(Scenario(law=law, mode="sampled", duration=duration, disturbance=dist, seed=seed,
                                    design=make_design("robust"), odom_noise="none", sensing="vision",
                                    thrusters="hippocampus", allocation="hippocampus", predict=True))
    res = run_many(scs, keep_results=True)
    agg = collections.defaultdict(list)
    for key, r in zip(keys, res):
        m, e = r.metrics, r.estimator_metrics()
        agg[key].append((m["mean_after_20s"], m["saturation_fraction"], e["est_position_rms_m"], e["est_velocity_rms_mps"]))
    print(f"| law ({seeds} seeds, {duration:g} s) | water | median [m] | max [m] | saturated | estimate: position / velocity RMS |")
    print("|---|---|---|---|---|---|")
    for (law, water), v in agg.items():
        a = np.array(v)
        print(f"| {law} | {water} | {np.median(a[:, 0]):.4f} | {a[:, 0].max():.4f} | {np.median(a[:, 1]):.2f} | "
              f"{100 * np.median(a[:, 2]):.1f} cm / {100 * np.median(a[:, 3]):.1f} cm/s |")


if __name__ == "__main__":
    main()
