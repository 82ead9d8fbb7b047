"""Measurement: the controller's model in the estimated water against its still-water model (docs/currents.md
§3, docs/sensing.md §2.1 item 3).

``--sensing vision_current`` (the estimator's current state) on the default circle in a 0.2 m/s current
toward 135°, C-Passive and Passive, robust design, 100 Hz, mean error after 20 s, seeds 0..N−1. The loop is
the one of the nodes, tick by tick through the classes (``headless.fly_sensed``), once with
each tick's v̂_c handed to ``Controller.step`` (what the controller node and the headless runner do) and once
without (the still-water model of before). Prints per law and model the errors per seed and the
estimate's position RMS.
Run: python bench/water_model.py [SEEDS] [DURATION_S]   (default 3 seeds, 60 s: about two minutes)
"""
import sys

import numpy as np

from hippo_core.design import make_design
from hippo_experiments.headless import Scenario, fly_sensed


def fly(law, seed, duration, in_water):
    sc = Scenario(law=law, mode="sampled", seed=seed, duration=duration, sensing="vision_current",
                  design=make_design("robust"), trajectory="circle", current="0.2,135")
    err, pe = [], []
    for t, ref, plant, est in fly_sensed(sc, in_water):
        if t >= 20.0:
            err.append(np.linalg.norm(plant.x[0:3] - ref[0]))
            pe.append(np.sum((est.x[0:3] - plant.x[0:3]) ** 2))
    return float(np.mean(err)), float(np.sqrt(np.mean(pe)))


def main():
    seeds = int(sys.argv[1]) if len(sys.argv) > 1 else 3
    duration = float(sys.argv[2]) if len(sys.argv) > 2 else 60.0
    print(f"| law | controller's model | mean error after 20 s, seeds 0..{seeds - 1} [m] | estimate position RMS [cm] |")
    print("|---|---|---|---|")
    for law, label in (("concave_passive", "C-Passive"), ("passive", "Passive")):
        for in_water, model in ((False, "still water"), (True, "the estimated water")):
            r = [fly(law, s, duration, in_water) for s in range(seeds)]
            print(f"| {label} | {model} | {' / '.join(f'{e:.4f}' for e, _ in r)} | "
                  f"{' / '.join(f'{100 * p:.2f}' for _, p in r)} |", flush=True)


if __name__ == "__main__":
    main()
