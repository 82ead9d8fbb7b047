"""Benchmark: real-time factors of the ROS suite in lockstep (C-Passive, disturbance on, 100 s, 100 Hz).

* three processes: scripts/launch.sh (simulator, controller, reference), plain and recorded
  (``--record``), in interleaved pairs (HIPPO_BENCH_PAIRS, default 3), so drifts of the machine's load
  hit both alike;
* one process: the three nodes in one executor (tests/ros_harness.Suite), HIPPO_BENCH_PAIRS runs, with
  the controller's compute time per tick (``Controller.step`` inside the node: median, p99);
* the main job: scripts/run_experiment.sh (six recorded runs of 100 s), the sum of the runs' wall times
  (``--main-job``; it takes a few minutes);
* the machine: the wall time of a pure-Python loop of 10⁷ additions (``calibration_s``), so figures
  from two machines can be set side by side.

Targets (issue 20, on the machine where they were set): three processes ≥ 15× plain and ≥ 12×
recorded, one process ≥ 30×, the main job's six runs ≤ 70 s of runs.

``--root DIR`` measures another checkout (its launch.sh and tests/ros_harness.py, with this
environment), e.g. a worktree of an older commit for a before/after on the same machine.
Run: scripts/bench.sh ros [--main-job] [--root DIR] [--json FILE]
"""
import argparse
import glob
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DURATION = float(os.environ.get("HIPPO_BENCH_DURATION", "100"))
PAIRS = int(os.environ.get("HIPPO_BENCH_PAIRS", "3"))
SCENARIO = ["--law", "concave_passive", "--disturbance", "on", "--rate", "100"]


def calibration() -> float:
    t = time.perf_counter()
    s = 0
    for i in range(10_000_000):
        s += i
    return round(time.perf_counter() - t, 3)


def separate(root, record=None, domain="201", extra=(), full=False):
    """One launch.sh run of the scenario: its real-time factor (``full``: launch.sh's whole summary)."""
    env = dict(os.environ, HIPPO_SKIP_SETUP="1", ROS_DOMAIN_ID=domain)
    extra = (["--record", record] if record else []) + list(extra)
    out = subprocess.run([os.path.join(root, "scripts", "launch.sh"), "--quiet", *SCENARIO, "--duration",
                          str(DURATION)] + extra, env=env, capture_output=True, text=True, timeout=3600)
    if out.returncode != 0:
        sys.exit(f"launch.sh failed: {out.stderr[-2000:]}")
    summary = json.loads(out.stdout.strip().splitlines()[-1])
    return summary if full else summary["real_time_factor"]


def one_process(root):
    code = f"""
import json, sys
sys.path.insert(0, {os.path.join(root, 'tests')!r})
import numpy as np
from ros_harness import Suite
s = Suite(sim={{"duration": {DURATION}, "disturbance": True}}, ctl={{"control_law": "concave_passive"}}, probe=False)
try:
    s.run_to_end(timeout=3600)
    ct = np.array(s.ctl.compute_times) * 1e6
    print(json.dumps({{"rtf": s.sim.summary()["real_time_factor"], "median_us": float(np.median(ct)),
                      "p99_us": float(np.percentile(ct, 99))}}))
finally:
    s.close()
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=3600,
                         env=dict(os.environ, ROS_DOMAIN_ID="203"))
    if out.returncode != 0:
        sys.exit(f"one process failed: {out.stderr[-2000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main_job(root):
    with tempfile.TemporaryDirectory() as d:
        out = subprocess.run([os.path.join(root, "scripts", "run_experiment.sh"), "--out", d],
                             env=dict(os.environ, HIPPO_SKIP_SETUP="1", ROS_DOMAIN_ID="202"), capture_output=True,
                             text=True, timeout=7200)
        if out.returncode != 0:
            sys.exit(f"run_experiment.sh failed: {out.stderr[-2000:]}")
        runs = [json.loads(line) for line in open(os.path.join(d, "runs.jsonl"))]
    return {"runs_wall_s": round(sum(r["wall_time_s"] for r in runs), 1),
            "rtf": [r["real_time_factor"] for r in runs]}


def summary(values):
    v = np.array(values, dtype=float)
    return {"runs": list(values), "median": round(float(np.median(v)), 2), "min": round(float(v.min()), 2),
            "max": round(float(v.max()), 2)}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--root", default=ROOT, help="the checkout to measure (default: this one)")
    ap.add_argument("--main-job", action="store_true", help="also time scripts/run_experiment.sh (six runs)")
    ap.add_argument("--json", metavar="FILE", help="also write the result here")
    args = ap.parse_args()
    root = os.path.abspath(args.root)
    res = {"root": root, "duration_s": DURATION, "scenario": " ".join(SCENARIO), "calibration_s": calibration()}
    plain, rec, one, ct = [], [], [], []
    with tempfile.TemporaryDirectory() as d:
        for i in range(PAIRS):
            plain.append(separate(root))
            bag = os.path.join(d, f"b{i}")
            rec.append(separate(root, record=bag))
            for f in glob.glob(os.path.join(bag, "*")):
                os.remove(f)
            r = one_process(root)
            one.append(r["rtf"])
            ct.append(r["median_us"])
            print(f"[bench] pair {i + 1}/{PAIRS}: plain {plain[-1]}x, recorded {rec[-1]}x, one process {one[-1]}x",
                  file=sys.stderr, flush=True)
    res["three_processes"] = summary(plain)
    res["three_processes_recorded"] = summary(rec)
    res["one_process"] = summary(one)
    res["controller_compute_median_us"] = round(float(np.median(ct)), 1)
    if args.main_job:
        res["main_job"] = main_job(root)
    report(res, args.json)


def report(res, path=None):
    """The result as JSON on stdout, and into ``path`` if given."""
    text = json.dumps(res, indent=1)
    print(text)
    if path:
        with open(path, "w") as fh:
            fh.write(text + "\n")


if __name__ == "__main__":
    main()
