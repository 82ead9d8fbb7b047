"""Benchmark: what a SIGKILL of the recorder costs a bag (the recorder flushes every 0.25 s of wall time).

Records a long lockstep run (launch.sh --record), SIGKILLs the recorder once the .mcap holds a few
chunks, reads the bag back (hippo_bag's reader: the finished chunks of the .mcap without its summary)
and reports the ticks between the last one read and the simulator's last tick, in sim time and in
wall time (at the run's real-time factor). HIPPO_BENCH_REPS repetitions (default 3); one JSON object.
The test (tests/test_bag.py) checks what does not depend on the machine: the bag reads, it has no
gap.   Run: scripts/bench.sh crash
"""
import json
import os
import signal
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tests"))
REPS = int(os.environ.get("HIPPO_BENCH_REPS", "3"))


def once(d):
    from hippo_bag.analysis import load_run
    from launching import launch, stop
    from ros_harness import fresh_domain_id

    bag = os.path.join(d, f"killed{time.monotonic_ns()}")
    mcap = os.path.join(bag, os.path.basename(bag) + "_0.mcap")
    p = launch(ROOT, "--law", "passive", "--duration", "2000", "--record", bag, domain=fresh_domain_id())
    try:
        deadline = time.monotonic() + 120
        while not (os.path.isfile(mcap) and os.path.getsize(mcap) > 300_000):
            if time.monotonic() > deadline or p.poll() is not None:
                raise RuntimeError("the recording did not get going")
            time.sleep(0.05)
        pid = int(subprocess.run(["pgrep", "-f", f"path:={bag}"], capture_output=True, text=True).stdout.split()[0])
        os.kill(pid, signal.SIGKILL)
        out, _ = p.communicate(timeout=60)
    finally:
        stop(p)
    summ = json.loads(out.strip().splitlines()[-1])
    run_ = load_run(bag)
    lost_sim = summ["sim_time_s"] - float(run_.t[-1])
    return {"lost_sim_s": round(lost_sim, 3), "rtf": summ["real_time_factor"],
            "lost_wall_s": round(lost_sim / summ["real_time_factor"], 3)}


def main():
    with tempfile.TemporaryDirectory() as d:
        reps = [once(d) for _ in range(REPS)]
    print(json.dumps({"reps": reps, "lost_wall_s_max": max(r["lost_wall_s"] for r in reps),
                      "flush_period_s": 0.25}, indent=1))


if __name__ == "__main__":
    main()
