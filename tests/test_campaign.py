"""hippo_experiments.campaign: Dask engine, resumable store, faults (a real distributed.LocalCluster)."""
import dataclasses
import json
import os
import signal

import pytest

from hippo_experiments.campaign import (LOCAL_CLUSTER_CONFIG, STORE_FILE, auto_batch, batch_sizes, job_key,
                                       local_cluster, run_campaign, run_job)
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


def test_local_cluster_housekeeping_and_dashboard():
    """``--workers N``'s cluster: its workers run with LOCAL_CLUSTER_CONFIG (the profiler off, the
    polls slowed), also after the nanny restarts them, and the dashboard address the campaign prints
    serves Dask's real dashboard (bokeh installed), not the page that asks for bokeh."""
    import urllib.request

    import dask

    with local_cluster(1, dashboard_address="127.0.0.1:0", scheduler_port=0) as c, distributed.Client(c) as cl:
        def worker_config(keys=tuple(LOCAL_CLUSTER_CONFIG)):
            return {k: dask.config.get(k) for k in keys}

        (got,) = cl.run(worker_config).values()
        assert got == LOCAL_CLUSTER_CONFIG
        assert dask.config.get("distributed.worker.profile.enabled") is True   # this process is untouched
        cl.restart()
        (got,) = cl.run(worker_config).values()
        assert got == LOCAL_CLUSTER_CONFIG
        with urllib.request.urlopen(cl.dashboard_link, timeout=30) as r:
            page = r.read().decode()
        assert r.status == 200 and "needs bokeh" not in page and "Dask" in page


def test_documented_dask_settings_are_the_local_clusters():
    """docs/campaigns.md's YAML for an external cluster holds exactly LOCAL_CLUSTER_CONFIG, and each
    key is one of distributed's own settings (a misspelt key would be ignored silently by Dask)."""
    import dask
    import yaml

    with open(os.path.join(os.path.dirname(__file__), "..", "docs", "campaigns.md")) as fh:
        doc = yaml.safe_load(fh.read().split("```yaml", 1)[1].split("```", 1)[0])
    flat = {}

    def walk(d, prefix=""):
        for k, v in d.items():
            walk(v, f"{prefix}{k}.") if isinstance(v, dict) else flat.__setitem__(prefix + k, v)

    walk(doc)
    assert flat == LOCAL_CLUSTER_CONFIG
    missing = object()
    assert all(dask.config.get(k, missing) is not missing for k in LOCAL_CLUSTER_CONFIG)


def test_time_left_counts_from_the_first_result():
    """The ETA comes from the rate after the first result: a 3 s cluster start before it does not
    make 2,000 jobs of 40 ms look like hours."""
    from hippo_experiments.campaign import remaining_s

    st = {"computed": 1, "first": None}
    assert remaining_s(st, 3.0, 1999) is None            # the first result: no rate yet
    st["computed"] = 13                                   # the rest of its batch, at once
    assert remaining_s(st, 3.01, 1987) is None           # under a second of window
    st["computed"] = 51
    eta = remaining_s(st, 5.0, 1949)                     # 50 jobs in 2 s: 40 ms each
    assert eta == pytest.approx(1949 * 0.04)


def test_engine_option_errors():
    import argparse

    from hippo_experiments.campaign import add_engine_options, check_engine_options

    ap = argparse.ArgumentParser()
    add_engine_options(ap)

    def err(*argv):
        return check_engine_options(ap.parse_args(list(argv)), "test")

    assert err() is None and err("--processes", "1") is None and err("--workers", "2") is None
    assert "at least 1" in err("--processes", "0") and "at least 1" in err("--workers", "0")
    assert "not both" in err("--workers", "2", "--scheduler", "tcp://127.0.0.1:1")
    assert "local process pool" in err("--processes", "2", "--workers", "2")
    assert "needs --store" in err("--report-only")


@pytest.mark.parametrize("batch", [None, 3])
def test_dask_equals_local_pool_and_serial(cluster, tmp_path, batch):
    sc = _scen()
    serial = [run_job(s)["result"] for s in sc]
    pool = run_campaign(sc, None, progress=False)
    pool1 = run_campaign(sc, None, progress=False, processes=1)
    dask = run_campaign(sc, str(tmp_path), scheduler=cluster.scheduler_address, progress=False, batch=batch)
    assert _strip(dask.results) == _strip(pool.results) == _strip(pool1.results) == _strip(serial)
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
    # the cluster is shared: the worker the last case killed may still be restarting under its nanny
    client.wait_for_workers(2, timeout=120)
    pids = client.run(os.getpid)                       # worker address -> pid
    # jobs of 40 s (about 0.3 s each here): a job the scheduler shows running is still running when the kill lands
    sc = grid([2.0, 3.0, 4.0], [4.0, 6.0], [False], [100.0], ["pd", "passive"], duration=40.0, log_rate_hz=1.0)
    killed = []

    def progress(p):
        if killed or p["done"] < 1:
            return
        busy = [addr for addr, keys in client.processing().items() if keys]
        if busy:                       # a worker with a job running: killed, its job must run again elsewhere
            if busy[0] not in pids:    # a worker that joined since (restarted by its nanny)
                pids.update(client.run(os.getpid))
            os.kill(pids[busy[0]], signal.SIGKILL)
            killed.append(busy[0])

    try:
        res = run_campaign(sc, str(tmp_path), scheduler=cluster.scheduler_address, progress=progress, batch=batch)
    finally:
        client.close()
    assert killed, "no worker was seen busy after the first result"
    assert res.summary["failed"] == 0 and res.summary["done"] == len(sc)
    assert res.summary["retried"] >= 1     # the killed worker's running job ran again elsewhere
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


# ---- issue 12 remainder: Ctrl-C, retrying stored failures, an external scheduler ------------------

import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402


def _wait_for(pred, timeout, what, proc=None):
    """Poll ``pred`` until it is true (no fixed sleeps: short polls up to a deadline)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        v = pred()
        if v:
            return v
        if proc is not None and proc.poll() is not None:
            raise AssertionError(f"{what}: the process ended early (rc {proc.returncode}): "
                                 f"{proc.stderr.read() if proc.stderr else ''}")
        time.sleep(0.05)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def _n_lines(path):
    try:
        with open(path) as fh:
            return sum(1 for l in fh if l.strip())
    except FileNotFoundError:
        return 0


def _slow_sweep(out):
    # 8 jobs of 300 s at 1 kHz (about 1 s each; 60 s runs take about 0.2 s now): the SIGINT, sent after the
    # second stored run, lands mid-campaign with seconds to spare
    return [sys.executable, "-m", "hippo_experiments.sweep", "--ax", "2,3", "--ay", "4,6", "--law", "pd,passive",
            "--disturbance", "off",
            "--rate", "1000", "--duration", "300", "--out", str(out)]


@pytest.mark.parametrize("engine", [[], ["--workers", "2"]], ids=["pool", "dask"])
def test_ctrl_c_keeps_the_finished_runs_and_a_rerun_computes_the_rest(tmp_path, engine):
    cmd = _slow_sweep(tmp_path) + engine
    store = tmp_path / "store" / STORE_FILE
    # a new session: SIGINT goes to the whole process group as a terminal's Ctrl-C does (pool workers too).
    # The child must start with SIGINT's default disposition: a test run started in the background of a
    # non-interactive shell (``cmd &``) inherits SIGINT ignored, which exec passes on, and the campaign
    # then rightly ignores the signal. A handled signal is reset to the default on exec.
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    finally:
        signal.signal(signal.SIGINT, old)
    try:
        _wait_for(lambda: _n_lines(store) >= 2, 180, "two finished runs in the store", proc)
        os.killpg(proc.pid, signal.SIGINT)
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=30)
    assert proc.returncode == 130, err
    assert "interrupted (Ctrl-C)" in err and "Traceback" not in err
    recs = _lines(tmp_path / "store")
    n = len(recs)
    assert 2 <= n < 8, err                                    # mid-campaign
    assert len({r["key"] for r in recs}) == n and all("result" in r for r in recs)
    again = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    assert f"{8 - n} done, 0 failed, 0 retried, {n} skipped" in again.stderr
    keys = [r["key"] for r in _lines(tmp_path / "store")]
    assert len(keys) == 8 == len(set(keys))


def test_stored_failures_are_kept_unless_retry_failed(tmp_path, monkeypatch):
    import hippo_experiments.sweep as sweep_mod

    flag = tmp_path / "fail-now"
    flag.write_text("")
    real = sweep_mod._job

    def flaky(s):  # a transient fault of the passive runs while the flag file exists (forked workers see it)
        if s.law == "passive" and os.path.exists(flag):
            raise RuntimeError("transient fault")
        return real(s)

    monkeypatch.setattr(sweep_mod, "_job", flaky)
    sc = _scen(2)                                            # 2 pd + 2 passive
    store = str(tmp_path / "store")
    first = run_campaign(sc, store, progress=False)
    assert first.summary["failed"] == 2 and first.summary["done"] == 2
    flag.unlink()
    kept = run_campaign(sc, store, progress=False)           # default: a stored failure is not run again
    assert kept.summary["skipped"] == 4 and kept.summary["skipped_failed"] == 2 and kept.summary["done"] == 0
    assert len(kept.errors) == 2
    retried = run_campaign(sc, store, progress=False, retry_failed=True)
    sm = retried.summary
    assert sm["retried_failed"] == 2 and sm["done"] == 2 and sm["failed"] == 0 and sm["skipped"] == 2
    assert not retried.errors and all(r is not None for r in retried.results)
    recs = _lines(store)
    assert len(recs) == 4 and len({r["key"] for r in recs}) == 4   # still each key once
    again = [r for r in recs if "previous_error" in r]
    assert len(again) == 2 and all("transient fault" in r["previous_error"] and "result" in r for r in again)
    serial = [real(s) for s in sc]
    assert _strip(retried.results) == _strip(serial)


def test_summary_line_counts_done_failed_retried(tmp_path):
    bad = tmp_path / "missing.yaml"
    base = [sys.executable, "-m", "hippo_experiments.sweep", "--ax", "2", "--ay", "4", "--disturbance", "off",
            "--law", "pd", "--duration", "1", "--out", str(tmp_path)]
    ok = subprocess.run(base, capture_output=True, text=True, timeout=120)
    assert ok.returncode == 0 and "1 done, 0 failed, 0 retried, 0 skipped" in ok.stderr
    from hippo_experiments.campaign import Store, from_store

    sc = _scen(1)[:1]
    bad_s = dataclasses.replace(sc[0], plant_vehicle_file=str(bad))
    res = run_campaign(sc + [bad_s], str(tmp_path / "s2"), progress=False)
    assert res.summary["done"] == 1 and res.summary["failed"] == 1
    rep = from_store(sc + [bad_s, dataclasses.replace(sc[0], seed=7)], str(tmp_path / "s2"))
    assert rep.summary["missing"] == 1 and rep.summary["skipped_failed"] == 1 and rep.results[0] is not None
    assert len(Store(str(tmp_path / "s2")).records) == 2


@pytest.fixture
def external_cluster(tmp_path):
    """A scheduler and two workers started as separate processes (as on a cluster's nodes), TCP on localhost."""
    sched_file = tmp_path / "scheduler.json"
    procs = []
    log = open(tmp_path / "dask.log", "w")
    try:
        procs.append(subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                                       "--port", "0", "--no-dashboard", "--scheduler-file", str(sched_file),
                                       "--idle-timeout", "300"], stdout=log, stderr=log))
        _wait_for(lambda: sched_file.exists() and sched_file.stat().st_size > 0, 60, "the scheduler file", procs[0])
        addr = _wait_for(lambda: json.loads(sched_file.read_text()).get("address"), 10, "the scheduler address")
        assert addr.startswith("tcp://127.0.0.1:")
        for _ in range(2):
            procs.append(subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", addr, "--nthreads", "1",
                                           "--no-dashboard", "--death-timeout", "60", "--host", "127.0.0.1"],
                                          stdout=log, stderr=log))
        with distributed.Client(addr, timeout=30) as client:
            client.wait_for_workers(2, timeout=90)
        yield addr
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in reversed(procs):
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=10)
        log.close()


def test_external_scheduler_and_workers_equal_the_local_pool(external_cluster, tmp_path):
    cmd = [sys.executable, "-m", "hippo_experiments.sweep", "--ax", "2,3", "--ay", "4", "--disturbance", "both",
           "--duration", "2", "--json", "--out", str(tmp_path)]
    out = subprocess.run(cmd + ["--scheduler", external_cluster], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    got = [json.loads(l) for l in out.stdout.splitlines() if l.strip()]
    from hippo_experiments.sweep import grid as g

    sc = g([2.0, 3.0], [4.0], [False, True], [100.0], ["pd", "passive", "concave_passive"], duration=2.0,
           log_rate_hz=1.0)
    pool = run_campaign(sc, None, progress=False)
    assert len(got) == len(sc) == 12
    assert _strip(got) == _strip(pool.results)
    assert len(_lines(tmp_path / "store")) == 12
