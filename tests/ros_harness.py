"""In-process ROS harness for the tests: one context, one executor, the suite's nodes and a probe."""
from __future__ import annotations

import errno
import fcntl
import itertools
import os
import time

import numpy as np
import rclpy
from nav_msgs.msg import Odometry
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from hippo_msgs.msg import ControllerState, MotorCommands
from hippo_core.conventions import YawUnwrapper, odometry_problem, odometry_values, state_from_odometry
from hippo_ros.common import close_nodes, make_executor, ns_from_stamp, use_dds_profile

use_dds_profile()        # the suite's Fast DDS profile, as its node processes take it (bench/ too)

# ---- ROS domain ids: each test run owns its own ----------------------------------------------------
# The rule. Every in-process context of a test run gets its domain id from domain_id(). The first call
# claims DOMAINS_PER_RUN ids for this pytest process: an id is claimed by holding an exclusive flock on
# /tmp/hippo-ros-domains/<id>.lock, which the kernel releases when the process ends however it ends
# (SIGKILL included), so two concurrent runs on one host (two checkouts, or one checkout twice) never
# get the same id and a crashed run never leaves an id taken. Candidates are 0..101 only (the Linux
# range: higher ids put the DDS ports into the ephemeral port range; 215..232 would work but are left
# alone), never the ROS_DOMAIN_ID of the environment (scripts/env.sh gives each checkout its own, which
# scripts/launch.sh and scripts/param.sh use interactively), and 0..9, 100, 101 first, because env.sh
# hands out 10..99 to checkouts and a launch.sh run of another checkout takes no lock. The search
# starts at an offset from the pid, so concurrent runs rarely try the same lock. The claimed ids are
# handed out round-robin, so two consecutive contexts of a run never share a domain.
# Multi-process runs (scripts/launch.sh) take a fresh id each from fresh_domain_id(): a stopped run's
# participants stay in the DDS graph for a while, so a later run in the same domain would find them
# (a parameter call answered by nobody, a stray message in a bag).
# a subscription that also gets what its publisher sent before they matched (the suite's publishers are
# transient local with a history of 100)
LATE_JOINER = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
DOMAIN_RANGE = range(0, 102)
DOMAINS_PER_RUN = 2
LOCK_DIR = os.environ.get("HIPPO_DOMAIN_LOCK_DIR", "/tmp/hippo-ros-domains")
_claimed: list = []          # (domain id, open lock fd) held for the life of this process
_next_claimed = None


def _candidates():
    env = os.environ.get("ROS_DOMAIN_ID", "")
    own = int(env) if env.strip().isdigit() else None
    preferred = [d for d in DOMAIN_RANGE if not 10 <= d <= 99 and d != own]
    rest = [d for d in DOMAIN_RANGE if 10 <= d <= 99 and d != own]
    k = os.getpid()
    return (preferred[k % len(preferred):] + preferred[:k % len(preferred)]
            + rest[k % len(rest):] + rest[:k % len(rest)])


def _try_claim(d):
    path = os.path.join(LOCK_DIR, f"{d}.lock")
    try:
        fd = os.open(path, os.O_RDONLY)            # an existing file may belong to another user
    except FileNotFoundError:
        fd = os.open(path, os.O_RDONLY | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as exc:
        os.close(fd)
        if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN):
            return False                           # another run holds it
        raise
    _claimed.append((d, fd))
    return True


def fresh_domain_id() -> int:
    """A domain id that no other context or run of this test process has used (claimed like the above)."""
    domain_id()                                    # the in-process ids first
    taken = {d for d, _ in _claimed}
    for d in _candidates():
        if d not in taken and _try_claim(d):
            return d
    raise RuntimeError(f"no free ROS domain id in 0..101: every lock in {LOCK_DIR} is held")


def domain_id() -> int:
    """A ROS domain id of this test run's own (see the rule above)."""
    global _next_claimed
    if _next_claimed is None:
        if not os.path.isdir(LOCK_DIR):
            os.makedirs(LOCK_DIR, exist_ok=True)
            try:
                os.chmod(LOCK_DIR, 0o1777)         # every user's runs take their locks here
            except PermissionError:
                pass
        for d in _candidates():
            if len(_claimed) == DOMAINS_PER_RUN:
                break
            _try_claim(d)
        if not _claimed:
            raise RuntimeError(f"no free ROS domain id in 0..101: every lock in {LOCK_DIR} is held by another run")
        _next_claimed = itertools.cycle([d for d, _ in _claimed])
    return next(_next_claimed)


def close(ctx, executor=None, nodes=()):
    """Take a context down so that nothing of it is left in the DDS graph: the executor shut down first
    (rclpy's EventsExecutor keeps the publishers and subscriptions of a destroyed node alive, and with
    them their history: a later test in the same domain received a closed test's transient-local
    messages), then the nodes destroyed, then the context."""
    close_nodes(executor, nodes, ctx)


def params(d: dict):
    return [Parameter(k, value=v) for k, v in d.items()]


class Probe:
    """A node that records what the suite publishes."""

    def __init__(self, ctx, topics=("odometry", "motor_commands", "motor_torques", "controller_state", "setpoint")):
        self.node = rclpy.create_node("probe", context=ctx)
        self.odom, self.cmd, self.applied, self.state = [], [], [], []
        self.rejected_odometry = []
        self._yaw = YawUnwrapper()
        from hippo_msgs.msg import TrajectorySetpoint

        self.setpoints = []
        types = {"odometry": (Odometry, self._on_odom), "motor_commands": (MotorCommands, self._on_cmd),
                 "setpoint": (TrajectorySetpoint, self._on_sp),
                 "motor_torques": (MotorCommands, self._on_applied), "controller_state": (ControllerState, self._on_state)}
        self.subscriptions = {}
        for t in topics:          # transient local, as the suite's publishers: what went out before they matched
            typ, cb = types[t]    # the probe (a writer counts a new reader 50-150 ms late) comes from their history
            self.subscriptions[t] = self.node.create_subscription(typ, t, cb, LATE_JOINER)

    def _on_odom(self, m):
        if odometry_problem(odometry_values(m)):
            self.rejected_odometry.append(ns_from_stamp(m.header.stamp))     # an injected bad one (test_faults)
            return
        self.odom.append((ns_from_stamp(m.header.stamp), state_from_odometry(m, self._yaw).tolist()))

    def _on_sp(self, m):
        self.setpoints.append((ns_from_stamp(m.header.stamp), [m.position.x, m.position.y, m.position.z]))

    def _on_cmd(self, m):
        self.cmd.append((ns_from_stamp(m.header.stamp), list(m.torque)))

    def _on_applied(self, m):
        self.applied.append((ns_from_stamp(m.header.stamp), list(m.torque)))

    def _on_state(self, m):
        self.state.append((ns_from_stamp(m.header.stamp), m.law, m.valid_input, list(m.requested)))

    def odometry_array(self):
        """(t, X) with duplicates (retransmissions) removed, in stamp order."""
        seen = {}
        for ns, x in self.odom:
            seen.setdefault(ns, x)
        ks = sorted(seen)
        return np.array(ks) / 1e9, np.array([seen[k] for k in ks])


class Suite:
    """simulator + controller + reference (+ probe) in one context and executor."""

    def __init__(self, sim=None, ctl=None, ref=None, nodes=("simulator", "controller", "reference"), probe=True,
                 rec=None, domain=None, est=None):
        from hippo_controller.controller_node import ControllerNode
        from hippo_controller.reference_node import ReferenceNode
        from hippo_sim.simulator_node import SimulatorNode

        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=domain_id() if domain is None else domain)
        self.executor = make_executor(self.ctx)
        self.nodes = []
        if rec is not None:                      # recorded: every topic from the first tick on, as launch.sh
            eager = {"lazy_publishers": False}
            sim, ctl, ref = {**eager, **(sim or {})}, {**eager, **(ctl or {})}, {**eager, **(ref or {})}
        self.sim = self.ctl = self.ref = None
        if "simulator" in nodes:
            self.sim = SimulatorNode(context=self.ctx, parameter_overrides=params(sim or {}))
            self.nodes.append(self.sim)
        if "controller" in nodes:
            period = {"control_period": (sim or {})["control_period"]} if "control_period" in (sim or {}) else {}
            self.ctl = ControllerNode(context=self.ctx, parameter_overrides=params({"use_sim_time": True, **period,
                                                                                   **(ctl or {})}))
            self.nodes.append(self.ctl)
        if "reference" in nodes:
            tick = {"tick_period": (sim or {}).get("control_period", 0.01)}
            ahead = {"lookahead_ticks": max(1, int((ctl or {}).get("predict_ticks", 0)))}
            # (no sim time: the reference reads its stamps from /clock itself, as launch.sh starts it)
            self.ref = ReferenceNode(context=self.ctx, parameter_overrides=params({**tick, **ahead, **(ref or {})}))
            self.nodes.append(self.ref)
        self.est = None
        if est is not None:                      # est: the estimator's parameters (a sensing profile)
            from hippo_estimation.estimator_node import EstimatorNode

            period = {"control_period": (sim or {})["control_period"]} if "control_period" in (sim or {}) else {}
            self.est = EstimatorNode(context=self.ctx, parameter_overrides=params({**period, **est}))
            self.nodes.append(self.est)
        self.rec = None
        if rec is not None:                      # rec: the recorder's parameters (at least 'path')
            from hippo_bag.recorder_node import RecorderNode

            self.rec = RecorderNode(context=self.ctx, parameter_overrides=params(rec))
            self.nodes.append(self.rec)
        self.probe = Probe(self.ctx) if probe else None
        for n in self.nodes + ([self.probe.node] if probe else []):
            self.executor.add_node(n)

    def add(self, node):
        self.executor.add_node(node)
        return node

    def spin_until(self, pred, timeout=120.0, what="condition"):
        """Spin until ``pred()`` holds; TimeoutError after ``timeout`` s (``what``: a text, or a callable
        that says at the deadline what was not reached)."""
        deadline = time.monotonic() + timeout
        while not pred():
            if time.monotonic() > deadline:
                raise TimeoutError(f"{what() if callable(what) else what} not reached within {timeout:g} s")
            self.executor.spin_once(timeout_sec=0.05)

    def run_to_end(self, timeout=300.0, drain_timeout=30.0):
        """Spin until the simulator is done, then until the probe holds everything the run's end put in
        flight (see ``missing``), instead of draining for a fixed time."""
        self.spin_until(lambda: self.sim.done, timeout, what="the simulator's end")
        self.spin_until(lambda: not self.missing(), drain_timeout,
                        what=lambda: f"delivery to the probe (still missing: {', '.join(self.missing())})")

    def missing(self) -> list:
        """What the probe has not received yet of the simulator's last outputs: the last odometry it
        published (x(T) after a full run; the last finite state after a divergence), the applied torques
        of the last tick it integrated, and, with the controller in the suite, the controller's command
        and state for that last odometry (the controller answers every odometry: by its law, or with zero
        torque after setpoint_timeout)."""
        sim, p = self.sim, self.probe
        if p is None or sim is None or not sim.started:
            return []
        diverged = sim.exit_code != 0
        last_odom = (sim.k - 1 if diverged else sim.k) * sim.period_ns
        want = [("odometry", p.odom, last_odom)]
        if sim.k >= 1:
            want.append(("motor_torques", p.applied, (sim.k - 1) * sim.period_ns))
        if self.ctl is not None:
            want += [("motor_commands", p.cmd, last_odom), ("controller_state", p.state, last_odom)]
        return [f"{topic} at {ns / 1e9:g} s" for topic, got, ns in want if not any(r[0] == ns for r in reversed(got))]

    def close(self):
        close(self.ctx, self.executor, self.nodes + ([self.probe.node] if self.probe else []))


def path_message(points, stamp_sec=0, pose_stamps_sec=None):
    """A nav_msgs/Path in map_ned through ``points`` ((x, y, z), m), its header stamped ``stamp_sec``
    and each pose ``pose_stamps_sec`` (s; None: 0), as a planner would send it on ``path``."""
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Path

    m = Path()
    m.header.frame_id = "map_ned"
    m.header.stamp.sec = int(stamp_sec)
    for i, (x, y, z) in enumerate(points):
        ps = PoseStamped()
        if pose_stamps_sec is not None:
            ps.header.stamp.sec = int(pose_stamps_sec[i])
        ps.pose.position.x, ps.pose.position.y, ps.pose.position.z = float(x), float(y), float(z)
        m.poses.append(ps)
    return m


def bag_content(mcap_path):
    """topic → {stamp: comparable content} of a recorded .mcap, one message per stamp (a retransmitted tick
    is recorded twice with the same bytes): the raw CDR bytes, but for controller_state, which carries the
    wall-clock compute time of its tick and is compared decoded with that field left out;
    /parameter_events (wall-clock stamps of the parameter services) left out."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out = {}
    dec = DecoderFactory()
    with open(mcap_path, "rb") as fh:
        for schema, channel, message in make_reader(fh, decoder_factories=[dec]).iter_messages():
            if channel.topic == "/parameter_events":
                continue
            if channel.topic == "/controller_state":
                m = dec.decoder_for(channel.message_encoding, schema)(message.data)
                value = (m.law, tuple(m.storage), tuple(m.gains), tuple(m.outputs), tuple(m.wrench), m.saturating,
                         tuple(m.requested), tuple(m.saturated), m.valid_input)
            else:
                value = bytes(message.data)
            out.setdefault(channel.topic, {}).setdefault(message.log_time, value)
    return out
