"""Benchmark: wall time of `scripts/headless.sh --compare --mode paper` (6 × 1,000,000 ode3 steps).

Measures the whole command as a user runs it (set-up check, interpreter start, kernel load, six
runs on every core, table), with the numba cache warm (the usual case) and cold (first run after a
fresh set-up: compilation included), plus the single-run kernel speed. Target (issue 2): ≤ 60 s.

    scripts/bench.sh headless          (or: source scripts/env.sh; python bench/headless_compare.py)
"""
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def timed(cmd, env=None):
    t0 = time.perf_counter()
    out = subprocess.run(cmd, capture_output=True, text=True, env=env)
    dt = time.perf_counter() - t0
    if out.returncode != 0:
        sys.exit(f"benchmark command failed: {' '.join(cmd)}\n{out.stderr}")
    return dt, out


def main():
    cmd = [os.path.join(ROOT, "scripts", "headless.sh"), "--compare", "--mode", "paper", "--json", "--quiet"]
    results = {}
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        results["cold_cache_s"], _ = timed(cmd, env)
    timed(cmd)  # make sure the normal cache is warm
    warm = []
    for _ in range(3):
        dt, out = timed(cmd)
        warm.append(dt)
    runs = [json.loads(line) for line in out.stdout.strip().splitlines()]
    results["warm_cache_s"] = statistics.median(warm)
    results["warm_runs_s"] = [round(w, 2) for w in warm]
    results["per_run_kernel_s"] = {f"{r['law']}/{r['disturbance']}": r["wall_time_s"] for r in runs}
    steps = sum(r["steps"] for r in runs)
    results["steps"] = steps
    results["kernel_steps_per_s"] = round(steps / sum(r["wall_time_s"] for r in runs))
    results["cores"] = os.cpu_count()
    print(json.dumps(results, indent=1))
    print(f"headless --compare --mode paper: {results['warm_cache_s']:.1f} s wall (warm cache), "
          f"{results['cold_cache_s']:.1f} s (cold cache, compilation included); target <= 60 s")


if __name__ == "__main__":
    main()
