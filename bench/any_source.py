"""Benchmark: the controller's any_source mode against an odometry source paced by the wall clock.

The source of tests/test_any_source.py (the plant of hippo_core, odometry at 50 Hz with ±2 ms stamp
jitter, the newest command held) paced by the wall clock and never waiting for the controller, as
hippo_sim's realtime mode: an answer that misses its interval leaves the older command in force. The
test runs the same source paced by its answers (its figure does not depend on the machine); here the
machine's latency is the point. Prints one JSON object: C-Passive's mean error after 20 s against the
headless lockstep figure at 50 Hz, the intervals run under an older command (late), the answers'
latency (median, p99, max; publication of an odometry to the arrival of its command) and the stalls of
the process (more than 1 ms late).   Run: scripts/bench.sh any_source   (HIPPO_BENCH_DURATION, 30 s)
"""
import json
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tests"))
DURATION = float(os.environ.get("HIPPO_BENCH_DURATION", "30"))


def main():
    import test_any_source as tas
    from hippo_experiments.headless import Scenario, run

    gen = tas.source_run(pace="wall", duration=DURATION)
    res = next(gen)
    try:
        src = res["source"]
        t, err = np.array(src.error).T
        lat = np.array(src.latency) * 1e3
        lock = run(Scenario(law="concave_passive", mode="sampled", rate_hz=50.0, duration=DURATION)).metrics
        out = {"duration_s": DURATION, "any_source_mean_after_20s": round(float(np.mean(err[t >= 20.0])), 5),
               "lockstep_mean_after_20s": round(lock["mean_after_20s"], 5), "intervals": len(src.sent) - 1,
               "late": src.late, "stalls": src.stalls, "stall_s": round(src.shift_ns / 1e9, 3),
               "latency_ms": {"median": round(float(np.median(lat)), 2), "p99": round(float(np.percentile(lat, 99)), 2),
                              "max": round(float(lat.max()), 2)}}
        print(json.dumps(out, indent=1))
    finally:
        gen.close()


if __name__ == "__main__":
    main()
