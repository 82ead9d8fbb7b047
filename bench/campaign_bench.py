"""Campaign engine overhead: Dask (local cluster) vs the local process pool, and 2 workers vs 1.

    source scripts/env.sh && python bench/campaign_bench.py [N_JOBS] [BATCH]

Runs N (default 24) sampled 100 s scenarios per engine, no store, and prints the wall time per job
(targets: Dask within 5 % of the pool at 2 workers; 2 Dask workers >= 1.8x one). BATCH: scenarios per
Dask task (default: the automatic batch size of ``run_campaign``).
"""
import sys
import time

from distributed import Client, LocalCluster

from hippo_experiments.campaign import run_campaign
from hippo_experiments.sweep import grid


def scenarios(n):
    ax = [2.0 + 0.5 * i for i in range(max(1, n // 6))]
    return grid(ax, [4.0, 6.0], [False], [100.0], ["pd", "passive", "concave_passive"], duration=100.0,
                log_rate_hz=1.0)[:n]


def timed_dask(sc, n_workers, batch=None):
    with LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True, dashboard_address=None,
                      scheduler_port=0) as cluster, Client(cluster):
        run_campaign(sc[:n_workers], None, scheduler=cluster.scheduler_address, progress=False)  # warm
        t = time.perf_counter()
        run_campaign(sc, None, scheduler=cluster.scheduler_address, progress=False, batch=batch)
        return time.perf_counter() - t


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 24
    batch = int(sys.argv[2]) if len(sys.argv) > 2 else None
    sc = scenarios(n)
    run_campaign(sc[:2], None, progress=False)  # compile / load the numba cache
    t = time.perf_counter()
    run_campaign(sc, None, progress=False)
    pool = time.perf_counter() - t
    d2 = timed_dask(sc, 2, batch)
    d1 = timed_dask(sc, 1, batch)
    print(f"{len(sc)} jobs of 100 s (sampled, 100 Hz), Dask batch {batch or 'auto'}")
    print(f"local pool (2 procs): {pool:.2f} s, {pool / len(sc) * 1e3:.1f} ms/job")
    print(f"dask 2 workers:       {d2:.2f} s, {d2 / len(sc) * 1e3:.1f} ms/job  overhead vs pool {100 * (d2 / pool - 1):+.1f} %")
    print(f"dask 1 worker:        {d1:.2f} s  speed-up of 2 workers over 1: {d1 / d2:.2f}x")


if __name__ == "__main__":
    main()
