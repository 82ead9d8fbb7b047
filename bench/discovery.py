"""Benchmark: how long a node made into a running participant waits for its endpoints to match, with
the project's Fast DDS profile (hippo_ros/data/fastdds.xml: a participant announces itself every
0.25 s) and with Fast DDS's defaults (every 3 s). docs/reliability.md §5.

Two participants on a domain of their own, in one process (as the test rigs have them) or in two: one
holds a node with a subscription the whole time; the other makes a new node with a publisher, TRIES
times, destroying it after each, and the time from the publisher's creation to
``get_subscription_count() >= 1`` is taken (DDS matches in its own threads: nothing is spun). The
second participant keeps a node of its own throughout ("kept a node") or has none between the tries
("no node left": the test rigs' contexts between runs). Prints one JSON object: per configuration the
median, p90 and max wait and how many tries waited more than 0.5 s.
Run: scripts/bench.sh discovery [--tries N]
"""
import argparse
import json
import os
import subprocess
import sys

from hippo_ros.common import DDS_PROFILE as PROFILE      # the suite's profile, the one the nodes take

LISTENER = """
import time
import rclpy
from std_msgs.msg import Empty
rclpy.init()
listener = rclpy.create_node("listener")
listener.create_subscription(Empty, "joined", lambda m: None, 10)
time.sleep(600)
"""

TRIAL = """
import json, sys, time
import rclpy
from std_msgs.msg import Empty
tries, in_process, keep = int(sys.argv[1]), sys.argv[2] == "1", sys.argv[3] == "1"
b = rclpy.Context()
if in_process:
    a = rclpy.Context()
    rclpy.init(context=a)
    listener = rclpy.create_node("listener", context=a)
    listener.create_subscription(Empty, "joined", lambda m: None, 10)
rclpy.init(context=b)
anchor = rclpy.create_node("anchor", context=b) if keep else None   # a node it keeps throughout
time.sleep(3.0)                                  # the two participants discovered each other
waits = []
for i in range(tries):
    node = rclpy.create_node(f"joiner{i}", context=b)
    t0 = time.monotonic()
    pub = node.create_publisher(Empty, "joined", 10)
    while pub.get_subscription_count() < 1:
        if time.monotonic() - t0 > 10.0:
            break
        time.sleep(0.001)
    waits.append(time.monotonic() - t0)
    node.destroy_node()
    time.sleep(0.2)
if anchor is not None:
    anchor.destroy_node()
b.try_shutdown()
if in_process:
    listener.destroy_node()
    a.try_shutdown()
print(json.dumps(waits))
"""


def trial(profile, tries, domain, in_process, keep):
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    env.pop("FASTRTPS_DEFAULT_PROFILES_FILE", None)
    if profile:
        env["FASTRTPS_DEFAULT_PROFILES_FILE"] = profile
    listener = None if in_process else subprocess.Popen([sys.executable, "-c", LISTENER], env=env)
    try:
        out = subprocess.run([sys.executable, "-c", TRIAL, str(tries), "1" if in_process else "0", "1" if keep else "0"],
                             capture_output=True, text=True, env=env, timeout=60 + 15 * tries)
    finally:
        if listener is not None:
            listener.kill()
            listener.wait()
    if out.returncode != 0:
        sys.exit(f"discovery trial failed: {out.stderr[-2000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def summary(waits):
    w = sorted(waits)
    q = lambda p: w[min(len(w) - 1, int(round(p * (len(w) - 1))))]   # noqa: E731
    return {"tries": len(w), "median_s": round(q(0.5), 3), "p90_s": round(q(0.9), 3), "max_s": round(w[-1], 3),
            "over_0.5_s": sum(x > 0.5 for x in w)}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tries", type=int, default=20, help="new nodes per configuration (default 20)")
    args = ap.parse_args()
    res = {"profile": PROFILE}
    for domain, (where, in_process) in enumerate((("one process", True), ("two processes", False)), start=211):
        for keep in (False, True):
            for prof, profile in (("Fast DDS defaults (3 s announcements)", None), ("hippo profile (0.25 s)", PROFILE)):
                name = f"{where}, {'kept a node' if keep else 'no node left'}, {prof}"
                res[name] = summary(trial(profile, args.tries, domain + 10 * keep, in_process, keep))
                print(f"[bench] {name}: {res[name]}", file=sys.stderr, flush=True)
    print(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
