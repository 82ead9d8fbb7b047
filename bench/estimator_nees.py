"""Benchmark: the estimator's consistency over seeded runs (issue 19; docs/sensing.md §2).

N seeded headless runs of C-Passive with the vision profile (robust design made for the estimate), each
logging the NEES of the 12 vehicle states at every tick; per tick the average over the runs (ANEES),
whose N-fold is χ²(12 N) for a consistent filter (Bar-Shalom, Li, Kirubarajan 2001, §5.4). Prints one
JSON object per disturbance setting: the mean ANEES after 20 s against its expectation 12, the
two-sided 95 % band of χ²(12 N)/N, the fraction of ticks inside it, and the position and velocity RMS
errors of the estimate.   Run: scripts/bench.sh nees  (HIPPO_BENCH_RUNS, 50; HIPPO_BENCH_DURATION, 100 s;
HIPPO_BENCH_SENSING, vision: a profile name or file, e.g. one with the current state)
"""
import json
import os

import numpy as np
from scipy import stats

RUNS = int(os.environ.get("HIPPO_BENCH_RUNS", "50"))
DURATION = float(os.environ.get("HIPPO_BENCH_DURATION", "100"))
SENSING = os.environ.get("HIPPO_BENCH_SENSING", "vision")


def main():
    from hippo_core.design import make_design
    from hippo_experiments.headless import Scenario, run_many

    for dist in (False, True):
        scen = [Scenario(law="concave_passive", mode="sampled", duration=DURATION, disturbance=dist, seed=sd,
                         design=make_design("robust"), sensing=SENSING, log_rate_hz=10.0) for sd in range(RUNS)]
        res = run_many(scen, keep_results=True)
        t = res[0].t
        keep = t >= 20.0
        anees = np.mean([r.nees for r in res], axis=0)[keep]
        lo, hi = stats.chi2.ppf([0.025, 0.975], 12 * RUNS) / RUNS
        em = [r.estimator_metrics() for r in res]
        print(json.dumps({
            "sensing": SENSING, "disturbance": dist, "runs": RUNS, "duration_s": DURATION,
            "anees_mean": round(float(anees.mean()), 3), "expected": 12,
            "band_95": [round(float(lo), 3), round(float(hi), 3)],
            "fraction_of_ticks_inside": round(float(np.mean((anees >= lo) & (anees <= hi))), 3),
            "position_rms_m_median": round(float(np.median([m["est_position_rms_m"] for m in em])), 4),
            "velocity_rms_mps_median": round(float(np.median([m["est_velocity_rms_mps"] for m in em])), 4),
        }), flush=True)


if __name__ == "__main__":
    main()
