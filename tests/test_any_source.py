"""The controller's any_source mode and frame conventions, against a true other odometry source.

* ``JitteredSource``: a small node of this file (not the suite's simulator) that integrates
  hippo_core's Plant, holds the latest motor command (zero-order hold), and publishes odometry at
  50 Hz whose stamps are jittered uniformly by ±2 ms (the state at the stamp), stamped like a
  vehicle's estimator on wall-clock time (an epoch offset; the controller's reference_time_origin =
  first_odometry).
* Paced by the answers: the run is 30 s of sim time (the error is measured over 20..30 s, as the
  headless lockstep figure it is compared with); the source publishes the next odometry once the
  answer to the last one has come, so the figure does not depend on the machine's speed or load.
  (Paced by the wall clock, as hippo_sim's realtime mode, an answer that misses its interval leaves the
  older command in force; C-Passive at 50 Hz is latency-sensitive: a fixed 1 / 2.5 / 5 ms gives
  +4 / +15 / +158 % in an offline loop of Controller and Plant, so that figure is a measure of the
  machine's load. It is bench/any_source.py, with the latencies.)
* One run serves two tests (module fixture): the tracking figure, and the ENU/FLU replay, which
  sends the same run's odometry, converted to ENU/FLU, to a second controller (enu_flu, in a
  namespace) and wants the run's commands and wrenches again to 1e-9.
"""
import math
import time

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")
from geometry_msgs.msg import WrenchStamped  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.parameter_client import AsyncParameterClient  # noqa: E402

from hippo_controller.controller_node import ControllerNode  # noqa: E402
from hippo_core import frames  # noqa: E402
from hippo_core.controller import Controller  # noqa: E402
from hippo_core.conventions import values_from_state  # noqa: E402
from hippo_core.design import SampledDesign  # noqa: E402
from hippo_core.plant import Plant  # noqa: E402
from hippo_core.reference import InfinityReference  # noqa: E402
from hippo_msgs.msg import ControllerState, MotorCommands, TrajectorySetpoint  # noqa: E402
from hippo_ros.common import RELIABLE, make_executor, ns_from_stamp, stamp_from_ns  # noqa: E402
from ros_harness import LATE_JOINER, close, domain_id  # noqa: E402

PERIOD_NS = 20_000_000            # 50 Hz
STEP_NS = 100_000                 # the grid of the stamps and their jitter: 0.1 ms
JITTER_STEPS = 20                 # ±2 ms
OFFSET_NS = 1_765_000_000 * 1_000_000_000     # an epoch-like stamp origin (a vehicle on wall-clock time)
DURATION = 30.0
ANY = {"sync": "any_source", "control_period": 0.02}


def _odometry(ns, values, frame_id="", child=""):
    o = Odometry()
    o.header.stamp = stamp_from_ns(ns)
    o.header.frame_id, o.child_frame_id = frame_id, child
    p, q, tw = o.pose.pose.position, o.pose.pose.orientation, o.twist.twist
    p.x, p.y, p.z = values[0:3]
    q.x, q.y, q.z, q.w = values[3:7]
    tw.linear.x, tw.linear.y, tw.linear.z = values[7:10]
    tw.angular.x, tw.angular.y, tw.angular.z = values[10:13]
    return o


def _warm_up():
    """Compile (or load) the kernels the nodes call, so the realtime run does not wait for numba."""
    Controller("concave_passive", sample_period=0.02).compute(0.0, np.zeros(12), np.zeros(9))
    Plant(STEP_NS / 1e9).step(0, np.zeros(4))
    InfinityReference().sample(0.0)


class Answers:
    """Records what a controller publishes, keyed by stamp (first arrival)."""

    def __init__(self, node):
        self.cmd, self.wrench, self.state, self.order = {}, {}, {}, []
        # transient local, as the controller's publishers: an answer sent before they matched this reader comes
        # from their history (a writer counts a new reader 50-150 ms after the reader sees the writer)
        self.subs = [node.create_subscription(MotorCommands, "motor_commands", self._on_cmd, LATE_JOINER),
                     node.create_subscription(WrenchStamped, "wrench_setpoint", self._on_wrench, LATE_JOINER),
                     node.create_subscription(ControllerState, "controller_state", self._on_state, LATE_JOINER)]

    def matched(self):
        """Each subscription sees the controller's publisher."""
        return all(sub.get_publisher_count() >= 1 for sub in self.subs)

    def _on_cmd(self, m):
        ns = ns_from_stamp(m.header.stamp)
        self.order.append((ns, list(m.torque)))
        self.cmd.setdefault(ns, np.array(m.torque))

    def _on_wrench(self, m):
        f, t = m.wrench.force, m.wrench.torque
        self.wrench.setdefault(ns_from_stamp(m.header.stamp), (m.header.frame_id, np.array([f.x, f.y, f.z, t.x, t.y, t.z])))

    def _on_state(self, m):
        self.state.setdefault(ns_from_stamp(m.header.stamp), m)


class JitteredSource(Node):
    """Plant + zero-order hold of the latest command + odometry at 50 Hz with ±2 ms stamp jitter.

    ``pace``: "answers" (the tests): the odometry of t_(k+1) goes out once the answer to t_k has come (or,
    if none comes within ``answer_timeout`` s of wall time, anyway: a late tick, counted), so the run does
    not depend on the machine's speed or load; "wall" (bench/any_source.py): paced by the wall clock and
    never waiting, hippo_sim's realtime semantics (an answer that misses its interval leaves the older
    command in force, counted as late). Either way the plant runs over [t_k, t_(k+1)) under the newest
    command it has, then the odometry of t_(k+1) goes out. The spin loop calls ``advance`` between
    callbacks."""

    def __init__(self, ctx, duration=DURATION, seed=13, pace="answers", answer_timeout=5.0):
        super().__init__("odometry_source", context=ctx)
        self.x = np.zeros(12)
        self._plants = {}
        self.ref = InfinityReference()
        self.pace, self.answer_timeout = pace, answer_timeout
        n = int(round(duration * 1e9 / PERIOD_NS))
        jitter = np.random.default_rng(seed).integers(-JITTER_STEPS, JITTER_STEPS + 1, size=n + 1) * STEP_NS
        jitter[0] = 0
        self.stamps = np.arange(n + 1, dtype=np.int64) * PERIOD_NS + jitter      # plant time, ns
        self.k = 0                  # next stamp to publish
        self.t_ns = 0               # plant time
        self.cmd, self.cmd_ns = np.zeros(4), -1
        self.start = None
        self.sent = []              # (stamp ns, the 13 NED/FRD odometry values)
        self.error = []             # (t s, ‖X − X_ref(t)‖) of the true state at each stamp
        self.late = 0               # intervals run under an older command than the answer to their start
        self.stalls, self.shift_ns = 0, 0     # wall pace: times the process was more than 1 ms late, and by how much
        self.latency = []           # wall time from an odometry's publication to its command's arrival (s)
        self._sent_wall = {}
        self._last_sent_wall = None
        self.pub = self.create_publisher(Odometry, "odometry", RELIABLE)
        self.cmd_sub = self.create_subscription(MotorCommands, "motor_commands", self._on_cmd, RELIABLE)

    def _plant_for(self, interval_ns):
        """hippo_core's Plant for one interval length (RK4 substeps of at most 1 ms, as the headless
        loop), all sharing the one state x (no latency, lag or noise: nothing else carries over)."""
        plant = self._plants.get(interval_ns)
        if plant is None:
            plant = self._plants[interval_ns] = Plant(interval_ns / 1e9)
            plant.x = self.x
        return plant

    @property
    def done(self):
        return self.k >= len(self.stamps)

    def begin(self):
        self.start = time.monotonic()

    def _due(self):
        return self.start + (self.stamps[self.k] + self.shift_ns) / 1e9

    def is_due(self):
        if self.start is None or self.done:
            return False
        if self.pace == "wall":
            return time.monotonic() >= self._due()
        if self.k == 0:
            return True
        answered = self.cmd_ns == OFFSET_NS + self.t_ns
        return answered or time.monotonic() - self._last_sent_wall > self.answer_timeout

    def wait_s(self, cap=0.002):
        """Wall time until the next odometry is due (the spin loop's timeout)."""
        if self.start is None or self.done or self.pace != "wall":
            return cap
        return min(cap, max(0.0, self._due() - time.monotonic()))

    def advance(self):
        """When the next odometry is due: the plant advanced to its stamp under the newest command, then
        published. One per call: after a stall of the process (more than 1 ms late) the wall schedule
        moves on from now instead of catching up in a burst (an rcl timer also skips the periods it missed)."""
        if not self.is_due():
            return
        if self.pace == "wall":
            lateness = time.monotonic() - self._due()
            if lateness > 1e-3:
                self.stalls += 1
                self.shift_ns += int(lateness * 1e9)
        target = int(self.stamps[self.k])
        if self.k > 0 and self.cmd_ns != OFFSET_NS + self.t_ns:
            self.late += 1
        if target > self.t_ns:
            self._plant_for(target - self.t_ns).step(self.t_ns, self.cmd)
            self.t_ns = target
        x = self.x
        t = self.t_ns / 1e9
        values = values_from_state(x)
        ns = OFFSET_NS + self.t_ns
        self.sent.append((ns, values))
        self.error.append((t, float(np.linalg.norm(x[0:3] - self.ref.sample(t)[0]))))
        self._last_sent_wall = self._sent_wall[ns] = time.monotonic()
        self.pub.publish(_odometry(ns, values, "map_ned", "base_link_frd"))
        self.k += 1

    def _on_cmd(self, m):
        ns = ns_from_stamp(m.header.stamp)
        if ns <= self.cmd_ns:
            return                                   # only a newer command replaces the held one
        self.cmd, self.cmd_ns = np.array(m.torque), ns
        if ns in self._sent_wall:
            self.latency.append(time.monotonic() - self._sent_wall[ns])


class Rig:
    """One context and executor with a controller node and extra nodes."""

    def __init__(self, overrides, namespace=None):
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=domain_id())
        self.ex = make_executor(self.ctx)
        kw = {"namespace": namespace} if namespace else {}
        self.ctl = ControllerNode(context=self.ctx, parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()],
                                  **kw)
        self.probe = rclpy.create_node("probe", context=self.ctx, **kw)
        self.answers = Answers(self.probe)
        self.nodes = [self.ctl, self.probe]
        for n in self.nodes:
            self.ex.add_node(n)

    def add(self, node):
        self.nodes.append(node)
        self.ex.add_node(node)
        return node

    def spin_until(self, pred, timeout=20.0, what="condition"):
        deadline = time.monotonic() + timeout
        while not pred():
            if time.monotonic() > deadline:
                raise TimeoutError(f"{what() if callable(what) else what} not reached within {timeout:g} s")
            self.ex.spin_once(timeout_sec=0.005)

    def close(self):
        close(self.ctx, self.ex, self.nodes)


@pytest.fixture
def rigs():
    made = []

    def make(*a, **kw):
        r = Rig(*a, **kw)
        made.append(r)
        return r

    yield make
    for r in made:
        r.close()


def _jittered_stamps(n, seed=3):
    """n stamps (ns) 20 ms apart, each but the first jittered by up to ±2 ms on the 0.1 ms grid."""
    rng = np.random.default_rng(seed)
    stamps = np.arange(n, dtype=np.int64) * PERIOD_NS + rng.integers(-JITTER_STEPS, JITTER_STEPS + 1, n) * STEP_NS
    stamps[0] = 0
    return stamps


def test_any_source_evaluates_at_the_stamp_with_measured_differences(rigs):
    """Synchronously (publish, wait for the answer): the node's command for every jittered odometry is
    the Controller's step at that stamp with the analytic reference [X_ref, Ẋ_ref, Ẍ_ref](stamp) (the
    node neither rounds the stamp to a tick nor needs a setpoint), and its wrench_setpoint is the
    requested wrench U before saturation. The bad-input rules hold: a repeated stamp gets its answer
    again, a stale one and a NaN one get zero torque, one closer than min_interval holds the last
    command; none of them reaches the law."""
    _warm_up()
    rig = rigs({**ANY, "control_law": "concave_passive"})
    pub = rig.probe.create_publisher(Odometry, "odometry", RELIABLE)
    sp_pub = rig.probe.create_publisher(TrajectorySetpoint, "setpoint", RELIABLE)
    rig.spin_until(lambda: pub.get_subscription_count() >= 1 and rig.answers.matched(), what="discovery")
    got = rig.answers
    twin = Controller("concave_passive", sample_period=0.02, design=SampledDesign())
    ref = InfinityReference()
    plant = Plant(STEP_NS / 1e9)
    stamps = _jittered_stamps(150)
    t_ns, cmd = 0, np.zeros(4)

    def send(ns, values):
        n_before = len(got.order)
        pub.publish(_odometry(ns, values))
        rig.spin_until(lambda: len(got.order) > n_before and ns in got.wrench, what=f"the answer to {ns}")
        return got.order[-1]

    for k, ns in enumerate(stamps):
        while t_ns < ns:
            plant.step(t_ns, cmd)
            t_ns += STEP_NS
        values = values_from_state(plant.x)
        _, torque = send(int(ns), values)
        # the twin sees the state after the quaternion round trip, as the node does
        x_seen = np.array(values[0:3] + tuple(plant.x[3:6]) + values[7:13])
        pos, vel, acc = ref.sample(ns / 1e9)
        want = twin.step(int(ns), x_seen, np.concatenate([pos, vel, acc]))
        assert np.allclose(torque, want.torque, rtol=1e-9, atol=1e-9), k
        frame, w = got.wrench[int(ns)]
        assert frame == "base_link_frd"
        assert np.allclose(w, [want.wrench[0], 0, 0, *want.wrench[1:4]], rtol=1e-9, atol=1e-9), k
        cmd = np.array(torque)
        if k == 20:
            # a setpoint that arrives anyway is only compared with the node's own curve
            sp = TrajectorySetpoint()
            sp.header.stamp = stamp_from_ns(int(ns))
            sp.position.x = 99.0
            sp_pub.publish(sp)
    assert np.abs(plant.x[0:3] - ref.sample(t_ns / 1e9)[0]).max() < 1.0           # it went after the reference
    last = int(stamps[-1])
    last_torque = list(got.cmd[last])
    ticks, evaluated = rig.ctl.ticks, rig.ctl.controller.last_tick_ns
    assert send(last, values) == (last, last_torque)                               # repeated: the same answer
    assert send(last - 5 * PERIOD_NS, values) == (last - 5 * PERIOD_NS, [0.0] * 4)   # stale: zero torque
    bad = list(values)
    bad[7] = math.nan
    assert send(last + PERIOD_NS, bad) == (last + PERIOD_NS, [0.0] * 4)            # NaN: zero torque
    assert send(last + PERIOD_NS // 4, values) == (last + PERIOD_NS // 4, last_torque)   # too close: held
    assert rig.ctl.controller.last_tick_ns == evaluated and rig.ctl.invalid_inputs == 2
    assert rig.ctl.ticks == ticks + 3                                              # (a repeat is no new tick)
    assert rig.ctl.reference_mismatch                                              # the setpoint of 99 m


def test_lockstep_enu_flu_converts_odometry_setpoint_and_wrench(rigs):
    """Lockstep with frame_convention enu_flu: ENU/FLU odometry and ENU setpoints give the commands of
    the NED/FRD controller step (to 1e-9), the wrench comes out in FLU; an ENU-named odometry to a
    ned_frd controller is warned about."""
    _warm_up()
    rig = rigs({"control_law": "concave_passive", "control_period": 0.02, "frame_convention": "enu_flu"})
    pub = rig.probe.create_publisher(Odometry, "odometry", RELIABLE)
    sp_pub = rig.probe.create_publisher(TrajectorySetpoint, "setpoint", RELIABLE)
    rig.spin_until(lambda: pub.get_subscription_count() >= 1 and sp_pub.get_subscription_count() >= 1
                   and rig.answers.matched(), what="discovery")
    got = rig.answers
    twin = Controller("concave_passive", sample_period=0.02)
    ref = InfinityReference()
    plant = Plant(0.02)
    for k in range(100):
        ns = k * PERIOD_NS
        r9 = np.concatenate(ref.sample(ns / 1e9))
        enu = frames.from_core_setpoint(r9, "enu_flu")
        sp = TrajectorySetpoint()
        sp.header.stamp = stamp_from_ns(ns)
        sp.position.x, sp.position.y, sp.position.z = enu[0:3]
        sp.velocity.x, sp.velocity.y, sp.velocity.z = enu[3:6]
        sp.acceleration.x, sp.acceleration.y, sp.acceleration.z = enu[6:9]
        sp_pub.publish(sp)
        values = values_from_state(plant.x)
        pub.publish(_odometry(ns, frames.from_core_odometry(values, "enu_flu"), "map", "base_link"))
        rig.spin_until(lambda: ns in got.cmd and ns in got.wrench, what=f"the answer to {ns}")
        want = twin.step(ns, plant.x, r9)
        assert np.allclose(got.cmd[ns], want.torque, rtol=1e-9, atol=1e-9), k
        frame, w = got.wrench[ns]
        U = want.wrench
        assert frame == "base_link_flu"
        assert np.allclose(w, [U[0], 0.0, 0.0, U[1], -U[2], -U[3]], rtol=1e-9, atol=1e-9), k
        plant.step(ns, got.cmd[ns])
    assert np.linalg.norm(plant.x[0:3] - ref.sample(2.0)[0]) < 0.5 * np.linalg.norm(ref.sample(2.0)[0])
    assert not rig.ctl.frames_mismatch
    ned = rigs({"control_period": 0.02})
    ned_pub = ned.probe.create_publisher(Odometry, "odometry", RELIABLE)
    ned.spin_until(lambda: ned_pub.get_subscription_count() >= 1, what="discovery")
    ned_pub.publish(_odometry(0, values_from_state(np.zeros(12)), "map", "base_link"))
    ned.spin_until(lambda: ned.ctl.frames_mismatch, what="the frame warning")


@pytest.mark.parametrize("name,value,reason", [
    ("sync", "nearest", "valid values: lockstep, any_source"),
    ("frame_convention", "nwu", "valid values: ned_frd, enu_flu"),
    ("reference_time_origin", "boot", "valid values: stamp, first_odometry"),
    ("min_interval", 2.0, "out of range"),
    ("period", 0.0, "out of range"),
])
def test_bad_values_are_rejected_at_start_up(name, value, reason):
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain_id())
    try:
        with pytest.raises(Exception, match=reason):
            ControllerNode(context=ctx, parameter_overrides=[Parameter(name, value=value)])
    finally:
        ctx.try_shutdown()


def test_reference_parameters_are_validated_and_applied_at_run_time(rigs):
    rig = rigs({**ANY})
    client = AsyncParameterClient(rig.probe, "/controller")
    rig.spin_until(client.services_are_ready, what="the parameter service")

    def set_(name, value):
        fut = client.set_parameters([Parameter(name, value=value)])
        rig.spin_until(fut.done, what="the parameter call")
        return fut.result().results[0]

    res = set_("period", -5.0)
    assert not res.successful and "out of range" in res.reason
    assert set_("ax", 2.0).successful
    assert rig.ctl.reference.ax == 2.0 and rig.ctl.reference.period == 60.0
    res = set_("sync", "lockstep")
    assert not res.successful                                     # read-only


# ---- the run against the source (last in the file: its rig lives until the module ends) ------------------
def source_run(pace="answers", duration=DURATION):
    """C-Passive in any_source mode (control_period 0.02 s) against the source; yields what the tests need."""
    _warm_up()
    rig = Rig({**ANY, "control_law": "concave_passive", "reference_time_origin": "first_odometry"})
    try:
        src = rig.add(JitteredSource(rig.ctx, duration=duration, pace=pace))
        rig.spin_until(lambda: src.pub.get_subscription_count() >= 1 and src.cmd_sub.get_publisher_count() >= 1
                       and rig.answers.matched(), what="discovery")
        src.begin()
        last = OFFSET_NS + int(src.stamps[-1])
        deadline = time.monotonic() + 10 * duration + 60.0
        while not (src.done and last in rig.answers.cmd and last in rig.answers.wrench and last in rig.answers.state):
            if time.monotonic() > deadline:
                raise TimeoutError(f"the run's end not reached (published {src.k} of {len(src.stamps)}, "
                                   f"answered {len(rig.answers.cmd)})")
            rig.ex.spin_once(timeout_sec=src.wait_s())
            if src.is_due():
                # what has already arrived is handled first (each node would have its own thread on a
                # vehicle; here one executor serves them all), then the next interval runs
                for _ in range(10):
                    rig.ex.spin_once(timeout_sec=0.0)
                src.advance()
        yield {"source": src, "answers": rig.answers, "ticks": rig.ctl.ticks, "invalid": rig.ctl.invalid_inputs,
               "last_tick_ns": rig.ctl.controller.last_tick_ns}
    finally:
        rig.close()


realtime_run = pytest.fixture(scope="module", name="realtime_run")(source_run)


def test_any_source_tracks_jittered_50hz_odometry(realtime_run):
    """Every odometry is evaluated (none held, none zero, none late), and C-Passive's mean error after 20 s
    is within 20 % of the lockstep figure at the same rate (headless sampled loop, 50 Hz, 30 s). The
    source waits for each answer, so the figure is the any_source path's, not this machine's load; the
    same run paced by the wall clock, with its latencies, is bench/any_source.py."""
    from hippo_experiments.headless import Scenario, run

    src, ans = realtime_run["source"], realtime_run["answers"]
    stamps = np.array([ns for ns, _ in src.sent])
    gaps = np.diff(stamps) / 1e6
    assert len(src.sent) == int(DURATION * 50) + 1
    assert gaps.min() < 17.0 and gaps.max() > 23.0, (gaps.min(), gaps.max())      # the jitter is there
    assert realtime_run["invalid"] == 0 and realtime_run["ticks"] == len(stamps)
    assert realtime_run["last_tick_ns"] == stamps[-1] - stamps[0]                # law time from the first odometry
    assert all(ans.state[ns].valid_input for ns in stamps)
    assert all(np.any(ans.cmd[ns] != 0.0) for ns in stamps[1:])
    assert src.late == 0                                 # every interval ran under the answer to its start
    t, err = np.array(src.error).T
    assert np.all(np.isfinite(err))
    mean_any = float(np.mean(err[t >= 20.0]))
    lock = run(Scenario(law="concave_passive", mode="sampled", rate_hz=50.0, duration=DURATION)).metrics
    mean_lock = lock["mean_after_20s"]
    info = f"any_source {mean_any:.5f} m, lockstep {mean_lock:.5f} m"
    print(info)
    assert abs(mean_any - mean_lock) <= 0.2 * mean_lock, info


def test_enu_flu_replay_gives_the_same_commands(realtime_run, rigs):
    """The same run's odometry in ENU/FLU (map, base_link) to an enu_flu controller in a namespace:
    the same motor commands as the NED/FRD run to 1e-9, the wrench in FLU, frame hippo/base_link_flu."""
    src, ans = realtime_run["source"], realtime_run["answers"]
    rig = rigs({**ANY, "control_law": "concave_passive", "reference_time_origin": "first_odometry",
                "frame_convention": "enu_flu"}, namespace="/hippo")
    pub = rig.probe.create_publisher(Odometry, "odometry", RELIABLE)
    rig.spin_until(lambda: pub.get_subscription_count() >= 1 and rig.answers.matched(), what="discovery")
    got = rig.answers
    for ns, values in src.sent:
        pub.publish(_odometry(ns, frames.from_core_odometry(values, "enu_flu"), "map", "base_link"))
        rig.spin_until(lambda: ns in got.cmd and ns in got.wrench, what=f"the answer to {ns}")
    worst_cmd = max(float(np.max(np.abs(got.cmd[ns] - ans.cmd[ns]))) for ns, _ in src.sent)
    worst_wrench = 0.0
    for ns, _ in src.sent:
        frame, w_flu = got.wrench[ns]
        assert frame == "hippo/base_link_flu"
        assert ans.wrench[ns][0] == "base_link_frd"
        force, torque = frames.body_vector(w_flu[0:3]), frames.body_vector(w_flu[3:6])
        worst_wrench = max(worst_wrench, float(np.max(np.abs(np.array(force + torque) - ans.wrench[ns][1]))))
    assert worst_cmd < 1e-9 and worst_wrench < 1e-9, (worst_cmd, worst_wrench)
    assert rig.ctl.invalid_inputs == 0
