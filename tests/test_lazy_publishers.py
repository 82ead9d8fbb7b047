"""Lazy publishers (issue 20, docs/reliability.md §3): what nobody reads is not published; a
subscriber that joins late gets the messages from then on.

The observation is DDS's own: the suite's publishers are transient local with a history of 100, so a
transient-local subscriber that joins mid-run receives the last 100 messages published before it
matched, if there were any. Lazy (the default), there are none: every message it gets is stamped after
it joined, and from its first one on it gets every tick. Eager (``lazy_publishers`` false, what
``launch.sh --record`` sets), the same late subscriber receives the history: the test sees the
difference.
"""
import time

import rclpy
from geometry_msgs.msg import PoseStamped, WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import Marker, MarkerArray

from hippo_msgs.msg import ControllerState, MotorCommands
from hippo_ros.common import make_executor, ns_from_stamp
from ros_harness import Suite, fresh_domain_id

LATE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE,
                  durability=DurabilityPolicy.TRANSIENT_LOCAL)
PER_TICK = {"controller_state": ControllerState, "wrench_setpoint": WrenchStamped,
            "ground_truth/odometry": Odometry, "motor_torques": MotorCommands}
AT_20_HZ = {"pose": PoseStamped, "/tf": TFMessage, "markers": MarkerArray, "reference_marker": Marker}
P = 10_000_000


def _stamp(msg):
    if isinstance(msg, TFMessage):
        return ns_from_stamp(msg.transforms[0].header.stamp)
    if isinstance(msg, MarkerArray):
        return ns_from_stamp(msg.markers[0].header.stamp)
    return ns_from_stamp(msg.header.stamp)


def _late_subscriber_run(lazy):
    eager = {} if lazy else {"lazy_publishers": False}
    # a domain no other test of this process has used: a subscriber of an earlier test's participant that the
    # DDS graph still holds would count as somebody
    s = Suite(sim={"duration": 2.0, **eager}, ctl={"control_law": "passive", **eager}, ref=eager, probe=False,
              domain=fresh_domain_id())
    alone = None
    try:
        s.spin_until(lambda: s.sim.k >= 100)                          # t = 1 s: nobody has subscribed so far
        joined = s.sim.k * P
        late = rclpy.create_node("late_viewer", context=s.ctx)
        got = {t: [] for t in {**PER_TICK, **AT_20_HZ}}
        subs = [late.create_subscription(typ, topic, lambda m, t=topic: got[t].append(_stamp(m)), LATE)
                for topic, typ in {**PER_TICK, **AT_20_HZ}.items()]
        # matched before the run goes on (the nodes are not spun meanwhile, so the run stands still at
        # `joined`; discovery runs in DDS's own threads): on a fast machine the lockstep ran past the writers'
        # history of 100 ticks while the late reader was being matched, and the eager history was gone
        deadline = time.monotonic() + 30.0
        while not all(sub.get_publisher_count() >= 1 for sub in subs):
            assert time.monotonic() < deadline, "the late subscriber did not match every publisher within 30 s"
            time.sleep(0.01)
        # the late node spins in an executor of its own: alone while the eager history comes in, beside the
        # suite's (each turn of the suite's spin loop) from then on
        alone = make_executor(s.ctx)
        alone.add_node(late)

        def with_late(pred):
            def check():
                alone.spin_once(timeout_sec=0)
                return pred()
            return check

        if not lazy:
            # eager, the history comes once each writer has matched the late reader too (a writer counts a
            # reader some 50-150 ms after the reader sees it, docs/reliability.md §3), in DDS's own threads:
            # the late node is spun alone meanwhile, so the run stands still at `joined`. (Spun on with the
            # suite, the in-process lockstep ran 100 ticks past `joined` before the writers had delivered it in
            # a fresh-clone run on busy cores, and the history was gone from their 100-deep queues.)
            deadline = time.monotonic() + 30.0
            while not all(got[t] and min(got[t]) < joined for t in PER_TICK):
                assert time.monotonic() < deadline, "the writers' history did not reach the late subscriber within 30 s"
                alone.spin_once(timeout_sec=0.05)
        s.spin_until(with_late(lambda: s.sim.done), what="the simulator's end")
        s.spin_until(with_late(lambda: all(got[t] and got[t][-1] >= 2 * 10**9 - (P if t == "motor_torques" else 0)
                                           for t in PER_TICK)), timeout=30.0, what="the last tick at the late subscriber")
        return joined, got
    finally:
        if alone is not None:
            alone.shutdown()          # (before the suite's nodes and context, as close_nodes orders it)
        s.close()


def test_lazy_publishers_publish_only_for_a_subscriber():
    joined, got = _late_subscriber_run(lazy=True)
    for topic, stamps in got.items():
        assert stamps, f"{topic}: the late subscriber got nothing"
        assert min(stamps) >= joined, f"{topic}: a message from before the subscriber joined ({min(stamps)} < {joined})"
    for topic in PER_TICK:
        s = sorted(set(got[topic]))
        assert s == list(range(s[0], s[-1] + 1, P)), f"{topic}: a tick is missing after the first one"
    for topic in AT_20_HZ:
        s = sorted(set(got[topic]))
        assert s == list(range(s[0], s[-1] + 1, 5 * P)), f"{topic}: a 20 Hz message is missing"


def test_eager_publishers_keep_a_history_for_a_late_subscriber():
    joined, got = _late_subscriber_run(lazy=False)
    for topic in PER_TICK:
        assert min(got[topic]) < joined, f"{topic}: no history (first {min(got[topic])}, joined {joined})"
