"""Campaign engine benchmark (issue 12): Dask against the local pool, 2 workers against 1, and a
campaign of about 2,000 jobs end to end.

    source scripts/env.sh && python bench/campaign_bench.py [--jobs N] [--reps R] [--batch B]
                                                           [--no-single] [--json PATH] [--campaign N]
                                                           [--campaign-engines pool,dask2]

Overhead (``--jobs``, default 96; ``--reps``, default 20): N sampled 100 s scenarios (100 Hz, the
infinity reference a_x 2.., a_y 4/6, no disturbance, PD/Passive/C-Passive, no store) on the local
process pool of 2 and of 1 processes and on the ``--workers 2`` and ``--workers 1`` clusters
(``campaign.local_cluster``, each started fresh, warmed, timed and closed, so that no idle cluster
runs beside another engine's timing). Each repetition times the four, the pool/Dask order alternating;
printed per repetition and as median with a distribution-free 95 % confidence interval and a verdict
(met / missed / not decided): the Dask overhead against the pool with 2 processes (target <= +5 %),
the same with 1 process, where Dask's scheduler, client and nannies have a core to spare, the share
of a core the campaign process (client, scheduler, nannies) takes, and the speed-up of 2 workers over
1 (target >= 1.8x), beside the pool's own; also the CPU time per job (this process, its reaped
children and its live descendants), which a shared machine's load disturbs less than the wall time.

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


def median_ci(vals, level=0.95):
    """Median and a distribution-free confidence interval for it: order statistics k and n+1-k of
    the sorted values, k the largest with P(Binomial(n, 1/2) < k) <= (1 - level)/2 (no assumption on
    the scatter's shape, which on a shared 2-core machine has long tails)."""
    from scipy.stats import binom

    x = sorted(vals)
    n = len(x)
    k = 0
    while k + 1 <= n and binom.cdf(k, n, 0.5) <= (1 - level) / 2:
        k += 1
    if k < 1:                    # too few values for the level: no interval
        return statistics.median(x), None, None
    return statistics.median(x), x[k - 1], x[n - k]


def verdict(lo, hi, target, upper=True):
    """'met' when the whole interval is on the right side of the target, 'missed' when it is all on
    the wrong side, else 'not decided (the interval holds the target)'."""
    if lo is None:
        return "not decided (too few repetitions for a 95 % interval)"
    good = (hi <= target) if upper else (lo >= target)
    bad = (lo > target) if upper else (hi < target)
    return "met" if good else ("missed" if bad else "not decided (the interval holds the target)")


def _dask_run(sc, n_workers, batch):
    """Wall s, CPU s (all processes) and the campaign process's CPU share (of one core: client,
    scheduler, nannies) of ``sc`` on a fresh ``--workers N`` cluster, warmed before the timing and
    closed after it (no idle cluster alive during another engine's timing)."""
    import psutil

    from hippo_experiments.campaign import local_cluster

    c = local_cluster(n_workers, dashboard_address="127.0.0.1:0", scheduler_port=0)
    try:
        run_campaign(sc[:n_workers], None, scheduler=c.scheduler_address, progress=False)
        me = psutil.Process()
        m0 = sum(me.cpu_times()[:2])
        wall, cpu = _timed(lambda: run_campaign(sc, None, scheduler=c.scheduler_address, progress=False,
                                                batch=batch))
        share = (sum(me.cpu_times()[:2]) - m0) / wall
    finally:
        c.close()
    return wall, cpu, share


def overhead(n, reps, batch, json_path=None, single=True):
    """Per repetition: the pool of 2 processes and ``--workers 2`` (the target's pair), then the pool
    of 1 process and ``--workers 1`` (the same pair with a core to spare for Dask's scheduler, client
    and nannies), each pair in alternating order; the speed-up is ``--workers 1`` over ``--workers 2``."""
    sc = scenarios(n)
    run_campaign(sc[:2], None, progress=False)  # compile / load the numba cache
    rows = []
    for r in range(reps):
        m = {}
        for procs in ((2, 1) if single else (2,)):
            order = ("pool", "dask") if r % 2 == 0 else ("dask", "pool")
            for eng in order:
                if eng == "pool":
                    # (wall, CPU, None: no campaign-process share for the pool, whose parent only waits)
                    m[f"pool{procs}"] = _timed(lambda: run_campaign(sc, None, progress=False, processes=procs)) + (None,)
                else:
                    m[f"dask{procs}"] = _dask_run(sc, procs, batch)
        rows.append(m)
        one = (f"pool-1 {m['pool1'][0] / n * 1e3:5.1f}, dask-1 {m['dask1'][0] / n * 1e3:5.1f} "
               f"({100 * (m['dask1'][0] / m['pool1'][0] - 1):+5.1f} %); 2 over 1 {m['dask1'][0] / m['dask2'][0]:.2f}x; "
               if single else "")
        print(f"  rep {r + 1:2d}: wall ms/job pool-2 {m['pool2'][0] / n * 1e3:5.1f}, dask-2 {m['dask2'][0] / n * 1e3:5.1f} "
              f"({100 * (m['dask2'][0] / m['pool2'][0] - 1):+5.1f} %), {one}campaign process {100 * m['dask2'][2]:.1f} % "
              f"of a core; load {os.getloadavg()[0]:.1f}", flush=True)
    if json_path:
        import json

        with open(json_path, "w") as fh:
            json.dump({"jobs": n, "batch": batch, "cores": os.cpu_count(),
                       "repetitions": [{k: {"wall_s": v[0], "cpu_s": v[1], "campaign_process_core_share": v[2]}
                                        for k, v in m.items()} for m in rows]}, fh, indent=1)
    ms = lambda v: f"{v:.1f} ms"  # noqa: E731
    pct = lambda v: f"{v:+.1f} %"  # noqa: E731

    def line(label, vals, fmt, target=None, upper=True, tfmt=""):
        med, lo, hi = median_ci(vals)
        ci = f"[{fmt(lo)}, {fmt(hi)}]" if lo is not None else "(too few repetitions)"
        out = f"  {label}: median {fmt(med)}, 95 % CI {ci}, range [{fmt(min(vals))}, {fmt(max(vals))}]"
        if target is not None:
            out += f" (target {tfmt}): {verdict(lo, hi, target, upper)}"
        print(out)

    print(f"{n} jobs of 100 s (sampled, 100 Hz), Dask batch {batch or 'auto'}, {reps} repetitions:")
    for eng in (("pool2", "dask2", "pool1", "dask1") if single else ("pool2", "dask2")):
        line(f"wall per job, {eng:5s}", [m[eng][0] / n * 1e3 for m in rows], ms)
    line("Dask overhead, 2 workers against the pool of 2 (wall)", [100 * (m["dask2"][0] / m["pool2"][0] - 1) for m in rows],
         pct, 5.0, True, "<= +5 %")
    line("Dask overhead, 2 workers against the pool of 2 (CPU) ", [100 * (m["dask2"][1] / m["pool2"][1] - 1) for m in rows],
         pct)
    line("campaign process (client, scheduler, nannies) with 2 workers, % of a core",
         [100 * m["dask2"][2] for m in rows], lambda v: f"{v:.1f}")
    if not single:
        return
    line("Dask overhead with a core to spare, 1 worker against the pool of 1 (wall)",
         [100 * (m["dask1"][0] / m["pool1"][0] - 1) for m in rows], pct, 5.0, True, "<= +5 %")
    line("2 Dask workers over 1 (wall)", [m["dask1"][0] / m["dask2"][0] for m in rows], lambda v: f"{v:.2f}x",
         1.8, False, ">= 1.8x")
    line("2 pool processes over 1 (wall)", [m["pool1"][0] / m["pool2"][0] for m in rows], lambda v: f"{v:.2f}x")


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
    ap.add_argument("--reps", type=int, default=20)
    ap.add_argument("--batch", type=int, default=None, help="scenarios per Dask task (default: automatic)")
    ap.add_argument("--no-single", action="store_true",
                    help="time only the pool of 2 against --workers 2 (no 1-process pair, no speed-up)")
    ap.add_argument("--json", metavar="PATH", default=None, help="write every repetition's timings to PATH")
    ap.add_argument("--campaign", type=int, default=2000, help="jobs of the end-to-end campaign (0: none)")
    ap.add_argument("--campaign-engines", default="pool,dask2", help="pool and/or daskN, comma-separated")
    a = ap.parse_args()
    print(f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} at the start", flush=True)
    if a.jobs > 0 and a.reps > 0:
        overhead(a.jobs, a.reps, a.batch, a.json, single=not a.no_single)
    if a.campaign > 0:
        campaign(a.campaign, [e.strip() for e in a.campaign_engines.split(",") if e.strip()])
    print(f"load average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
