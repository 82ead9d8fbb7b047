"""Benchmark: where one lockstep tick's time goes (one process, all three nodes in one executor).

Runs the paper scenario (C-Passive, 100 Hz) for HIPPO_BENCH_DURATION s of sim time (default 20) under
cProfile and sums the own time of the functions by where they live: the science kernels (controller
step, plant step), the nodes' Python (message conversion, parameters, bookkeeping), rclpy/DDS
(publish, take, executor), and the rest. Prints one JSON object: µs per tick per category, the
real-time factor with and without the profiler, and the top functions.   Run: scripts/bench.sh ticks
"""
import cProfile
import json
import os
import pstats
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tests"))
DURATION = float(os.environ.get("HIPPO_BENCH_DURATION", "20"))


def suite_run(profile=None):
    from ros_harness import Suite

    s = Suite(sim={"duration": DURATION}, ctl={"control_law": "concave_passive"}, probe=False)
    try:
        s.spin_until(lambda: s.sim._started, timeout=60)
        t0 = time.perf_counter()
        if profile:
            profile.enable()
        s.spin_until(lambda: s.sim.done, timeout=3600)
        if profile:
            profile.disable()
        wall = time.perf_counter() - t0
        return s.sim.k, wall
    finally:
        s.close()


def category(path, name):
    if "hippo_core" in path:
        return "science kernels (hippo_core)"
    if "hippo_sim" in path or "hippo_controller" in path or "hippo_ros" in path:
        return "node Python (hippo_sim/hippo_controller/hippo_ros)"
    if "rclpy" in path or "rosidl" in path or "_msg" in path or "nav_msgs" in path or "hippo_msgs" in path \
            or "builtin_interfaces" in path or "rosgraph_msgs" in path or "std_msgs" in path or "geometry_msgs" in path:
        return "rclpy, messages and DDS"
    if path.startswith("~") or path == "~":
        return "builtins (incl. C extensions: rmw take/publish)"
    return "other"


def main():
    suite_run()                                  # warm-up: compile, discovery
    ticks, wall_plain = suite_run()
    prof = cProfile.Profile()
    ticks_p, wall_prof = suite_run(prof)
    st = pstats.Stats(prof)
    cats, tops = {}, []
    for (path, line, name), (cc, nc, tt, ct, callers) in st.stats.items():
        c = category(path, name)
        cats[c] = cats.get(c, 0.0) + tt
        tops.append((tt, f"{os.path.basename(path)}:{line}({name})", c))
    tops.sort(reverse=True)
    total = sum(cats.values())
    out = {"ticks": ticks, "sim_s": DURATION, "rtf_one_process": round(DURATION / wall_plain, 1),
           "us_per_tick": round(wall_plain / ticks * 1e6, 1),
           "profiled_share_us_per_tick": {k: round(v / total * wall_plain / ticks * 1e6, 1) for k, v in
                                          sorted(cats.items(), key=lambda kv: -kv[1])},
           "top_functions": [{"us_per_tick": round(tt / total * wall_plain / ticks * 1e6, 1), "fn": f, "where": c}
                             for tt, f, c in tops[:15]]}
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
