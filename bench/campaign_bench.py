"""Campaign engine benchmark (issue 12): Dask against the local pool, 2 workers against 1, and a
campaign of about 2,000 jobs end to end.

    source scripts/env.sh && python bench/campaign_bench.py [--jobs N] [--reps R] [--batch B]
                                                           [--campaign N] [--campaign-engines pool,dask2]

Overhead (``--jobs``, default 96; ``--reps``, default 5): N sampled 100 s scenarios (100 Hz, the
infinity reference a_x 2.., a_y 4/6, no disturbance, PD/Passive/C-Passive, no store) on the local
process pool (2 processes), on a 2-worker and on a 1-worker ``distributed.LocalCluster`` (both
started and warmed once, before the timing). Each repetition times all three in turn; printed: the
wall time per job, the Dask overhead against the pool (target <= +5 %) and the speed-up of 2 workers
over 1 (target >= 1.8x), per repetition and as median [min, max]; also the CPU time per job (this
process, its reaped children and its live descendants: the scheduler, nannies and workers), which a
shared machine's load disturbs less than the wall time.

Campaign (``--campaign``, default 2000; 0 skips it): ``scripts/robustness.sh`` end to end (jobs,
store, report, CSV/JSON, box plots) on a custom grid: tank odometry noise and mismatch F = 0.2,
without and with disturbance, ceil(N/6) draws each, three laws: 6 * ceil(N/6) jobs of 100 s at 100 Hz
with the default sampled-data design; a fresh store in a temporary directory, once per engine.

On a shared machine the figures include the load of the other processes (printed at the start and
end: the load average).
"""
import argparse
import math
import os
import statistics
import sys
import tempfile
import time

from distributed import LocalCluster

from hippo_experiments.campaign import run_campaign
from hippo_experiments.sweep import grid


def scenarios(n):
    ax = [2.0 + 0.5 * i for i in range(max(1, -(-n // 6)))]
    return grid(ax, [4.0, 6.0], [False], [100.0], ["pd", "passive", "concave_passive"], duration=100.0,
                log_rate_hz=1.0)[:n]


def _cpu_s():
    """CPU seconds (user + system) of this process, of its reaped children (the pool's workers) and
    of its live descendants (a LocalCluster's nannies and workers): less sensitive than the wall time
    to other processes' load on a shared machine."""
    import resource

    import psutil

    me = psutil.Process()
    total = sum(me.cpu_times()[:2])
    ch = resource.getrusage(resource.RUSAGE_CHILDREN)
    total += ch.ru_utime + ch.ru_stime
    for p in me.children(recursive=True):
        try:
            total += sum(p.cpu_times()[:2])
        except psutil.Error:
            pass
    return total


def _timed(fn):
    """(wall s, CPU s) of ``fn()``."""
    c, t = _cpu_s(), time.perf_counter()
    fn()
    return time.perf_counter() - t, _cpu_s() - c


def _spread(vals, fmt):
    return f"median {fmt(statistics.median(vals))} [{fmt(min(vals))}, {fmt(max(vals))}]"


def overhead(n, reps, batch):
    sc = scenarios(n)
    run_campaign(sc[:2], None, progress=False)  # compile / load the numba cache
    clusters = {}
    try:
        for w in (2, 1):
            c = LocalCluster(n_workers=w, threads_per_worker=1, processes=True, dashboard_address=None,
                             scheduler_port=0)
            clusters[w] = c
            run_campaign(sc[:w], None, scheduler=c.scheduler_address, progress=False)  # warm the workers
        rows = []
        for r in range(reps):
            pool, pool_c = _timed(lambda: run_campaign(sc, None, progress=False))
            d2, d2_c = _timed(lambda: run_campaign(sc, None, scheduler=clusters[2].scheduler_address,
                                                   progress=False, batch=batch))
            d1, d1_c = _timed(lambda: run_campaign(sc, None, scheduler=clusters[1].scheduler_address,
                                                   progress=False, batch=batch))
            rows.append((pool, d2, d1, pool_c, d2_c, d1_c))
            print(f"  rep {r + 1}: wall pool {pool / n * 1e3:6.1f} ms/job, dask-2 {d2 / n * 1e3:6.1f} ms/job "
                  f"({100 * (d2 / pool - 1):+5.1f} %), dask-1 {d1 / n * 1e3:6.1f} ms/job, 2 over 1: {d1 / d2:.2f}x;"
                  f" CPU pool {pool_c / n * 1e3:5.1f}, dask-2 {d2_c / n * 1e3:5.1f} ({100 * (d2_c / pool_c - 1):+5.1f} %),"
                  f" dask-1 {d1_c / n * 1e3:5.1f} ms/job; load {os.getloadavg()[0]:.1f}", flush=True)
    finally:
        for c in clusters.values():
            c.close()
    ov = [100 * (r[1] / r[0] - 1) for r in rows]
    ov_c = [100 * (r[4] / r[3] - 1) for r in rows]
    sp = [r[2] / r[1] for r in rows]
    ms = lambda v: f"{v:.1f} ms"  # noqa: E731
    print(f"{n} jobs of 100 s (sampled, 100 Hz), Dask batch {batch or 'auto'}, {reps} repetitions:")
    print(f"  wall per job: pool {_spread([r[0] / n * 1e3 for r in rows], ms)}, "
          f"dask-2 {_spread([r[1] / n * 1e3 for r in rows], ms)}")
    print(f"  CPU per job:  pool {_spread([r[3] / n * 1e3 for r in rows], ms)}, "
          f"dask-2 {_spread([r[4] / n * 1e3 for r in rows], ms)}, dask-1 {_spread([r[5] / n * 1e3 for r in rows], ms)}")
    print(f"  Dask 2 workers against the local pool, wall: {_spread(ov, lambda v: f'{v:+.1f} %')}, "
          f"CPU: {_spread(ov_c, lambda v: f'{v:+.1f} %')} (target <= +5 %)")
    print(f"  2 Dask workers over 1 (wall):              {_spread(sp, lambda v: f'{v:.2f}x')} (target >= 1.8x)")


def campaign(n, engines):
    from hippo_experiments import robustness

    draws = max(1, math.ceil(n / 6))
    for eng in engines:
        with tempfile.TemporaryDirectory() as d:
            argv = ["--odom-noise", "tank", "--mismatch", "0.2", "--disturbance", "both", "--draws", str(draws),
                    "--out", d] + ([] if eng == "pool" else ["--workers", eng.replace("dask", "")])
            devnull = open(os.devnull, "w")
            old = sys.stdout
            sys.stdout = devnull           # the report itself is not the benchmark
            try:
                t = time.perf_counter()
                rc = robustness.main(argv)
                wall = time.perf_counter() - t
            finally:
                sys.stdout = old
                devnull.close()
            files = sorted(os.listdir(d))
        jobs = 6 * draws
        print(f"campaign of {jobs} jobs (robustness.sh, tank noise + mismatch 0.2, disturbance off/on, {draws} draws, "
              f"3 laws, 100 s at 100 Hz) on {eng}: {wall:.1f} s end to end ({wall / jobs * 1e3:.1f} ms/job), "
              f"exit {rc}, wrote {', '.join(files)}", flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--jobs", type=int, default=96)
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--batch", type=int, default=None, help="scenarios per Dask task (default: automatic)")
    ap.add_argument("--campaign", type=int, default=2000, help="jobs of the end-to-end campaign (0: none)")
    ap.add_argument("--campaign-engines", default="pool,dask2", help="pool and/or daskN, comma-separated")
    a = ap.parse_args()
    print(f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} at the start", flush=True)
    if a.jobs > 0 and a.reps > 0:
        overhead(a.jobs, a.reps, a.batch)
    if a.campaign > 0:
        campaign(a.campaign, [e.strip() for e in a.campaign_engines.split(",") if e.strip()])
    print(f"load average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
