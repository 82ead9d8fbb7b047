"""Recorder node: every topic of a run into one MCAP file (rosbag2 layout), see ``writer``.

Subscriptions are raw (the CDR bytes rosbag2 stores). Log and publish times are sim time: the
stamp that leads every message of the suite (header.stamp, or Clock.clock); parameter events get
the last recorded /clock time. (So the recorder needs no use_sim_time and its extra /clock callback.) The run's parameters go into MCAP metadata: ``hippo_run`` (what launch.sh passes
in ``run_info``, plus the software version) and ``parameters:/<node>`` (every parameter of the
simulator, controller and reference, fetched through their services at start); ``/parameter_events``
is recorded too, so a law switched mid-run is in the bag.

Start-up handshake: the recorder subscribes to ``motor_torques`` only after its other
subscriptions have matched their publishers; a simulator with ``wait_for_recorder`` starts its
first tick only when ``motor_torques`` has a subscriber, so nothing of tick 0 is missed.

Pace (lockstep): the recorder publishes ``recorder_progress`` (rosgraph_msgs/Clock): the stamp up
to which every per-tick topic has been written. A simulator with ``wait_for_recorder`` publishes tick
k only when that is at least tick k − recorder_window, so a recorder that falls behind (busy cores,
SIGSTOP) slows the run and never loses a message; the bag of a stalled run equals an unstalled one.
Loss accounting (any mode): per topic, the ticks missing between the first and the last stamp
written (at the period of /clock) go into the metadata ``hippo_recording`` at the end and into
``summary_file``; in realtime mode, where the run cannot wait, that is where a loss shows.

SIGINT and SIGTERM finalize the file (summary, index, footer); the file is flushed every
``flush_period`` s, so after a SIGKILL at most about that much is lost.
"""
from __future__ import annotations

import json
import os
import time

import rclpy
from nav_msgs.msg import Odometry, Path
from rcl_interfaces.msg import ParameterEvent
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMsg

from hippo_msgs.msg import ControllerState, MotorCommands, TrajectorySetpoint
from hippo_ros.common import LATCHED, RELIABLE, ParameterSpec, declare_parameters, parameter_value


from . import __version__
from .writer import BagWriter, stamp_ns_from_cdr

# topic (relative unless absolute) → (type, type name, latched)
TOPICS = {
    "odometry": (Odometry, "nav_msgs/msg/Odometry", False),
    "ground_truth/odometry": (Odometry, "nav_msgs/msg/Odometry", False),
    "setpoint": (TrajectorySetpoint, "hippo_msgs/msg/TrajectorySetpoint", False),
    "motor_commands": (MotorCommands, "hippo_msgs/msg/MotorCommands", False),
    "motor_torques": (MotorCommands, "hippo_msgs/msg/MotorCommands", False),
    "controller_state": (ControllerState, "hippo_msgs/msg/ControllerState", False),
    "reference_path": (Path, "nav_msgs/msg/Path", True),
    "/clock": (ClockMsg, "rosgraph_msgs/msg/Clock", False),
    "/parameter_events": (ParameterEvent, "rcl_interfaces/msg/ParameterEvent", False),
}
HANDSHAKE_TOPIC = "motor_torques"
# topics with one message per tick: their stamps make the progress report and the loss count
PROGRESS_TOPICS = ("odometry", "motor_commands", "motor_torques", "controller_state", "/clock")
_NOOP = os.environ.get("HIPPO_RECORDER_NOOP") == "1"    # benchmarking only: receive, write nothing
# deep reader queues: the recorder runs at a lower priority and may lag behind the lockstep for a while
# and transient local: the suite's publishers keep their last 100 messages for a reader that matches late
DEEP = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=20000, reliability=ReliabilityPolicy.RELIABLE,
                  durability=DurabilityPolicy.TRANSIENT_LOCAL)
# /parameter_events is published volatile by rclpy: ask for volatile there
DEEP_VOLATILE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=20000, reliability=ReliabilityPolicy.RELIABLE)
PEERS = ("simulator", "controller", "reference")


class RecorderNode(Node):
    def __init__(self, **kwargs):
        super().__init__("recorder", **kwargs)
        p = declare_parameters(self, [
            ParameterSpec("path", "", "output MCAP file (required)", read_only=True,
                          validate=lambda v: None if v else "'path' must name the output .mcap file"),
            ParameterSpec("flush_period", 0.25, "flush the file this often (bounds the loss after a crash)",
                          low=0.01, high=60.0, unit="s (wall)", read_only=True),
            ParameterSpec("run_info", "{}", "JSON object with the run's settings, stored as MCAP metadata 'hippo_run'",
                          read_only=True, validate=_check_json),
            ParameterSpec("summary_file", "", "write the recording summary (messages and missing ticks per topic, "
                          "JSON) here at the end ('' = none)", read_only=True),
            ParameterSpec("progress_every", 10, "publish recorder_progress after this many ticks of progress",
                          low=1, high=1000, read_only=True),
            ParameterSpec("handshake_timeout", 10.0, "subscribe to motor_torques after this long even if a "
                          "publisher is still missing", low=0.0, high=600.0, unit="s (wall)", read_only=True),
        ])
        path = p["path"]
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
        self.writer = BagWriter(path, flush_period=p["flush_period"])
        info = json.loads(p["run_info"])
        info.update({"software": f"hippo {__version__}", "recorder_started_unix": time.time(),
                     "namespace": self.get_namespace()})
        self.writer.metadata("hippo_run", info)
        self._subs = {}
        self._last_clock_ns = 0
        self._summary_file = p["summary_file"]
        self._progress_every = int(p["progress_every"])
        self._last = {t: None for t in PROGRESS_TOPICS}    # last stamp written per per-tick topic
        self._stamps = {t: set() for t in PROGRESS_TOPICS}
        self._period_ns = None
        self._progress_sent = -1
        self._pub_progress = self.create_publisher(ClockMsg, "recorder_progress", RELIABLE)
        self._resolved_topics = {t: self._resolved(t) for t in TOPICS}
        for topic, (typ, name, latched) in TOPICS.items():
            if topic != HANDSHAKE_TOPIC:
                self._subscribe(topic, typ, name, latched)
        self._handshake_deadline = time.monotonic() + p["handshake_timeout"]
        self._param_clients = {n: AsyncParameterClient(self, n) for n in PEERS}
        self._param_pending = {}
        self._param_names = {}
        self._params_done = set()
        self.create_timer(0.02, self._housekeeping, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f"recording to {path}")

    def _subscribe(self, topic, typ, type_name, latched):
        def cb(data, topic=topic, type_name=type_name):
            self._on_message(topic, type_name, data)
        qos = LATCHED if latched else (DEEP_VOLATILE if topic == "/parameter_events" else DEEP)
        self._subs[topic] = self.create_subscription(typ, topic, cb, qos, raw=True)

    def _resolved(self, topic):
        if topic.startswith("/"):
            return topic
        ns = self.get_namespace().rstrip("/")
        return f"{ns}/{topic}"

    def _on_message(self, topic, type_name, data):
        if self.writer.closed:
            return
        stamp = None if topic == "/parameter_events" else stamp_ns_from_cdr(data)
        if stamp is None:
            stamp = self._last_clock_ns      # parameter events carry their node's clock: use the sim time
        elif topic == "/clock":
            self._last_clock_ns = stamp
        if not _NOOP:
            self.writer.write(self._resolved_topics[topic], type_name, data, stamp)
        if topic in self._last:
            self._track(topic, stamp)

    def _track(self, topic, stamp):
        """Per-tick bookkeeping: stamps written per topic, the tick period, and the progress report."""
        self._stamps[topic].add(stamp)
        prev = self._last[topic]
        if prev is None or stamp > prev:
            if topic == "/clock" and prev is not None and self._period_ns is None:
                self._period_ns = stamp - prev
            self._last[topic] = stamp
        # motor_torques of tick k goes out with the odometry of tick k + 1: count it one period later
        if any(v is None for v in self._last.values()) or self._period_ns is None:
            return
        progress = min(v + (self._period_ns if t == "motor_torques" else 0) for t, v in self._last.items())
        if progress - self._progress_sent >= self._progress_every * self._period_ns:
            self._send_progress(progress)       # (the housekeeping timer sends the rest)

    def _send_progress(self, progress):
        self._progress_sent = progress
        m = ClockMsg()
        m.clock.sec, m.clock.nanosec = int(progress // 1_000_000_000), int(progress % 1_000_000_000)
        self._pub_progress.publish(m)

    def recording_summary(self) -> dict:
        """Messages and missing ticks per per-tick topic (between its first and last stamp)."""
        out = {"period_ns": self._period_ns, "topics": {}}
        for topic, stamps in self._stamps.items():
            missing = None
            if stamps and self._period_ns:
                span = (max(stamps) - min(stamps)) // self._period_ns + 1
                missing = int(span - len(stamps))
            out["topics"][self._resolved_topics[topic]] = {"ticks": len(stamps), "missing_ticks": missing}
        out["missing_ticks"] = sum(v["missing_ticks"] or 0 for v in out["topics"].values())
        return out

    def _housekeeping(self):
        # a lockstep simulator may wait for the last few ticks' report: send any progress not sent yet
        if self._period_ns is not None and all(v is not None for v in self._last.values()):
            progress = min(v + (self._period_ns if t == "motor_torques" else 0) for t, v in self._last.items())
            if progress > self._progress_sent:
                self._send_progress(progress)
        if HANDSHAKE_TOPIC not in self._subs:
            missing = [t for t, s in self._subs.items() if t in ("odometry", "setpoint", "motor_commands",
                                                                 "controller_state", "/clock")
                       and s.get_publisher_count() == 0]
            if not missing or time.monotonic() > self._handshake_deadline:
                if missing:
                    self.get_logger().warning(f"no publisher yet on {', '.join(missing)}; recording anyway")
                typ, name, latched = TOPICS[HANDSHAKE_TOPIC]
                self._subscribe(HANDSHAKE_TOPIC, typ, name, latched)
        for node, client in self._param_clients.items():
            if node in self._params_done or node in self._param_pending:
                continue
            if client.services_are_ready():
                self._param_pending[node] = client.list_parameters()
        for node, fut in list(self._param_pending.items()):
            if not fut.done():
                continue
            res = fut.result()
            if node not in self._param_names and res is not None:      # list answered: now get them
                self._param_names[node] = list(res.result.names)
                self._param_pending[node] = self._param_clients[node].get_parameters(self._param_names[node])
                continue
            del self._param_pending[node]
            self._params_done.add(node)
            if res is None:
                continue
            values = {n: parameter_value(v) for n, v in zip(self._param_names[node], res.values)}
            self.writer.metadata(f"parameters:{self._resolved(node)}", values)

    def destroy_node(self):
        if not self.writer.closed:
            summary = self.recording_summary()
            self.writer.metadata("hippo_recording", {"missing_ticks": summary["missing_ticks"],
                                                     "topics": summary["topics"]})
            self.writer.close()
            self.get_logger().info(f"closed {self.writer.path} ({self.writer.count} messages, "
                                   f"{summary['missing_ticks']} ticks missing)")
            if self._summary_file:
                with open(self._summary_file, "w") as fh:
                    json.dump(summary, fh)
        super().destroy_node()


def _check_json(text):
    try:
        v = json.loads(text)
    except ValueError as exc:
        return f"'run_info' must be a JSON object: {exc}"
    return None if isinstance(v, dict) else "'run_info' must be a JSON object"


def main(args=None):
    """Like ``run_node``, but SIGINT/SIGTERM first drain what is still queued for the recorder (until
    0.3 s pass without a message, at most ``drain_timeout``), then finalize the file: a recorder that
    runs behind the lockstep at its lower priority still writes the run's last ticks."""
    import signal
    import sys

    from rclpy.signals import SignalHandlerOptions

    from hippo_ros.common import make_executor

    stop = {"at": None}

    def on_signal(signum, frame):
        if stop["at"] is None:
            stop["at"] = time.monotonic()

    rclpy.init(args=args if args is not None else sys.argv, signal_handler_options=SignalHandlerOptions.NO)
    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    node, code = None, 0
    try:
        node = RecorderNode()
        ex = make_executor()
        ex.add_node(node)
        last_count, last_change = -1, time.monotonic()
        drain_timeout = 3.0
        while rclpy.ok():
            ex.spin_once(timeout_sec=0.05)
            if stop["at"] is not None:
                now = time.monotonic()
                if node.writer.count != last_count:
                    last_count, last_change = node.writer.count, now
                if now - last_change > 0.3 or now - stop["at"] > drain_timeout:
                    break
    except Exception as exc:  # noqa: BLE001
        print(f"[recorder] error: {exc}", file=sys.stderr, flush=True)
        code = 1
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    raise SystemExit(code)


if __name__ == "__main__":
    main()
