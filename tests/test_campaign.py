"""hippo_experiments.campaign: Dask engine, resumable store, faults (a real distributed.LocalCluster)."""
import dataclasses
import json
import os
import signal

import pytest

from hippo_experiments.campaign import STORE_FILE, auto_batch, batch_sizes, job_key, run_campaign, run_job
from hippo_experiments.headless import Scenario
from hippo_experiments.sweep import grid

pytestmark = pytest.mark.closed_loop

distributed = pytest.importorskip("distributed")


def _scen(n_ax=2, **kw):
    kw.setdefault("duration", 1.0)
    return grid([2.0, 3.0, 4.0][:n_ax], [4.0], [False], [100.0], ["pd", "passive"], log_rate_hz=1.0, **kw)


def _strip(results):
    return [None if r is None else {k: v for k, v in r.items() if k != "wall_time_s"} for r in results]


def _lines(store):
    with open(os.path.join(store, STORE_FILE)) as fh:
        return [json.loads(l) for l in fh if l.strip()]


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  scheduler_port=0, worker_dashboard_address=None) as c:
        yield c


def test_keys_cover_the_complete_scenario():
    s = Scenario(law="pd", mode="sampled", duration=1.0)
    assert job_key(s) == job_key(Scenario(law="pd", mode="sampled", duration=1.0))
    assert job_key(s) != job_key(dataclasses.replace(s, seed=1))
    assert job_key(s) != job_key(dataclasses.replace(s, design=dataclasses.replace(s.design, governor=not s.design.governor)))
    assert job_key(s, "v1") != job_key(s, "v2")


def test_auto_batch_spreads_dask_cost_but_keeps_tasks_per_worker():
    short = _scen(1)                                   # 1 s runs: ~0.4 ms each
    assert auto_batch(short * 100, 2) == 25            # bound by >= 4 tasks per worker
    long_ = grid([2.0], [4.0], [False], [100.0], ["pd"], duration=100.0, log_rate_hz=1.0)  # ~40 ms each
    assert auto_batch(long_ * 24, 2) == 3              # 24 jobs, 2 workers: 8 tasks
    assert auto_batch(long_ * 10000, 2) == 13          # ~0.5 s of work per task
    assert auto_batch(long_ * 3, 2) == 1 and auto_batch([], 2) == 1
    sizes = batch_sizes(24, 2, 3)                      # cap while plenty remain, then down to single runs
    assert sum(sizes) == 24 and max(sizes) == 3 and sizes[-1] == 1 and sizes == sorted(sizes, reverse=True)
    assert batch_sizes(24, 1, 6) == [6, 6, 6, 6] and batch_sizes(0, 2, 3) == []


@pytest.mark.parametrize("batch", [None, 3])
def test_dask_equals_local_pool_and_serial(cluster, tmp_path, batch):
    sc = _scen()
    serial = [run_job(s)["result"] for s in sc]
    pool = run_campaign(sc, None, progress=False)
    dask = run_campaign(sc, str(tmp_path), scheduler=cluster.scheduler_address, progress=False, batch=batch)
    assert _strip(dask.results) == _strip(pool.results) == _strip(serial)
    assert dask.summary["done"] == len(sc) and dask.summary["failed"] == 0
    recs = _lines(tmp_path)
    assert sorted(r["key"] for r in recs) == sorted(dask.keys)
    assert all(set(r) >= {"key", "scenario", "result", "attempts"} for r in recs)


def test_resume_computes_only_the_rest_and_options_give_new_keys(cluster, tmp_path):
    sc = _scen(3)
    first = run_campaign(sc[:2], str(tmp_path), scheduler=cluster.scheduler_address, progress=False, batch=2)
    assert first.summary["done"] == 2
    seen = []
    full = run_campaign(sc, str(tmp_path), scheduler=cluster.scheduler_address, progress=seen.append, batch=3)
    assert [p["done"] for p in seen] == list(range(3, len(sc) + 1))   # progress counts scenarios
    assert full.summary["skipped"] == 2 and full.summary["done"] == len(sc) - 2
    assert all(r is not None for r in full.results)
    again = run_campaign(sc, str(tmp_path), progress=False)  # local pool, same store: nothing to do
    assert again.summary["skipped"] == len(sc) and again.summary["done"] == 0
    changed = run_campaign(_scen(3, duration=2.0), str(tmp_path), progress=False)
    assert changed.summary["skipped"] == 0 and changed.summary["done"] == len(sc)
    fresh = run_campaign(sc[:1], str(tmp_path), progress=False, fresh=True)
    assert fresh.summary["done"] == 1 and len(_lines(tmp_path)) == 1
    keys = [r["key"] for r in _lines(tmp_path)]
    assert len(keys) == len(set(keys))


@pytest.mark.parametrize("batch", [None, 5])
def test_failing_job_is_recorded_and_the_others_complete(cluster, tmp_path, batch):
    # a plant vehicle file that does not exist: validate() passes, the run raises on the worker;
    # batch=5: the failing scenario shares its batch with four good ones
    bad = dataclasses.replace(_scen(1)[0], plant_vehicle_file=str(tmp_path / "missing.yaml"))
    sc = _scen(2) + [bad]
    res = run_campaign(sc, str(tmp_path / "store"), scheduler=cluster.scheduler_address, progress=False,
                       batch=batch)
    assert res.summary["failed"] == 1 and res.summary["done"] == len(sc) - 1
    assert res.results[-1] is None and "missing.yaml" in res.errors[len(sc) - 1]
    recs = {r["key"]: r for r in _lines(tmp_path / "store")}
    assert "error" in recs[res.keys[-1]] and recs[res.keys[-1]]["attempts"] == 1
    again = run_campaign(sc, str(tmp_path / "store"), progress=False)
    assert again.summary["skipped"] == len(sc) and again.summary["skipped_failed"] == 1


@pytest.mark.parametrize("batch", [None, 3])
def test_killed_worker_loses_nothing(cluster, tmp_path, batch):
    client = distributed.Client(cluster.scheduler_address)
    pids = list(client.run(os.getpid).values())
    client.close()
    sc = grid([2.0, 3.0, 4.0], [4.0, 6.0], [False], [100.0], ["pd", "passive"], duration=4.0, log_rate_hz=1.0)
    killed = []

    def progress(p):
        if not killed and p["done"] >= 1:
            os.kill(pids[0], signal.SIGKILL)
            killed.append(pids[0])

    res = run_campaign(sc, str(tmp_path), scheduler=cluster.scheduler_address, progress=progress, batch=batch)
    assert killed
    assert res.summary["failed"] == 0 and res.summary["done"] == len(sc)
    assert all(r is not None for r in res.results)
    keys = [r["key"] for r in _lines(tmp_path)]
    assert sorted(keys) == sorted(res.keys) and len(keys) == len(set(keys))
    serial = [run_job(s)["result"] for s in sc]
    assert _strip(res.results) == _strip(serial)


def test_sweep_cli_store_resume_and_report_only(tmp_path):
    import subprocess
    import sys

    base = [sys.executable, "-m", "hippo_experiments.sweep", "--ay", "4", "--disturbance", "off", "--law", "pd",
            "--duration", "1", "--out", str(tmp_path)]
    first = subprocess.run(base + ["--ax", "2", "--workers", "2"], capture_output=True, text=True, timeout=120)
    assert first.returncode == 0, first.stderr
    second = subprocess.run(base + ["--ax", "2,3"], capture_output=True, text=True, timeout=120)
    assert second.returncode == 0, second.stderr
    assert "1 done, 0 failed, 0 retried, 1 skipped" in second.stderr
    rep = subprocess.run(base + ["--ax", "2,3", "--report-only"], capture_output=True, text=True, timeout=120)
    assert rep.returncode == 0, rep.stderr
    assert "2 of 2 runs" in rep.stderr and (tmp_path / "sweep.csv").exists() and (tmp_path / "cells.json").exists()
    assert len(_lines(tmp_path / "store")) == 2
