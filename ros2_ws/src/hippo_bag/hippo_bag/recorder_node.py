"""Recorder node: every topic of a run into one bag directory (rosbag2's layout: ``metadata.yaml`` +
``<name>_0.mcap``, as ``ros2 bag record -s mcap`` writes it), see ``writer`` and ``rosbag2``.

Topics, parameters, modes and formats in full: docs/modules.md#recorder-node.
"""
from __future__ import annotations

import json
import os
import time

import rclpy
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped, Vector3Stamped, WrenchStamped
from nav_msgs.msg import Odometry, Path
from rcl_interfaces.msg import ParameterEvent
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import FluidPressure, Imu
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import Marker, MarkerArray

from hippo_msgs.msg import ControllerState, MotorCommands, SensorTick, TrajectorySetpoint

try:        # the HippoCampus stack's messages (the real package or the vendored stand-in; docs/hippocampus.md §8)
    from hippo_control_msgs.msg import ActuatorControls, ActuatorSetpoint
except ImportError:         # pragma: no cover - an install without it records the suite's own topics
    ActuatorControls = ActuatorSetpoint = None
from hippo_ros.cdr import ClockWriter
from hippo_ros.common import LATCHED, RELIABLE, ParameterSpec, declare_parameters, parameter_value


from . import __version__
from . import rosbag2
from .writer import BagWriter, stamp_ns_from_cdr

# topic (relative unless absolute) → (type, type name, the subscription's QoS: "deep" (reliable, transient
# local: the suite's per-tick publishers keep their last 100 messages for a reader that matches late),
# "latched" (reliable, transient local, depth 1), "volatile" (reliable, volatile: compatible with a
# reliable publisher of either durability) or "adaptive" (as rosbag2 does: subscribed once the topic's
# publishers are known, transient local when every one of them offers it, else volatile; best effort
# when one of them offers only that). A writer counts a new reader only some 50-150 ms after the reader
# sees the writer (docs/reliability.md §3): what it publishes meanwhile reaches a volatile reader never,
# a transient-local one from the writer's history.)
TOPICS = {
    "odometry": (Odometry, "nav_msgs/msg/Odometry", "deep"),
    "ground_truth/odometry": (Odometry, "nav_msgs/msg/Odometry", "deep"),
    "setpoint": (TrajectorySetpoint, "hippo_msgs/msg/TrajectorySetpoint", "deep"),
    "motor_commands": (MotorCommands, "hippo_msgs/msg/MotorCommands", "deep"),
    "motor_torques": (MotorCommands, "hippo_msgs/msg/MotorCommands", "deep"),
    "controller_state": (ControllerState, "hippo_msgs/msg/ControllerState", "deep"),
    "reference_path": (Path, "nav_msgs/msg/Path", "latched"),
    # a Path received at run time (trajectory 'path', docs/trajectories.md §2): a planner's, volatile or
    # latched, so adaptive; logged at its header stamp (the mission's start), it lets the analysis rebuild
    # the trajectory from the bag
    "path": (Path, "nav_msgs/msg/Path", "adaptive"),
    "/clock": (ClockMsg, "rosgraph_msgs/msg/Clock", "deep"),
    # the vehicle's senses (a sensing other than ideal, docs/sensing.md §5); a fix is logged at its stamp,
    # the time it was taken
    "imu": (Imu, "sensor_msgs/msg/Imu", "deep"),
    "pressure": (FluidPressure, "sensor_msgs/msg/FluidPressure", "deep"),
    "vision_pose": (PoseWithCovarianceStamped, "geometry_msgs/msg/PoseWithCovarianceStamped", "deep"),
    "sensor_tick": (SensorTick, "hippo_msgs/msg/SensorTick", "deep"),
    # the water (docs/currents.md): the simulator's current (the truth) and the estimator's v̂_c, which a
    # controller with the estimator's current state takes into its model each tick (§3)
    "current": (Vector3Stamped, "geometry_msgs/msg/Vector3Stamped", "deep"),
    "estimated_current": (Vector3Stamped, "geometry_msgs/msg/Vector3Stamped", "deep"),
    "/parameter_events": (ParameterEvent, "rcl_interfaces/msg/ParameterEvent", "volatile"),
    # for viewers (Foxglove's 3D panel) and a vehicle's own mixer
    "pose": (PoseStamped, "geometry_msgs/msg/PoseStamped", "adaptive"),
    "/tf": (TFMessage, "tf2_msgs/msg/TFMessage", "adaptive"),
    "/tf_static": (TFMessage, "tf2_msgs/msg/TFMessage", "latched"),
    "markers": (MarkerArray, "visualization_msgs/msg/MarkerArray", "adaptive"),
    "reference_marker": (Marker, "visualization_msgs/msg/Marker", "adaptive"),
    "wrench_setpoint": (WrenchStamped, "geometry_msgs/msg/WrenchStamped", "adaptive"),
}
if ActuatorSetpoint is not None:
    # the stack's interface (docs/hippocampus.md §8): the controller's mixer inputs, the thruster command a
    # simulator on command_input thruster_command follows (the lab's mixer, or anyone's)
    TOPICS.update({
        "thrust_setpoint": (ActuatorSetpoint, "hippo_control_msgs/msg/ActuatorSetpoint", "adaptive"),
        "torque_setpoint": (ActuatorSetpoint, "hippo_control_msgs/msg/ActuatorSetpoint", "adaptive"),
        "thruster_command": (ActuatorControls, "hippo_control_msgs/msg/ActuatorControls", "adaptive"),
    })
# topics a run need not have (no planner, no Path): not waited for at the handshake
OPTIONAL = ("path",)
# topics whose messages are a sequence of stamped messages: logged at the stamp of the first one
SEQUENCES = ("/tf", "/tf_static", "markers")
# (and /parameter_events, or a sequence without elements, at the sim time of the last /clock)
HOUSEKEEPING_S = 0.02        # the housekeeping timer's period (wall)
CHANNEL_CHECK_S = 0.25       # how often the housekeeping looks for the publishers of topics without a channel
HANDSHAKE_TOPIC = "motor_torques"
# topics with one message per tick: their stamps make the progress report and the loss count
PROGRESS_TOPICS = ("odometry", "motor_commands", "motor_torques", "controller_state", "/clock")
_NOOP = os.environ.get("HIPPO_RECORDER_NOOP") == "1"    # benchmarking only: receive, write nothing
# deep reader queues: the recorder runs at a lower priority and may lag behind the lockstep for a while
# and transient local: the suite's publishers keep their last 100 messages for a reader that matches late
DEEP = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=20000, reliability=ReliabilityPolicy.RELIABLE,
                  durability=DurabilityPolicy.TRANSIENT_LOCAL)
# /parameter_events is published volatile by rclpy (and the visualisation topics may be): ask for volatile there
DEEP_VOLATILE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=20000, reliability=ReliabilityPolicy.RELIABLE)
PEERS = ("simulator", "controller", "reference")


class RecorderNode(Node):
    def __init__(self, **kwargs):
        super().__init__("recorder", **kwargs)
        p = declare_parameters(self, [
            ParameterSpec("path", "", "output bag directory (required; 'x.mcap' names the directory 'x')",
                          read_only=True, validate=lambda v: None if v else "'path' must name the bag directory"),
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
            ParameterSpec("nice", 0, "the nice level the recorder lowers itself to once it subscribes to "
                          "motor_torques (the run's start): its start-up at the launcher's priority, the recording "
                          "off the lockstep's critical path (docs/recording.md); 0 = unchanged", low=0, high=19,
                          read_only=True),
        ])
        self._nice = int(p["nice"])
        path = rosbag2.bag_directory(p["path"])
        self.writer = BagWriter(path, flush_period=p["flush_period"], library=f"hippo_bag {__version__}")
        info = json.loads(p["run_info"])
        info.update({"software": f"hippo {__version__}", "recorder_started_unix": time.time(),
                     "namespace": self.get_namespace()})
        self.writer.metadata("hippo_run", info)
        self._subs = {}
        self._next_channel_check = 0.0
        self._last_clock_ns = 0
        self._summary_file = p["summary_file"]
        self._progress_every = int(p["progress_every"])
        self._last = {t: None for t in PROGRESS_TOPICS}    # last stamp written per per-tick topic
        self._stamps = {t: set() for t in PROGRESS_TOPICS}
        self._period_ns = None
        self._progress_sent = -1
        self._progress_sent_at = 0.0                   # (monotonic) when the last report went out
        self._pub_progress = self.create_publisher(ClockMsg, "recorder_progress", RELIABLE)
        self._progress_writer = ClockWriter()
        self._resolved_topics = {t: self._resolved(t) for t in TOPICS}
        self._adaptive = [t for t, (_, _, kind) in TOPICS.items() if kind == "adaptive"]   # not subscribed yet
        for topic, (typ, name, kind) in TOPICS.items():
            if topic != HANDSHAKE_TOPIC and kind != "adaptive":
                self._subscribe(topic, typ, name, kind)
        self._handshake_deadline = time.monotonic() + p["handshake_timeout"]
        self._param_clients = {n: AsyncParameterClient(self, n) for n in PEERS}
        self._param_pending = {}
        self._param_names = {}
        self._params_done = set()
        self.create_timer(HOUSEKEEPING_S, self._housekeeping, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f"recording to {self.writer.directory}")

    def _lower_priority(self):
        """Down to the ``nice`` level (only ever lower: an unprivileged process cannot raise it again)."""
        step = self._nice - os.nice(0)
        if step > 0:
            os.nice(step)
            self.get_logger().info(f"subscribed: recording at nice {self._nice}")

    def _subscribe(self, topic, typ, type_name, kind, qos=None):
        def cb(data, topic=topic, type_name=type_name):
            self._on_message(topic, type_name, data)
        qos = qos or {"latched": LATCHED, "volatile": DEEP_VOLATILE, "deep": DEEP}[kind]
        self._subs[topic] = self.create_subscription(typ, topic, cb, qos, raw=True)
        self._add_channel(topic, only_if_published=True)

    def _add_channel(self, topic, only_if_published):
        """The topic's channel, with its publishers' offered QoS and type hash (rosbag2's topic metadata);
        with ``only_if_published``, only once a publisher is known. True if the channel exists."""
        resolved = self._resolved_topics[topic]
        if self.writer.has_topic(resolved):
            return True
        infos = self.get_publishers_info_by_topic(resolved)
        if not infos and only_if_published:
            return False
        type_name = TOPICS[topic][1]
        hashes = [str(i.topic_type_hash) for i in infos if str(i.topic_type_hash).startswith("RIHS01_")]
        self.writer.add_topic(resolved, type_name, [offered_qos(i.qos_profile) for i in infos],
                              hashes[0] if hashes else None)
        return True

    def _subscribe_adaptive(self):
        """Subscribe each adaptive topic whose publishers are known, with the QoS they all offer."""
        for topic in list(self._adaptive):
            infos = self.get_publishers_info_by_topic(self._resolved_topics[topic])
            if not infos:
                continue
            durable = all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)
            reliable = all(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE for i in infos)
            qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=DEEP.depth,
                             reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL if durable else DurabilityPolicy.VOLATILE)
            typ, name, kind = TOPICS[topic]
            self._subscribe(topic, typ, name, kind, qos)
            self._adaptive.remove(topic)

    def _resolved(self, topic):
        if topic.startswith("/"):
            return topic
        ns = self.get_namespace().rstrip("/")
        return f"{ns}/{topic}"

    def _on_message(self, topic, type_name, data):
        if self.writer.closed:
            return
        if not self.writer.has_topic(self._resolved_topics[topic]):
            self._add_channel(topic, only_if_published=False)
        stamp = message_stamp(topic, data)
        if stamp is None:
            stamp = self._last_clock_ns      # parameter events, transforms: use the sim time of the last /clock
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
        # the progress is looked at once per tick (on /clock) and every progress_every ticks at most;
        # motor_torques of tick k goes out with the odometry of tick k + 1: count it one period later
        if topic != "/clock" or self._period_ns is None or stamp - self._progress_sent < self._progress_every * self._period_ns:
            return
        if any(v is None for v in self._last.values()):
            return
        progress = min(v + (self._period_ns if t == "motor_torques" else 0) for t, v in self._last.items())
        if progress - self._progress_sent >= self._progress_every * self._period_ns:
            self._send_progress(progress)       # (the housekeeping timer sends the rest)

    def _send_progress(self, progress):
        self._progress_sent, self._progress_sent_at = progress, time.monotonic()
        self._pub_progress.publish(self._progress_writer.pack(int(progress)))

    def recording_summary(self) -> dict:
        """Messages and missing ticks per per-tick topic (between the run's first tick, the earliest stamp of
        any per-tick topic, and the topic's last stamp: a topic whose first messages never came, a lazy
        publisher that had not matched the recorder yet, say, counts them as missing)."""
        out = {"period_ns": self._period_ns, "topics": {}}
        firsts = [min(st) for st in self._stamps.values() if st]
        first = min(firsts) if firsts else None
        for topic, stamps in self._stamps.items():
            missing = None
            if stamps and self._period_ns:
                span = (max(stamps) - first) // self._period_ns + 1
                missing = int(span - len(stamps))
            out["topics"][self._resolved_topics[topic]] = {"ticks": len(stamps), "missing_ticks": missing}
        out["missing_ticks"] = sum(v["missing_ticks"] or 0 for v in out["topics"].values())
        out["messages"] = self.writer.message_counts()       # every topic with a channel: messages written
        out["bag"] = self.writer.directory
        return out

    def _housekeeping(self):
        # a lockstep simulator may wait for the last few ticks' report: send any progress not sent yet, once
        # the reports of the message flow (every progress_every ticks) have paused for a period of this timer
        if (self._period_ns is not None and time.monotonic() - self._progress_sent_at >= HOUSEKEEPING_S
                and all(v is not None for v in self._last.values())):
            progress = min(v + (self._period_ns if t == "motor_torques" else 0) for t, v in self._last.items())
            if progress > self._progress_sent:
                self._send_progress(progress)
        if self._adaptive:
            self._subscribe_adaptive()
        if HANDSHAKE_TOPIC not in self._subs:
            missing = [t for t, s in self._subs.items() if t in ("odometry", "setpoint", "motor_commands",
                                                                 "controller_state", "/clock")
                       and s.get_publisher_count() == 0] + [t for t in self._adaptive if t not in OPTIONAL]
            if not missing or time.monotonic() > self._handshake_deadline:
                if missing:
                    self.get_logger().warning(f"no publisher yet on {', '.join(missing)}; recording anyway")
                typ, name, kind = TOPICS[HANDSHAKE_TOPIC]
                self._lower_priority()
                self._subscribe(HANDSHAKE_TOPIC, typ, name, kind)
        if time.monotonic() >= self._next_channel_check:
            self._next_channel_check = time.monotonic() + CHANNEL_CHECK_S
            for topic in self._subs:
                self._add_channel(topic, only_if_published=True)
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
            for topic in list(self._subs) + self._adaptive:   # a topic that never had a publisher: QoS []
                self._add_channel(topic, only_if_published=False)
            summary = self.recording_summary()
            self.writer.metadata("hippo_recording", {"missing_ticks": summary["missing_ticks"],
                                                     "topics": summary["topics"], "messages": summary["messages"]})
            self.writer.close()
            self.get_logger().info(f"closed {self.writer.directory} ({self.writer.count} messages, "
                                   f"{summary['missing_ticks']} ticks missing)")
            if self._summary_file:
                with open(self._summary_file, "w") as fh:
                    json.dump(summary, fh)
        super().destroy_node()


def message_stamp(topic, data):
    """The sim time in ns that leads the raw (CDR) message ``data`` of ``topic`` (a name of ``TOPICS``):
    header.stamp or Clock.clock, the first element's stamp for ``SEQUENCES``; None for /parameter_events
    and an empty sequence (the caller takes the last /clock time). The recorder's log times, and the
    live node's (hippo_viewer.live_node)."""
    if topic == "/parameter_events":
        return None
    if topic in SEQUENCES:
        return stamp_ns_from_cdr(data, offset=8) if len(data) >= 8 and any(data[4:8]) else None
    return stamp_ns_from_cdr(data)


def offered_qos(q) -> dict:
    """An rclpy QoSProfile (a publisher's, from get_publishers_info_by_topic) as rosbag2 stores it."""
    return rosbag2.qos_profile(int(q.history), q.depth, int(q.reliability), int(q.durability),
                               q.deadline.nanoseconds, q.lifespan.nanoseconds, int(q.liveliness),
                               q.liveliness_lease_duration.nanoseconds, q.avoid_ros_namespace_conventions)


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

    from rclpy.executors import ExternalShutdownException
    from rclpy.signals import SignalHandlerOptions

    from hippo_ros.common import close_nodes, make_executor, stacks_on_sigusr1, use_dds_profile

    stacks_on_sigusr1()
    stop = {"at": None}

    def on_signal(signum, frame):
        if stop["at"] is None:
            stop["at"] = time.monotonic()

    use_dds_profile()
    rclpy.init(args=args if args is not None else sys.argv, signal_handler_options=SignalHandlerOptions.NO)
    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    node = ex = None
    code = 0
    try:
        node = RecorderNode()
        ex = make_executor()
        ex.add_node(node)
        last_count, last_change = -1, time.monotonic()
        drain_timeout = 3.0
        while rclpy.ok():                # (once: a shutdown from elsewhere raises from spin_once)
            ex.spin_once(timeout_sec=0.05)
            if stop["at"] is not None:
                now = time.monotonic()
                if node.writer.count != last_count:
                    last_count, last_change = node.writer.count, now
                if now - last_change > 0.3 or now - stop["at"] > drain_timeout:
                    break
            while stop["at"] is None:
                ex.spin_once(timeout_sec=0.05)
    except ExternalShutdownException:
        pass
    except Exception as exc:  # noqa: BLE001
        print(f"[recorder] error: {exc}", file=sys.stderr, flush=True)
        code = 1
    finally:
        close_nodes(ex, [node] if node is not None else [])     # (destroy_node writes the bag's end)
    raise SystemExit(code)


if __name__ == "__main__":
    main()
