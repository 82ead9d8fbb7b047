"""Benchmark: real-time factor of the ROS suite in lockstep, paper scenario (a_x = 4, a_y = 8, 100 s).

* separate processes: scripts/launch.sh (simulator, controller, reference), at 100 Hz and 200 Hz;
* one process: the three nodes in one executor (tests/ros_harness.Suite), at 100 Hz and 200 Hz;
* the controller's compute time per tick (Controller.compute inside the node), median and p99;
* the slowdown of the separate-process run at 100 Hz when it is recorded (launch.sh --record),
  from interleaved plain/recorded pairs (HIPPO_BENCH_PAIRS, default 4); target (issue 4) ≤ 20 %.

Targets (issue 3): ≥ 10× real time in separate processes at 100 Hz, ≥ 25× in one process, a control
tick well under 1 ms.   Run: scripts/bench.sh ros
"""
import json
import os
import subprocess
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tests"))

DURATION = float(os.environ.get("HIPPO_BENCH_DURATION", "100"))
PAIRS = int(os.environ.get("HIPPO_BENCH_PAIRS", "4"))     # plain/recorded pairs for the recording slowdown


def separate(rate, law="concave_passive", record=None):
    env = dict(os.environ, HIPPO_SKIP_SETUP="1", ROS_DOMAIN_ID="201")
    extra = ["--record", record] if record else []
    out = subprocess.run([os.path.join(ROOT, "scripts", "launch.sh"), "--quiet", "--law", law, "--rate", str(rate),
                          "--duration", str(DURATION)] + extra, env=env, capture_output=True, text=True, timeout=3600)
    if out.returncode != 0:
        sys.exit(f"launch.sh failed: {out.stderr}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def one_process(rate, law="concave_passive"):
    from ros_harness import Suite

    s = Suite(sim={"duration": DURATION, "control_period": 1.0 / rate}, ctl={"control_law": law}, probe=False)
    try:
        s.run_to_end(timeout=3600)
        ct = np.array(s.ctl.compute_times) * 1e6
        return s.sim.summary(), {"median_us": round(float(np.median(ct)), 1), "p99_us": round(float(np.percentile(ct, 99)), 1)}
    finally:
        s.close()


def main():
    res = {"duration_s": DURATION, "law": "concave_passive"}
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        plain, rec = [], []
        for i in range(PAIRS):          # interleaved, so drifts of the machine's load hit both alike
            plain.append(separate(100)["real_time_factor"])
            rec.append(separate(100, record=os.path.join(d, f"b{i}.mcap"))["real_time_factor"])
    res["separate_100Hz_rtf_runs"] = plain
    res["separate_100Hz_recorded_rtf_runs"] = rec
    res["separate_100Hz_recorded_rtf"] = round(float(np.mean(rec)), 2)
    res["recording_slowdown_percent"] = round(100.0 * (1.0 - np.mean(rec) / np.mean(plain)), 1)
    for rate in (100, 200):
        res[f"separate_{rate}Hz_rtf"] = round(float(np.mean(plain)), 2) if rate == 100 else separate(rate)["real_time_factor"]
        summ, ct = one_process(rate)
        res[f"one_process_{rate}Hz_rtf"] = summ["real_time_factor"]
        res[f"compute_time_{rate}Hz"] = ct
    print(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
