"""Benchmark: how long a node made into a running system waits for its endpoints to match, with the
project's Fast DDS profile (hippo_ros/data/fastdds.xml: a participant announces itself every 0.25 s)
and with Fast DDS's defaults (every 3 s). docs/reliability.md §5.

Two participants (contexts) on a domain of their own, in one process: one holds a node with a
subscription on the whole time; the other makes a new node with a publisher, TRIES times, and the
time from the publisher's creation to ``get_subscription_count() >= 1`` is taken (DDS matches in its
own threads: nothing is spun). Prints one JSON object: per configuration the median, p90 and max wait
and how many tries waited more than 0.5 s.   Run: scripts/bench.sh discovery [--tries N]
"""
import argparse
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PROFILE = os.path.join(ROOT, "ros2_ws", "src", "hippo_ros", "hippo_ros", "data", "fastdds.xml")

TRIAL = """
import json, sys, time
import rclpy
from std_msgs.msg import Empty
tries = int(sys.argv[1])
a, b = rclpy.Context(), rclpy.Context()
rclpy.init(context=a)
rclpy.init(context=b)
listener = rclpy.create_node("listener", context=a)
listener.create_subscription(Empty, "joined", lambda m: None, 10)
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
listener.destroy_node()
a.try_shutdown()
b.try_shutdown()
print(json.dumps(waits))
"""


def trial(profile, tries, domain):
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    env.pop("FASTRTPS_DEFAULT_PROFILES_FILE", None)
    if profile:
        env["FASTRTPS_DEFAULT_PROFILES_FILE"] = profile
    out = subprocess.run([sys.executable, "-c", TRIAL, str(tries)], capture_output=True, text=True, env=env,
                         timeout=60 + 15 * tries)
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
    ap.add_argument("--tries", type=int, default=30, help="new nodes per configuration (default 30)")
    args = ap.parse_args()
    res = {"profile": PROFILE}
    for name, profile, domain in (("hippo profile (0.25 s announcements)", PROFILE, 211),
                                  ("Fast DDS defaults (3 s announcements)", None, 212)):
        res[name] = summary(trial(profile, args.tries, domain))
        print(f"[bench] {name}: {res[name]}", file=sys.stderr, flush=True)
    print(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
