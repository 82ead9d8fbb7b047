"""The controller node on its own (no simulator package needed): it runs the one controller step,
answers repeated ticks whatever path produced them, and validates every law's gains when set.

Self-contained (no conftest fixtures, no hippo_sim, no hippo_experiments), so the controller-only
install test (test_controller_only_install in this file) can run it with the simulator package absent
from the workspace. The plant that closes the loop here is hippo_core's Plant, the one plant step the
simulator node runs too.
"""
import math
import os
import shutil
import subprocess
import sys
import time

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")
from nav_msgs.msg import Odometry  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.parameter_client import AsyncParameterClient  # noqa: E402

from hippo_controller.controller_node import ControllerNode  # noqa: E402
from hippo_core.controller import Controller  # noqa: E402
from hippo_core.conventions import quaternion_from_euler  # noqa: E402
from hippo_core.plant import Plant  # noqa: E402
from hippo_core.reference import InfinityReference  # noqa: E402
from hippo_msgs.msg import ControllerState, MotorCommands, TrajectorySetpoint  # noqa: E402
from hippo_ros.common import RELIABLE, make_executor, ns_from_stamp, stamp_from_ns  # noqa: E402
from ros_harness import LATE_JOINER, close, domain_id  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PERIOD_NS = 10_000_000


def _domain(offset):
    """A domain id of this test run's own (ros_harness.domain_id: locked per pytest process)."""
    return domain_id()


class Bench:
    """A controller node, a probe node that publishes odometry/setpoints and records the answers."""

    def __init__(self, domain, overrides=()):
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        self.ex = make_executor(self.ctx)
        self.ctl = ControllerNode(context=self.ctx, parameter_overrides=list(overrides))
        self.probe = rclpy.create_node("probe", context=self.ctx)
        self.odom = self.probe.create_publisher(Odometry, "odometry", RELIABLE)
        self.sp = self.probe.create_publisher(TrajectorySetpoint, "setpoint", RELIABLE)
        self.cmds, self.states = [], []
        # transient local, as the controller's publishers: an answer sent before they matched these readers
        # comes from their history
        subs = [self.probe.create_subscription(MotorCommands, "motor_commands", lambda m: self.cmds.append(
                    (ns_from_stamp(m.header.stamp), list(m.torque))), LATE_JOINER),
                self.probe.create_subscription(ControllerState, "controller_state", self.states.append, LATE_JOINER)]
        for n in (self.ctl, self.probe):
            self.ex.add_node(n)
        self.spin_until(lambda: self.odom.get_subscription_count() > 0 and self.sp.get_subscription_count() > 0
                        and all(sub.get_publisher_count() > 0 for sub in subs))

    def spin_until(self, pred, timeout=20.0):
        deadline = time.monotonic() + timeout
        while not pred():
            if time.monotonic() > deadline:
                raise TimeoutError("condition not reached in time")
            self.ex.spin_once(timeout_sec=0.02)

    def publish(self, ns, x, xref=None):
        if xref is not None:
            m = TrajectorySetpoint()
            m.header.stamp = stamp_from_ns(ns)
            m.position.x, m.position.y, m.position.z = (float(v) for v in xref)
            self.sp.publish(m)
        o = Odometry()
        o.header.stamp = stamp_from_ns(ns)
        p = o.pose.pose
        p.position.x, p.position.y, p.position.z = (float(v) for v in x[0:3])
        q = quaternion_from_euler(x[3], x[4], x[5])
        p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w = q
        tw = o.twist.twist
        tw.linear.x, tw.linear.y, tw.linear.z = (float(v) for v in x[6:9])
        tw.angular.x, tw.angular.y, tw.angular.z = (float(v) for v in x[9:12])
        self.odom.publish(o)

    def set(self, name, value):
        client = AsyncParameterClient(self.probe, "/controller")
        self.spin_until(client.services_are_ready)
        fut = client.set_parameters([Parameter(name, value=value)])
        self.spin_until(fut.done)
        return fut.result().results[0]

    def close(self):
        close(self.ctx, self.ex, (self.ctl, self.probe))


@pytest.fixture
def bench_factory():
    made = []

    def make(offset, overrides=()):
        b = Bench(_domain(offset), overrides)
        made.append(b)
        return b

    yield make
    for b in made:
        b.close()


def test_node_closes_the_loop_with_the_plant_step_and_equals_the_controller_step(bench_factory):
    """Through DDS, the node's commands for a closed loop with hippo_core's Plant are exactly those of
    a Controller stepped on the same odometry (the node only converts messages)."""
    plant, ref = Plant(0.01), InfinityReference()
    twin = Controller("concave_passive", sample_period=0.01)
    Controller("concave_passive", sample_period=0.01).compute(0.0, np.zeros(12), np.zeros(3))   # compile first
    Plant(0.01).step(0, np.zeros(4))
    b = bench_factory(0, [Parameter("control_law", value="concave_passive")])
    for k in range(200):
        ns = k * PERIOD_NS
        xref = ref.sample(ns / 1e9)[0]
        x_sent = plant.x.copy()
        b.publish(ns, x_sent, xref)
        b.spin_until(lambda: any(c[0] == ns for c in b.cmds))
        torque = next(c[1] for c in b.cmds if c[0] == ns)
        want = twin.step(ns, x_sent, xref)          # the node saw x_sent through a quaternion round trip
        assert np.allclose(torque, want.torque, rtol=1e-9, atol=1e-9), k
        plant.step(ns, np.array(torque))
    target = ref.sample(2.0)[0]
    assert np.all(np.isfinite(plant.x))
    assert np.linalg.norm(plant.x[0:3] - target) < 0.5 * np.linalg.norm(target)   # it went after the reference


def test_repeated_tick_after_invalid_odometry_gets_the_same_answer(bench_factory):
    """Issue: a NaN odometry with an unused stamp, then the odometry of the tick just computed again:
    the controller crashed with a division by zero. Now the repeat gets the answer it had, the node
    stays alive, and the next tick is computed normally."""
    b = bench_factory(1, [Parameter("control_law", value="concave_passive")])
    x = np.zeros(12)
    x[6] = 0.5
    for k in range(3):
        b.publish(k * PERIOD_NS, x, [0.1 * k, 0.0, 0.0])
    b.spin_until(lambda: len(b.cmds) >= 3)
    last_ns, last_torque = b.cmds[-1]
    bad = x.copy()
    bad[0] = math.nan
    b.publish(777 * PERIOD_NS + 1, bad)                          # invalid, with a stamp no tick uses
    b.spin_until(lambda: len(b.cmds) >= 4)
    assert b.cmds[-1] == (777 * PERIOD_NS + 1, [0.0, 0.0, 0.0, 0.0])
    b.publish(last_ns, x)                                       # the tick just computed, again
    b.spin_until(lambda: len(b.cmds) >= 5)
    assert b.cmds[-1] == (last_ns, last_torque)
    b.publish(777 * PERIOD_NS + 1, bad)                          # a repeat of the zero-torque tick too
    b.spin_until(lambda: len(b.cmds) >= 6)
    assert b.cmds[-1] == (777 * PERIOD_NS + 1, [0.0, 0.0, 0.0, 0.0])
    b.publish(3 * PERIOD_NS, x, [0.3, 0.0, 0.0])                  # and the run goes on
    b.spin_until(lambda: len(b.cmds) >= 7)
    assert b.cmds[-1][0] == 3 * PERIOD_NS and all(math.isfinite(v) for v in b.cmds[-1][1])
    assert b.ctl.controller.last_tick_ns == 3 * PERIOD_NS


def test_stale_tick_gets_zero_torque_not_a_backwards_derivative(bench_factory):
    b = bench_factory(2, [Parameter("control_law", value="passive")])
    x = np.zeros(12)
    for k in (5, 6):
        b.publish(k * PERIOD_NS, x, [1.0, 0.0, 0.0])
    b.spin_until(lambda: len(b.cmds) >= 2)
    b.publish(2 * PERIOD_NS, x, [1.0, 0.0, 0.0])                 # older than the last tick evaluated
    b.spin_until(lambda: len(b.cmds) >= 3)
    assert b.cmds[-1] == (2 * PERIOD_NS, [0.0, 0.0, 0.0, 0.0])
    assert b.ctl.invalid_inputs == 1 and b.ctl.controller.last_tick_ns == 6 * PERIOD_NS


BAD_GAINS = [
    ("concave_pd.k_pos", [20.0, 8.0, 1.0, 0.01], "k_max = 8.0 < k_min = 20.0"),
    ("pd.k_pos", [0.0], "out of range"),
    ("concave_pd.k_vel", [8.0, 20.0, 1.0, 0.0], "eta > 0"),
    ("concave_passive.Q1", [8.0, 50.0, 1.0], "needs 4 values"),
    ("passive.Q3", [0.01, 5.0], "needs 3 value"),
    ("passive.Q2", [-1.0], "out of range"),
]


@pytest.mark.parametrize("name,value,reason", BAD_GAINS)
def test_gains_of_every_law_are_validated_when_set(bench_factory, name, value, reason):
    """Active or not, a law's gain that is out of range is rejected at set time with the reason, and
    the value in force stays (issue: only the active law's table was checked, at the switch)."""
    b = bench_factory(3, [Parameter("control_law", value="concave_passive")])
    before = b.ctl.get_parameter(name).value
    res = b.set(name, value)
    assert not res.successful and reason in res.reason, res.reason
    assert list(b.ctl.get_parameter(name).value) == list(before)


@pytest.mark.parametrize("name,value,reason", BAD_GAINS[:3])
def test_bad_gain_overrides_are_rejected_at_start_up(name, value, reason):
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=_domain(4))
    try:
        with pytest.raises(Exception, match=reason.replace("(", r"\(").replace(")", r"\)")):
            ControllerNode(context=ctx, parameter_overrides=[Parameter("control_law", value="passive"),
                                                             Parameter(name, value=value)])
    finally:
        ctx.try_shutdown()


def test_valid_gain_of_an_inactive_law_is_used_at_the_switch(bench_factory):
    b = bench_factory(5, [Parameter("control_law", value="passive")])
    assert b.set("pd.k_pos", [4.0]).successful
    assert b.ctl.controller.law == "passive"
    assert b.set("control_law", "pd").successful
    x = np.zeros(12)
    b.publish(0, x, [1.0, 0.0, 0.0])
    b.spin_until(lambda: len(b.states) >= 1)
    assert b.ctl.controller.law == "pd" and b.states[-1].gains[0] == 4.0   # k_pos in use


def test_malformed_gains_file_is_rejected_with_a_reason(tmp_path):
    bad = tmp_path / "gains.yaml"
    bad.write_text("passive: {Q1: [1, 2\n")
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=_domain(6))
    try:
        with pytest.raises(Exception, match="is not valid YAML"):
            ControllerNode(context=ctx, parameter_overrides=[Parameter("gains_file", value=str(bad))])
    finally:
        ctx.try_shutdown()


def test_tunable_design_constants_are_parameters(bench_factory):
    b = bench_factory(7, [Parameter("control_law", value="concave_passive"),
                          Parameter("governor_tau_down", value=0.5), Parameter("roll_rate_cap", value=1.0)])
    o = b.ctl.controller.options[0]
    assert o.gov_tau_down == 0.5 and o.rate_cap == 1.0
    assert not b.set("governor_tau_up", -1.0).successful
    assert b.set("governor_tau_up", 2.0).successful
    b.publish(0, np.zeros(12), [1.0, 0.0, 0.0])                 # applied on the next tick
    b.spin_until(lambda: len(b.cmds) >= 1)
    assert b.ctl.controller.options[0].gov_tau_up == 2.0


def test_saturation_is_a_parameter_as_the_simulators(bench_factory):
    """The node's saturation (the simulator's twin) reaches the one controller step's options (its model
    of the applied torques: estimator, prediction, governor), as headless.Scenario.saturation does; the
    default stays the paper's clip; a bad value fails at start with the parameter's name."""
    from hippo_core.actuators import SATURATION_MODES

    b = bench_factory(7, [Parameter("control_law", value="concave_passive"), Parameter("saturation", value="scale")])
    assert b.ctl.controller.options[0].saturation == SATURATION_MODES["scale"] != SATURATION_MODES["clip"]
    assert b.ctl.controller.options[0].saturation == Controller(
        "concave_passive", sample_period=0.01, saturation="scale").options[0].saturation
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=_domain(0))
    try:
        with pytest.raises(Exception, match="saturation"):
            ControllerNode(context=ctx, parameter_overrides=[Parameter("saturation", value="squash")])
    finally:
        ctx.try_shutdown()


# what runs in the controller-only install: the loop closed with the plant step, the bad-input answers, the
# design parameters (the gain validation tests need nothing the node tests above do not)
INSTALLED_TESTS = "closes_the_loop or repeated_tick or stale_tick or tunable_design"


@pytest.mark.launch
def test_controller_only_install(tmp_path):
    """A controller deployment: only what the controller needs (hippo_core, hippo_ros, hippo_msgs,
    hippo_controller), and this file's node tests run there with the simulator package (and the
    experiments and bag packages) absent. The three Python packages are built into a fresh install;
    hippo_msgs (an ament_cmake package whose build is most of the time: rosidl generation and C) is the
    checkout's own built package, as an underlay on its own (its isolated install prefix, not the
    workspace's install, which holds every package, but a copy of its prefix)."""
    venv = os.path.dirname(os.path.dirname(sys.executable))
    built_msgs = os.path.join(ROOT, "ros2_ws", "install", "hippo_msgs")
    assert os.path.isfile(os.path.join(built_msgs, "share", "hippo_msgs", "package.bash")), "run scripts/setup.sh first"
    # a copy of the package's prefix (links resolved): colcon would chain the whole workspace install that
    # holds the original
    msgs = str(tmp_path / "hippo_msgs")
    shutil.copytree(built_msgs, msgs, symlinks=False)
    colcon = [sys.executable, "-m", "colcon"]
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("AMENT_", "COLCON_", "CMAKE_PREFIX", "PYTHONPATH", "ROS_PACKAGE_PATH"))}
    env.update(AMENT_PREFIX_PATH=f"{msgs}:{venv}", CMAKE_PREFIX_PATH=f"{msgs}:{venv}")
    ws = tmp_path / "ws"
    (ws / "src").mkdir(parents=True)
    for pkg in ("hippo_core", "hippo_ros", "hippo_controller"):
        shutil.copytree(os.path.join(ROOT, "ros2_ws", "src", pkg), ws / "src" / pkg,
                        ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    build = subprocess.run(colcon + ["build", "--packages-up-to", "hippo_controller", "--event-handlers",
                                     "console_cohesion-"], cwd=ws, env=env, capture_output=True, text=True, timeout=900)
    assert build.returncode == 0, build.stdout[-3000:] + build.stderr[-3000:]
    built = sorted(p.name for p in (ws / "install").iterdir() if p.is_dir())
    assert built == ["hippo_controller", "hippo_core", "hippo_ros"]
    script = (f"source {msgs}/share/hippo_msgs/package.bash && source {ws}/install/setup.bash && "
              f"python -c 'import importlib.util as u, sys; sys.exit(any(u.find_spec(p) for p in "
              f"(\"hippo_sim\", \"hippo_experiments\", \"hippo_bag\")) or u.find_spec(\"hippo_msgs\") is None)' && "
              f"python -m pytest -q -p no:cacheprovider --noconftest -m 'not launch' -k '{INSTALLED_TESTS}' "
              f"{os.path.abspath(__file__)}")
    env["ROS_LOG_DIR"] = str(tmp_path / "log")
    # the kernels interpreted (HIPPO_JIT=0: the same code): compiled, a fresh install's kernels miss numba's
    # cache (it is keyed by the source files' paths) and compiling them takes 30 s here; compiled runs of
    # the same node tests are the suite's own (above)
    env["HIPPO_JIT"] = "0"
    run = subprocess.run(["bash", "-c", script], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stdout[-4000:] + run.stderr[-3000:]
    assert "4 passed" in run.stdout and "failed" not in run.stdout, run.stdout[-2000:]


def test_with_sensing_the_node_designs_for_the_estimator_it_is_fed(bench_factory):
    """The node's robust design for a sensing profile is the headless runner's for the same estimator
    process noise (estimator_process: the estimator node's), and a bad process noise is refused."""
    from hippo_core.design import make_design
    from hippo_experiments.headless import Scenario, controller_design

    b = bench_factory(6, [Parameter("control_law", value="concave_passive"), Parameter("design", value="robust"),
                          Parameter("sensing", value="vision"), Parameter("estimator_process", value="robust")])
    want = controller_design(Scenario(mode="sampled", sensing="vision", design=make_design("robust"),
                                      estimator_process="robust"))
    assert b.ctl.controller.design.estimator_noise == pytest.approx(want.estimator_noise)
    res = b.set("estimator_process", "fast")
    assert not res.successful and "estimator process noise" in res.reason


def test_with_sensing_the_nodes_guidance_cap_follows_its_trajectory_as_headless(bench_factory):
    """The node's design for an estimate takes the guidance cap of the reference its trajectory parameters
    describe (the reference node's, which the launcher gives both): on the apriltag tank curve the headless
    runner's cap exactly (V_rms/σ_p, 8.2 1/s), and a change to the paper's curve asks for the uncapped
    design of before (docs/sensing.md §3 item 4)."""
    from hippo_core.design import make_design
    from hippo_experiments.headless import Scenario, controller_design

    b = bench_factory(6, [Parameter("control_law", value="concave_passive"), Parameter("design", value="robust"),
                          Parameter("sensing", value="apriltag"), Parameter("ax", value=0.6), Parameter("ay", value=1.2),
                          Parameter("trajectory_params", value="z_rate=0")])
    want = controller_design(Scenario(mode="sampled", sensing="apriltag", design=make_design("robust"),
                                      ax=0.6, ay=1.2, z_rate=0.0, period=60.0))
    assert want.guidance_gain == pytest.approx(8.22, abs=0.01)
    assert b.ctl.controller.design == want
    for name, value in (("ax", 4.0), ("ay", 8.0), ("trajectory_params", "")):
        assert b.set(name, value).successful
    assert b.ctl._pending_design[1].guidance_gain == 0.0
    assert b.ctl._pending_design[1] == controller_design(Scenario(mode="sampled", sensing="apriltag",
                                                                  design=make_design("robust")))


def test_with_sensing_and_a_curve_allocation_the_node_assumes_the_thrusters_lag_as_headless(bench_factory):
    """The node's design for an estimate with the ``hippocampus`` allocation and no motor lag of its own
    assumes the thrusters' 50 ms (the cap Q1 <= 1/(2 tau) = 10 1/s), the headless runner's design exactly
    (hippo_core.estimator.design_for_sensing; docs/hippocampus.md §7)."""
    from hippo_core.design import make_design
    from hippo_experiments.headless import Scenario, controller_design

    b = bench_factory(6, [Parameter("control_law", value="concave_passive"), Parameter("design", value="robust"),
                          Parameter("sensing", value="vision"), Parameter("allocation", value="hippocampus")])
    want = controller_design(Scenario(mode="sampled", sensing="vision", design=make_design("robust"),
                                      allocation="hippocampus"))
    assert want.model_motor_lag == (0.05, 0.05) and want.guidance_gain == pytest.approx(10.0)
    assert b.ctl.controller.design == want


def test_in_a_current_each_tick_waits_for_its_estimated_current(bench_factory):
    """With the estimator's current state (``vision_current``) a tick waits for the ``estimated_current``
    of its stamp and the law's model takes it (the answer is a Controller's stepped with that v̂_c); a
    non-finite one is refused (counted) and its tick answered at once with the last valid one; one that
    never comes: after setpoint_timeout the tick takes the newest known, with a warning and a count
    (docs/currents.md §3)."""
    from geometry_msgs.msg import Vector3Stamped

    b = bench_factory(8, [Parameter("control_law", value="concave_passive"), Parameter("design", value="robust"),
                          Parameter("sensing", value="vision_current"), Parameter("setpoint_timeout", value=0.5)])
    pub = b.probe.create_publisher(Vector3Stamped, "estimated_current", RELIABLE)
    b.spin_until(lambda: pub.get_subscription_count() > 0, timeout=60.0)

    def current(ns, v):
        m = Vector3Stamped()
        m.header.stamp = stamp_from_ns(ns)
        m.vector.x, m.vector.y, m.vector.z = v
        pub.publish(m)

    def answered(ns):
        return any(k == ns for k, _ in b.cmds)

    x, ref = np.zeros(12), [1.0, 0.5, 0.2]
    x[6] = 0.4
    b.publish(0, x, ref)
    t_end = time.monotonic() + 0.2
    b.spin_until(lambda: time.monotonic() > t_end)
    assert not answered(0)                               # its v̂_c has not come: the tick waits
    vc = (0.15, -0.05, 0.0)
    current(0, vc)
    b.spin_until(lambda: answered(0), timeout=60.0)     # (deadlines, not speed targets)
    want = Controller("concave_passive", sample_period=0.01, design=b.ctl.controller.design).step(0, x, ref, vc)
    still = Controller("concave_passive", sample_period=0.01, design=b.ctl.controller.design).step(0, x, ref)
    got = np.array(dict(b.cmds)[0])
    assert np.allclose(got, want.torque, atol=1e-9) and not np.allclose(got, still.torque, atol=1e-6)
    b.publish(PERIOD_NS, x, ref)
    current(PERIOD_NS, (float("nan"), 0.0, 0.0))
    b.spin_until(lambda: answered(PERIOD_NS), timeout=60.0)
    assert b.ctl.invalid_inputs == 1 and b.ctl.missing_currents == 0    # at once, not by the timeout's path
    b.publish(2 * PERIOD_NS, x, ref)
    b.spin_until(lambda: answered(2 * PERIOD_NS), timeout=60.0)
    assert b.ctl.missing_currents == 1


def test_in_a_current_without_an_estimated_current_the_model_stays_in_still_water(bench_factory):
    """The controller's profile has the current state, the estimator's has not (nobody publishes
    ``estimated_current``): the first tick waits setpoint_discovery_timeout for one, then the model stays
    in still water with one warning and the ticks after it are not held up (docs/currents.md §3)."""
    b = bench_factory(8, [Parameter("control_law", value="concave_passive"), Parameter("design", value="robust"),
                          Parameter("sensing", value="vision_current"), Parameter("setpoint_discovery_timeout", value=0.5),
                          Parameter("setpoint_timeout", value=30.0)])
    x, ref = np.zeros(12), [1.0, 0.5, 0.2]
    x[6] = 0.4
    still = Controller("concave_passive", sample_period=0.01, design=b.ctl.controller.design)
    for k in range(3):
        b.publish(k * PERIOD_NS, x, ref)
        b.spin_until(lambda: any(n == k * PERIOD_NS for n, _ in b.cmds), timeout=60.0 if k == 0 else 20.0)
        assert np.allclose(dict(b.cmds)[k * PERIOD_NS], still.step(k * PERIOD_NS, x, ref).torque, atol=1e-9)
    assert b.ctl.missing_currents == 1     # the first tick's wait only (a tick held 30 s times the test out)


def test_odometry_that_stops_gets_zero_torque_but_not_while_a_tick_waits(bench_factory):
    """Without odometry for odometry_timeout the node commands zero torque (stamped with the last tick
    answered); but not while a tick of its own waits for its setpoint: a lockstep simulator is then
    waiting for this node (it retransmits less and less often), and the stale-odometry zero was a second,
    different answer to the last tick in the bag."""
    b = bench_factory(7, [Parameter("control_law", value="passive"), Parameter("odometry_timeout", value=0.3),
                          Parameter("setpoint_timeout", value=30.0)])
    x = np.zeros(12)
    b.publish(0, x, [1.0, 0.0, 0.0])
    b.publish(PERIOD_NS, x)                        # tick 1 without its setpoint: it waits
    b.spin_until(lambda: len(b.cmds) == 1)
    t_end = time.monotonic() + 1.2                 # four odometry timeouts
    b.spin_until(lambda: time.monotonic() > t_end)
    assert len(b.cmds) == 1 and len(b.states) == 1
    b.publish(PERIOD_NS, x, [1.0, 0.0, 0.0])       # its setpoint (and the tick again): answered
    zero = (PERIOD_NS, [0.0, 0.0, 0.0, 0.0])
    b.spin_until(lambda: zero in b.cmds, timeout=10.0)     # then odometry stops: zero torque for tick 1
    assert b.cmds[1][0] == PERIOD_NS and b.cmds[1] != zero and b.cmds.index(zero) >= 2
