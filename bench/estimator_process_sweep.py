"""Benchmark: the estimator's consistency against its process noise (issue 19; docs/sensing.md §2).

For each process noise (σ_a, σ_ḋ, σ_α, σ_ḋω) and each disturbance setting: C-Passive with the vision
profile (robust design made for the estimate's σ, without the cap of a plant declared off the model:
the rows differ in the filter only), seeds 0..S-1, the loop tick by tick through the classes
the nodes use; after 20 s, the NEES of the 12 vehicle states averaged over ticks and seeds (band of the
50-run test: 10.68-13.40), the per-state mean e²/P_ii, and C-Passive's median tracking error.
Run: scripts/bench.sh process [SPEC ...]   (HIPPO_BENCH_SEEDS, 4; HIPPO_BENCH_DURATION, 60 s)
"""
import json
import os
import sys

import numpy as np

SEEDS = int(os.environ.get("HIPPO_BENCH_SEEDS", "4"))
DURATION = float(os.environ.get("HIPPO_BENCH_DURATION", "60"))
DEFAULT = ["nominal", "0.01,0.07,0.01,0.03", "0.01,0.3,0.01,0.15", "0.01,0.45,0.01,0.2", "0.01,0.6,0.01,0.1",
           "0.01,0.6,0.003,0.3", "0.01,1.0,0.01,0.3"]


def run(process, disturbance, seed, ticks):
    from hippo_core.controller import Controller
    from hippo_core.design import design_for_estimate, make_design
    from hippo_core.estimator import Estimator, estimate_quality
    from hippo_core.plant import Plant
    from hippo_core.reference import InfinityReference
    from hippo_core.sensing import SENSING_PROFILES

    ts, ns = 0.01, 10_000_000
    vis = SENSING_PROFILES["vision"]
    design = design_for_estimate(make_design("robust"), estimate_quality(vis, ts, process=process))
    ctrl = Controller("concave_passive", sample_period=ts, design=design)
    plant = Plant(ts, sensing=vis, seed=seed, disturbance_scale=disturbance)
    est = Estimator(vis, ts, process=process)
    ref = InfinityReference()
    cmd = np.zeros(4)
    ratio, nees, err = [], [], []
    for k in range(ticks):
        est.step(k * ns, plant.sense(k * ns), cmd)
        if k * ts >= 20.0:
            e = plant.x[:12] - est.x
            e[5] = (e[5] + np.pi) % (2 * np.pi) - np.pi
            P = est.covariance
            ratio.append(e ** 2 / np.diag(P))
            nees.append(float(e @ np.linalg.solve(P, e)))
            err.append(float(np.linalg.norm(plant.x[:3] - ref.sample(k * ts)[0])))
        cmd = ctrl.step(k * ns, est.x, np.concatenate(ref.sample(k * ts))).torque
        plant.step(k * ns, cmd)
    return np.mean(ratio, axis=0), float(np.mean(nees)), float(np.mean(err))


def main(specs):
    from hippo_core.estimator import estimator_process

    ticks = int(round(DURATION / 0.01))
    for spec in specs:
        process = estimator_process(spec)
        for dist in (0.0, 1.0):
            rows = [run(process, dist, sd, ticks) for sd in range(SEEDS)]
            print(json.dumps({
                "process": spec, "disturbance": bool(dist), "seeds": SEEDS, "duration_s": DURATION,
                "anees": round(float(np.mean([r[1] for r in rows])), 2),
                "per_state": [round(float(v), 2) for v in np.mean([r[0] for r in rows], axis=0)],
                "cpassive_error_m_median": round(float(np.median([r[2] for r in rows])), 4),
            }), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:] or DEFAULT)
