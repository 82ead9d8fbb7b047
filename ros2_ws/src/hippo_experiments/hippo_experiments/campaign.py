"""Campaigns: many headless runs on Dask distributed (or the local process pool), resumable.

``run_campaign(scenarios, store_dir)`` runs each ``Scenario`` as one job (``sweep._job``) on an existing
Dask cluster (``scheduler``), a ``LocalCluster`` it starts (``workers``) or the local process pool; every
job is stored under the sha256 of its scenario and the code version in ``store_dir/results.jsonl``, so a
rerun computes only what is missing; ``from_store`` reports from the store alone; ``add_engine_options``
and ``run_or_report`` are the command lines' shared part. Engines, store, batches and faults in detail:
docs/modules.md#hippo_experimentscampaign.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import sys
import time
import traceback
from typing import Callable, Dict, List, Optional, Sequence, Union

from .headless import Scenario

STORE_FILE = "results.jsonl"
INTERRUPTED_EXIT = 130           # exit code of the command lines after Ctrl-C (128 + SIGINT)
RETRIES = 2
BATCH_TARGET_S = 0.5             # estimated work per Dask task, automatic batch size
BATCH_MIN_TASKS_PER_WORKER = 4   # ... but at least this many tasks per worker thread

# Dask settings of the local cluster that ``workers=N`` starts (the nanny hands them to its worker).
# A campaign's tasks are long, pure-CPU and few, so Dask's periodic housekeeping is turned down: on a
# machine whose every core runs a worker, its CPU is taken from the jobs (bench/campaign_bench.py).
# An external cluster (``scheduler=``) keeps its own configuration; docs/campaigns.md gives these
# settings as a YAML file for it.
LOCAL_CLUSTER_CONFIG = {
    "distributed.worker.profile.enabled": False,          # the statistical profiler samples every 10 ms
    "distributed.admin.tick.interval": "500ms",           # event-loop watchdog, 20 ms by default
    "distributed.worker.memory.monitor-interval": "1s",   # the nanny's memory poll, 100 ms by default
    "distributed.admin.system-monitor.interval": "2s",    # dashboard's system plots, 500 ms by default
    "distributed.scheduler.work-stealing": False,         # queued tasks wait on the scheduler: nothing to steal
    "distributed.scheduler.active-memory-manager.start": False,  # results are small and released at once
}


# ---- keys ------------------------------------------------------------------------------------

_code_version: Optional[str] = None


def code_version() -> str:
    """Digest of what computes a result: the sources of hippo_core, of the headless runner
    (hippo_experiments/headless.py: a job is ``headless.run(...).summary()``) and hippo_core's data
    files. Reports, plots and the campaign machinery are not in it, so changing them keeps the store."""
    global _code_version
    if _code_version is None:
        import importlib.util

        from hippo_core._jit import _package_digest

        from . import headless

        h = hashlib.sha256()
        h.update(b"hippo_core\0" + _package_digest("hippo_core").encode())
        with open(headless.__file__, "rb") as fh:
            h.update(b"headless.py\0" + fh.read())
        spec = importlib.util.find_spec("hippo_core")
        for d in spec.submodule_search_locations or []:
            data = os.path.join(d, "data")
            if os.path.isdir(data):
                for name in sorted(os.listdir(data)):
                    p = os.path.join(data, name)
                    if os.path.isfile(p):
                        with open(p, "rb") as fh:
                            h.update(name.encode() + b"\0" + fh.read())
        _code_version = h.hexdigest()[:16]
    return _code_version


def scenario_dict(s: Scenario) -> dict:
    """The complete scenario as plain JSON data (nested dataclasses become dicts, tuples lists)."""
    return json.loads(json.dumps(dataclasses.asdict(s), sort_keys=True))


def job_key(s: Scenario, version: Optional[str] = None) -> str:
    """sha256 of the complete scenario, the code version and (if any) the vehicle files' bytes."""
    from hippo_core.params import vehicle_path

    payload = {"scenario": scenario_dict(s), "code": version if version is not None else code_version()}
    for key, spec in (("plant_vehicle_sha256", s.plant_vehicle_file), ("vehicle_sha256", s.vehicle_file)):
        if spec:
            try:
                with open(vehicle_path(spec), "rb") as fh:
                    payload[key] = hashlib.sha256(fh.read()).hexdigest()
            except OSError:
                pass
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()


# ---- the job ---------------------------------------------------------------------------------

def run_job(s: Scenario) -> dict:
    """One job on a worker: ``{"result": ...}`` or ``{"error": traceback}`` (the science never raises
    out of here, so Dask's retries are spent on lost workers only)."""
    from .sweep import _job

    try:
        return {"result": json.loads(json.dumps(_job(s)))}
    except Exception:  # noqa: BLE001 - any failure of the run is the job's result
        return {"error": traceback.format_exc(limit=20)}


def run_batch(batch: Sequence[Scenario]) -> List[dict]:
    """A batch of jobs on a worker: ``run_job`` of each, in order (a failing one fails only itself)."""
    return [run_job(s) for s in batch]


def estimated_cost_s(s: Scenario) -> float:
    """A rough estimate of one run's wall time (for batch sizing only): sampled mode ~4 us per control
    period (a 100 s run at 100 Hz: ~40 ms), paper mode ~1 us per ode3 step."""
    try:
        if s.mode == "sampled":
            return 4e-6 * s.duration * s.rate_hz
        return 1e-6 * s.duration / s.step
    except Exception:  # noqa: BLE001 - an estimate only
        return 0.05


def auto_batch(scenarios: Sequence[Scenario], n_workers: int, target_s: float = BATCH_TARGET_S,
               min_tasks_per_worker: int = BATCH_MIN_TASKS_PER_WORKER) -> int:
    """Batch size: enough scenarios for ``target_s`` of estimated work per task, but no more than
    keeps ``min_tasks_per_worker`` tasks for each of ``n_workers`` worker threads."""
    n = len(scenarios)
    if n == 0:
        return 1
    mean = max(sum(estimated_cost_s(s) for s in scenarios) / n, 1e-6)
    by_time = max(1, math.ceil(target_s / mean))
    by_balance = max(1, n // (max(1, n_workers) * max(1, min_tasks_per_worker)))
    return max(1, min(by_time, by_balance))


_warmed = False


def batch_sizes(n: int, n_workers: int, cap: int) -> List[int]:
    """Sizes of the batches for ``n`` scenarios: ``cap`` while plenty remain, then shrinking (about
    half of what each worker has left) down to single scenarios, so the workers finish together
    (one worker: ``cap`` throughout, there is nothing to balance)."""
    w = max(1, n_workers)
    cap = max(1, cap)
    sizes = []
    left = n
    while left > 0:
        b = min(cap, left) if w == 1 else max(1, min(cap, -(-left // (2 * w)), left))
        sizes.append(b)
        left -= b
    return sizes


def _warm() -> None:
    """Compile / load the kernels once per worker process (a warm worker costs no tiny runs again)."""
    global _warmed
    if not _warmed:
        from .headless import warm_up

        warm_up()
        _warmed = True


# ---- the store -------------------------------------------------------------------------------

class Store:
    """``results.jsonl`` in ``store_dir``: one record per key, appended and fsync'd."""

    def __init__(self, store_dir: str, fresh: bool = False):
        self.dir = store_dir
        os.makedirs(store_dir, exist_ok=True)
        self.path = os.path.join(store_dir, STORE_FILE)
        if fresh and os.path.exists(self.path):
            os.replace(self.path, self.path + f".{time.strftime('%Y%m%d-%H%M%S')}.bak")
        self.records: Dict[str, dict] = {}
        self._fh = None
        if os.path.exists(self.path):
            with open(self.path, "rb") as fh:
                raw = fh.read()
            for line in raw.splitlines():
                try:
                    rec = json.loads(line)
                except ValueError:
                    continue  # a line cut short by a crash mid-write
                if isinstance(rec, dict) and "key" in rec:
                    self.records.setdefault(rec["key"], rec)
            if raw and not raw.endswith(b"\n"):
                with open(self.path, "ab") as fh:  # the next record starts on its own line
                    fh.write(b"\n")

    def __contains__(self, key: str) -> bool:
        return key in self.records

    def get(self, key: str) -> Optional[dict]:
        return self.records.get(key)

    def put(self, rec: dict) -> bool:
        """Append ``rec`` unless its key is already stored (then False)."""
        if rec["key"] in self.records:
            return False
        if self._fh is None:
            self._fh = open(self.path, "a")
        self._fh.write(json.dumps(rec, sort_keys=True) + "\n")
        self._fh.flush()
        os.fsync(self._fh.fileno())
        self.records[rec["key"]] = rec
        return True

    def drop(self, keys) -> int:
        """Remove the records of ``keys`` (``--retry-failed``): the file is rewritten without them
        (a temporary file, fsync'd, then renamed over the store), so it still holds every key once."""
        keys = set(keys) & set(self.records)
        if not keys:
            return 0
        self.close()
        for k in keys:
            del self.records[k]
        tmp = self.path + ".tmp"
        with open(tmp, "w") as fh:
            for rec in self.records.values():
                fh.write(json.dumps(rec, sort_keys=True) + "\n")
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, self.path)
        return len(keys)

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None


# ---- progress --------------------------------------------------------------------------------

def _fmt_s(s: float) -> str:
    return f"{s:.0f} s" if s < 120 else f"{s / 60:.1f} min"


def stderr_progress(prefix: str = "[campaign]", every: float = 2.0) -> Callable[[dict], None]:
    """A progress printer: ``done/total``, failures, skipped, elapsed and ETA, at most every ``every`` s."""
    last = [0.0]

    def show(p: dict) -> None:
        now = time.perf_counter()
        if now - last[0] < every and p["done"] < p["total"]:
            return
        last[0] = now
        eta = "" if p["eta"] is None else f", ETA {_fmt_s(p['eta'])}"
        print(f"{prefix} {p['done']}/{p['total']} runs, {p['failed']} failed"
              + (f", {p['skipped']} from the store" if p["skipped"] else "")
              + f" ({p['elapsed']:.1f} s{eta})", file=sys.stderr, flush=True)

    return show


# ---- the campaign ----------------------------------------------------------------------------

@dataclasses.dataclass
class CampaignResult:
    results: List[Optional[dict]]      # in the order of the scenarios; None where the job failed
    errors: Dict[int, str]             # index -> error text of the failed jobs
    keys: List[str]
    summary: dict                      # total, done, failed, retried (by Dask after a lost worker),
    #                                    retried_failed (stored failures run again), skipped,
    #                                    skipped_failed, missing, interrupted, elapsed_s
    dashboard_link: Optional[str] = None


def remaining_s(state: dict, elapsed: float, left: int, min_window_s: float = 1.0) -> Optional[float]:
    """Estimated seconds left: the rate since the first finished job (so a cluster's start and the
    workers' warm-up do not count as work: with them, the first result of a 2,000-job campaign
    promised two hours), over at least ``min_window_s`` (batches arrive together); None before.
    ``state["first"]`` holds (elapsed, computed) at the first finished job."""
    if state.get("first") is None:
        state["first"] = (elapsed, state["computed"])
        return None
    t1, n1 = state["first"]
    if elapsed - t1 < min_window_s or state["computed"] <= n1:
        return None
    return (elapsed - t1) / (state["computed"] - n1) * left


def _engine_error(exc: BaseException) -> str:
    return f"engine: {type(exc).__name__}: {exc}"


def run_campaign(scenarios: Sequence[Scenario], store_dir: Optional[str] = None, scheduler: Optional[str] = None,
                 workers: Optional[int] = None, progress: Union[bool, Callable[[dict], None], None] = True,
                 fresh: bool = False, retries: int = RETRIES, batch: Optional[int] = None,
                 retry_failed: bool = False, processes: Optional[int] = None) -> CampaignResult:
    """Run every scenario once (skipping keys already in ``store_dir``); see the module docstring.

    ``retry_failed``: jobs stored as failed are run again (their old records are dropped from the
    store first, the new record keeps the old error as ``previous_error``); by default a stored
    failure is reported as failed again without running (a failing scenario fails again on the same
    code, and changed code gives new keys anyway). ``scheduler`` may also be a ``distributed``
    cluster object (``LocalCluster``, a dask-jobqueue ``SLURMCluster``, ...): its
    ``scheduler_address`` is used. ``processes``: the local pool's size (default: every core)."""
    scenarios = list(scenarios)
    for s in scenarios:
        s.validate()
    if scheduler is not None and not isinstance(scheduler, str):
        scheduler = scheduler.scheduler_address   # a cluster object
    t0 = time.perf_counter()
    version = code_version()
    keys = [job_key(s, version) for s in scenarios]
    store = Store(store_dir, fresh=fresh) if store_dir else None
    show = stderr_progress() if progress is True else (progress or None)

    previous_errors: Dict[str, str] = {}
    if store is not None and retry_failed:
        for k in set(keys):
            rec = store.get(k)
            if rec is not None and "error" in rec:
                previous_errors[k] = rec["error"]
        store.drop(previous_errors)

    todo: Dict[str, Scenario] = {}
    skipped = set()
    for k, s in zip(keys, scenarios):
        if store is not None and k in store:
            skipped.add(k)
        else:
            todo.setdefault(k, s)
    recs: Dict[str, dict] = {k: store.get(k) for k in skipped}
    engine_errors: Dict[str, str] = {}
    unique_total = len(set(keys))
    state = {"done": 0, "failed": 0, "retried": 0, "computed": 0, "retried_failed": 0, "first": None}
    interrupted = False
    link = None

    def finished(k: str, out: dict, attempts: int, persist: bool = True) -> None:
        rec = {"key": k, "scenario": scenario_dict(todo[k]), "attempts": attempts, "code": version}
        if k in previous_errors:
            rec["previous_error"] = previous_errors[k]
            state["retried_failed"] += 1
        if "result" in out:
            rec["result"] = out["result"]
        else:
            rec["error"] = out["error"]
            state["failed"] += 1
        state["done"] += 1
        state["computed"] += 1
        if attempts > 1:
            state["retried"] += 1
        if persist:
            recs[k] = rec
            if store is not None:
                store.put(rec)
        else:
            engine_errors[k] = out["error"]
        if show:
            el = time.perf_counter() - t0
            left = len(todo) - state["computed"]
            eta = remaining_s(state, el, left)
            show({"done": state["done"] + len(skipped), "total": unique_total, "failed": state["failed"],
                  "skipped": len(skipped), "elapsed": el, "eta": eta})

    try:
        if todo and (scheduler or workers):
            link = _run_dask(todo, scheduler, workers, retries, finished, batch)
        elif todo:
            _run_pool(todo, finished, processes)
    except KeyboardInterrupt:
        interrupted = True
        print("[campaign] interrupted: keeping the finished runs", file=sys.stderr, flush=True)
    finally:
        if store is not None:
            store.close()

    results: List[Optional[dict]] = []
    errors: Dict[int, str] = {}
    for i, k in enumerate(keys):
        rec = recs.get(k)
        if rec is not None and "result" in rec:
            results.append(rec["result"])
        else:
            results.append(None)
            if rec is not None or k in engine_errors:
                errors[i] = rec["error"] if rec is not None else engine_errors[k]
    summary = {"total": unique_total, "done": state["computed"] - state["failed"], "failed": state["failed"],
               "retried": state["retried"], "retried_failed": state["retried_failed"], "skipped": len(skipped),
               "skipped_failed": sum(1 for k in skipped if "error" in recs[k]),
               "missing": unique_total - len(skipped) - state["computed"], "interrupted": interrupted,
               "elapsed_s": time.perf_counter() - t0}
    return CampaignResult(results, errors, keys, summary, link)


def _run_pool(todo: Dict[str, Scenario], finished, processes: Optional[int] = None) -> None:
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed

    from .headless import warm_up

    warm_up()
    ex = ProcessPoolExecutor(max_workers=min(len(todo), processes or os.cpu_count() or 1),
                             mp_context=mp.get_context("fork"))
    try:
        futs = {ex.submit(run_job, s): k for k, s in todo.items()}
        # as_completed, not a wait(FIRST_COMPLETED) loop: that one walks every pending future on each
        # call, O(n^2) for n jobs, and its CPU comes out of the workers' cores
        for f in as_completed(futs):
            try:
                finished(futs[f], f.result(), 1)
            except Exception as exc:  # noqa: BLE001 - a broken pool: not the job's fault, not stored
                finished(futs[f], {"error": _engine_error(exc)}, 1, persist=False)
        ex.shutdown()
    except BaseException:
        procs = list((getattr(ex, "_processes", None) or {}).values())
        ex.shutdown(wait=False, cancel_futures=True)
        for p in procs:
            p.terminate()
        raise


class _sigint_ignored:
    """SIGINT ignored while child processes start (a Python child started with SIGINT ignored keeps
    ignoring it), so a terminal's Ctrl-C, sent to the whole process group, reaches the campaign's
    process alone, which then cancels the jobs and closes the cluster (no tracebacks of dying nannies)."""

    def __enter__(self):
        import signal
        import threading

        self._old = None
        if threading.current_thread() is threading.main_thread():
            self._old = signal.signal(signal.SIGINT, signal.SIG_IGN)
        return self

    def __exit__(self, *exc):
        import signal

        if self._old is not None:
            signal.signal(signal.SIGINT, self._old)
        return False


def local_cluster(n_workers: int, **kwargs):
    """The ``distributed.LocalCluster`` of ``workers=N``: N single-threaded worker processes (each
    with its nanny), started under ``LOCAL_CLUSTER_CONFIG``; ``kwargs`` go to ``LocalCluster``."""
    import copy

    import dask
    from distributed import LocalCluster

    with dask.config.set(LOCAL_CLUSTER_CONFIG):
        # the nannies get a deep copy: their default is a shallow one of the global configuration,
        # whose nested values this ``with`` restores on leaving, so a restarted worker lost them
        config = copy.deepcopy(dask.config.config)
        return LocalCluster(n_workers=int(n_workers), threads_per_worker=1, processes=True, config=config, **kwargs)


def _run_dask(todo: Dict[str, Scenario], scheduler, workers, retries, finished,
              batch: Optional[int] = None) -> Optional[str]:
    from distributed import Client, as_completed

    cluster = None
    if scheduler:
        client = Client(scheduler)
    else:
        with _sigint_ignored():   # the nanny and worker processes inherit it: Ctrl-C reaches this process only
            cluster = local_cluster(int(workers))
        client = Client(cluster)
    link = None
    try:
        try:  # dashboard_link is a template even without a dashboard: ask the scheduler
            if "dashboard" in (client.scheduler_info().get("services") or {}):
                link = client.dashboard_link
        except Exception:  # noqa: BLE001 - no dashboard (bokeh absent or disabled)
            link = None
        if link:
            print(f"[campaign] Dask dashboard: {link}", file=sys.stderr, flush=True)
        try:
            client.run(_warm)
        except Exception:  # noqa: BLE001 - warming is an optimisation only
            pass
        n_threads = 0
        if batch is None:
            try:
                n_threads = sum(int(w.get("nthreads", 1) or 1)
                                for w in (client.scheduler_info().get("workers") or {}).values())
            except Exception:  # noqa: BLE001
                n_threads = 0
            n_threads = n_threads or int(workers or 1)
            sizes = batch_sizes(len(todo), n_threads, auto_batch(list(todo.values()), n_threads))
        else:
            b = max(1, int(batch))
            sizes = [b] * (len(todo) // b) + ([len(todo) % b] if len(todo) % b else [])
        items = list(todo.items())
        futs = {}
        i = 0
        for b in sizes:  # submitted in order: Dask runs the earlier (larger) batches first
            ks = [k for k, _ in items[i:i + b]]
            name = hashlib.sha256("".join(ks).encode()).hexdigest()
            fut = client.submit(run_batch, [s for _, s in items[i:i + b]], key=f"hippo-batch-{name}",
                                pure=False, retries=retries)
            futs[fut] = ks
            i += b

        def attempts_on_scheduler(dask_scheduler, keys):
            out = {}
            for key in keys:
                ts = dask_scheduler.tasks.get(key)
                if ts is not None:
                    left = ts.retries if ts.retries is not None else retries
                    out[key] = 1 + int(ts.suspicious) + max(0, retries - left)
            return out

        ac = as_completed(list(futs), with_results=False)
        try:
            for group in ac.batches():
                try:
                    att = client.run_on_scheduler(attempts_on_scheduler, keys=[f.key for f in group])
                except Exception:  # noqa: BLE001
                    att = {}
                for f in group:
                    ks = futs[f]
                    n = att.get(f.key, 1)
                    try:
                        outs = f.result()
                        if len(outs) != len(ks):
                            raise RuntimeError(f"batch returned {len(outs)} results for {len(ks)} scenarios")
                    except Exception as exc:  # noqa: BLE001 - a lost batch (KilledWorker, ...): not stored
                        for k in ks:
                            finished(k, {"error": _engine_error(exc)}, n, persist=False)
                    else:
                        for k, out in zip(ks, outs):
                            finished(k, out, n)
                    f.release()
        except BaseException:
            client.cancel(list(futs))
            raise
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return link


# ---- report only, and the command-line glue shared by sweep.sh and robustness.sh ---------------

def from_store(scenarios: Sequence[Scenario], store_dir: str) -> CampaignResult:
    """The ``CampaignResult`` of ``scenarios`` from the store alone (nothing runs): ``results[i]`` is
    None where the job failed (``errors``) or is not in the store (``summary["missing"]``)."""
    scenarios = list(scenarios)
    version = code_version()
    keys = [job_key(s, version) for s in scenarios]
    store = Store(store_dir)
    results: List[Optional[dict]] = []
    errors: Dict[int, str] = {}
    for i, k in enumerate(keys):
        rec = store.get(k)
        results.append(rec["result"] if rec is not None and "result" in rec else None)
        if rec is not None and "error" in rec:
            errors[i] = rec["error"]
    uk = set(keys)
    failed = {k for i, k in enumerate(keys) if i in errors}
    present = {k for k in uk if k in store}
    summary = {"total": len(uk), "done": 0, "failed": 0, "retried": 0, "retried_failed": 0,
               "skipped": len(present), "skipped_failed": len(failed), "missing": len(uk) - len(present),
               "interrupted": False, "elapsed_s": 0.0}
    return CampaignResult(results, errors, keys, summary, None)


def add_engine_options(ap) -> None:
    """The engine and store options of a campaign command line."""
    g = ap.add_argument_group("engine and results store (issue 12)")
    g.add_argument("--scheduler", metavar="tcp://HOST:PORT", default=None,
                   help="run the jobs on this existing Dask cluster (default: the local process pool)")
    g.add_argument("--workers", type=int, metavar="N", default=None,
                   help="start a local Dask cluster of N single-threaded worker processes")
    g.add_argument("--processes", type=int, metavar="N", default=None,
                   help="size of the local process pool (default: every core; without --scheduler/--workers)")
    g.add_argument("--store", metavar="DIR", default=None,
                   help="resumable results store (default: OUT/store with --out, else none); runs already "
                        "in it are not computed again")
    g.add_argument("--fresh", action="store_true", help="ignore (set aside) the store and compute every run")
    g.add_argument("--retry-failed", action="store_true",
                   help="run the jobs stored as failed again (default: report them as failed without running)")
    g.add_argument("--report-only", action="store_true",
                   help="the tables, CSV/JSON and figures from the store without running anything")


def check_engine_options(args, prog: str) -> Optional[str]:
    """An error message for inconsistent engine options (or None); sets ``args.store``."""
    if args.workers is not None and args.workers < 1:
        return "--workers must be at least 1"
    if args.scheduler and args.workers:
        return "give --scheduler or --workers, not both"
    if args.processes is not None:
        if args.processes < 1:
            return "--processes must be at least 1"
        if args.scheduler or args.workers:
            return "--processes sizes the local process pool: it does not go with --scheduler or --workers"
    args.store = args.store or (os.path.join(args.out, "store") if getattr(args, "out", None) else None)
    if args.report_only and not args.store:
        return "--report-only needs --store DIR or --out DIR"
    if args.report_only and (args.fresh or args.retry_failed):
        return "--report-only runs nothing: it does not go with --fresh or --retry-failed"
    return None


def run_or_report(args, scenarios: Sequence[Scenario], prefix: str, progress=True):
    """Run the campaign (or, with ``--report-only``, read it from the store) and print its summary on
    stderr. Returns ``(CampaignResult, exit code)``: 0, 1 if a job failed, ``INTERRUPTED_EXIT`` after
    Ctrl-C (the finished jobs are stored; the report covers them)."""
    scenarios = list(scenarios)
    if args.report_only:
        camp = from_store(scenarios, args.store)
        sm = camp.summary
        n_ok = sum(1 for r in camp.results if r is not None)
        print(f"{prefix} report from {args.store}: {n_ok} of {len(scenarios)} runs"
              + (f", {sm['skipped_failed']} failed" if sm["skipped_failed"] else "")
              + (f", {sm['missing']} not in the store" if sm["missing"] else ""), file=sys.stderr)
        return camp, (1 if camp.errors else 0)
    camp = run_campaign(scenarios, args.store, scheduler=args.scheduler, workers=args.workers, progress=progress,
                        fresh=args.fresh, retry_failed=args.retry_failed,
                        processes=args.processes)
    sm = camp.summary
    print(f"{prefix} {'store ' + args.store if args.store else 'campaign'}: {sm['done']} done, {sm['failed']} failed, "
          f"{sm['retried']} retried, {sm['skipped']} skipped (already in the store)"
          + (f", {sm['retried_failed']} stored failures run again" if sm["retried_failed"] else "")
          + (f", {sm['skipped_failed']} of them failed (--retry-failed runs them again)" if sm["skipped_failed"] else "")
          + (f", {sm['missing']} not run" if sm["missing"] else "")
          + f" in {sm['elapsed_s']:.1f} s", file=sys.stderr)
    for i, err in sorted(camp.errors.items()):
        s = scenarios[i]
        print(f"{prefix} run {s.label()} (a_x {s.ax:g}, a_y {s.ay:g}) failed: {err.strip().splitlines()[-1]}",
              file=sys.stderr)
    if sm["interrupted"]:
        print(f"{prefix} interrupted (Ctrl-C): {sm['done'] + sm['failed']} runs of this session are in the store, "
              f"{sm['missing']} were not run; run the same command again to compute only those. The report "
              f"below has the finished runs only (exit code {INTERRUPTED_EXIT})", file=sys.stderr)
        return camp, INTERRUPTED_EXIT
    return camp, (1 if camp.errors else 0)
