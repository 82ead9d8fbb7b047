"""Benchmark: what the live node (scripts/launch.sh --live, hippo_viewer.live_node) costs the lockstep.

The issue's scenario (C-Passive, disturbance on, 100 s of sim time at 100 Hz, lockstep: as fast as the
nodes answer) in three variants, interleaved (HIPPO_BENCH_PAIRS rounds, default 3) so that drifts of the
machine's load hit all alike: plain; ``--live`` with no client (the node listens and advertises, subscribes
nothing); ``--live`` with a WebSocket client subscribed to every channel from the moment the node listens
(tornado's client in this process, draining: the node forwards every message, the suite's lazy publishers
publish). Reported: each variant's real-time factors (median, min, max), the client's message count and
the share of the run's ticks it saw (it connects once the node listens, a second or two into the run),
and the live node's own CPU time against the run's wall time (from its log line at the end).
No browser: Studio's own CPU is another matter (docs/viewer.md).

Run: scripts/bench.sh live [--json FILE]
"""
import argparse
import asyncio
import json
import os
import re
import socket
import sys
import threading
import time

import numpy as np

from ros_rtf import DURATION, PAIRS, ROOT, SCENARIO, calibration, report, separate, summary


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


async def _drain(port, stats, deadline):
    from tornado.websocket import websocket_connect

    while True:                                   # until the node listens
        try:
            c = await websocket_connect(f"ws://127.0.0.1:{port}", subprotocols=["foxglove.websocket.v1"])
            break
        except OSError:
            if time.monotonic() > deadline:
                return
            await asyncio.sleep(0.05)
    stats["connected_wall"] = time.monotonic()
    subs, odometry = 0, None
    while True:
        m = await c.read_message()
        if m is None:
            return
        if isinstance(m, str):
            d = json.loads(m)
            if d["op"] == "advertise":
                c.write_message(json.dumps({"op": "subscribe", "subscriptions": [
                    {"id": subs + i + 1, "channelId": ch["id"]} for i, ch in enumerate(d["channels"])]}))
                odometry = next((subs + i + 1 for i, ch in enumerate(d["channels"]) if ch["topic"] == "/odometry"),
                                odometry)
                subs += len(d["channels"])
        elif m[0] == 1:
            stats["messages"] += 1
            if odometry is not None and m[1:5] == odometry.to_bytes(4, "little"):
                stats["odometry"] += 1


def live(root, client):
    port = _free_port()
    stats = {"messages": 0, "odometry": 0}
    th = None
    if client:
        th = threading.Thread(target=lambda: asyncio.run(_drain(port, stats, time.monotonic() + 120)), daemon=True)
        th.start()
    run = separate(root, extra=["--live", str(port)], full=True)
    if th is not None:
        th.join(timeout=30)
    with open(os.path.join(run["run_dir"], "live.log")) as fh:    # the node's own account at its end
        m = re.search(r"forwarded (\d+) messages .*; CPU ([0-9.]+) s", fh.read())
    stats.update(node_forwarded=int(m.group(1)), node_cpu_s=float(m.group(2)), wall_s=run["wall_time_s"])
    return run["real_time_factor"], stats


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--root", default=ROOT, help="the checkout to measure (default: this one)")
    ap.add_argument("--json", metavar="FILE", help="also write the result here")
    args = ap.parse_args()
    root = os.path.abspath(args.root)
    res = {"root": root, "duration_s": DURATION, "scenario": " ".join(SCENARIO), "calibration_s": calibration(),
           "load_before": os.getloadavg()}
    plain, idle, watched, seen, msgs, cpu = [], [], [], [], [], {"no_client": [], "client": []}
    for i in range(PAIRS):
        plain.append(separate(root))
        rtf, st = live(root, client=False)
        idle.append(rtf)
        cpu["no_client"].append((st["node_cpu_s"], st["wall_s"]))
        rtf, st = live(root, client=True)
        cpu["client"].append((st["node_cpu_s"], st["wall_s"]))
        watched.append(rtf)
        seen.append(st["odometry"] / (DURATION * 100 + 1))
        msgs.append(st["messages"])
        print(f"[bench] round {i + 1}/{PAIRS}: plain {plain[-1]}x, --live {idle[-1]}x, --live watched {rtf}x "
              f"({st['messages']} messages, {seen[-1]:.0%} of the odometry)", file=sys.stderr, flush=True)
    res.update(plain=summary(plain), live_no_client=summary(idle), live_client=summary(watched),
               client_messages=msgs, client_share_of_ticks=[round(s, 3) for s in seen],
               live_node_cpu_s_and_wall_s=cpu,
               load_after=os.getloadavg())
    res["cost_no_client"] = round(1 - float(np.median(idle)) / float(np.median(plain)), 3)
    res["cost_client"] = round(1 - float(np.median(watched)) / float(np.median(plain)), 3)
    report(res, args.json)


if __name__ == "__main__":
    main()
