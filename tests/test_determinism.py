"""Lockstep is deterministic under any start-up (issue 20): pairs of recorded runs whose nodes meet in
every order give bags identical on every topic.

The cause found for "two recorded lockstep runs differed from tick 0" (docs/reliability.md §2): the
reference's setpoints of ticks 0 and 1 were lost when its writer had not matched the controller's
reader yet, and it did not publish them again on the simulator's retransmission; now a repeated /clock
publishes its tick's setpoints again.

The rig: the four nodes of a recorded run (simulator with ``wait_for_recorder``, reference,
controller, the hippo_bag recorder), each in a context of its own (its own DDS participant, so their
endpoints match through real discovery, as in separate processes), on one thread. The participants
live for the whole module (a new participant takes seconds to be discovered here); each run makes
its nodes anew in them, in its own order (a node made into a participant with no node left matches at
the participant's next announcement: the suite's Fast DDS profile makes those 0.25 s apart, not 3 s). The first run is undisturbed (its nodes made one after the
other); each of the PAIRS (20) pairs is that run and a run with a slowed start: the controller, the
reference or the recorder made up to 0.5 s after the others, and for every second pair one CPU-bound
process per core during the start-up. The two bags of a pair must be equal, topic by topic and stamp
by stamp (one message per stamp: a retransmitted tick is recorded twice with the same bytes).
controller_state carries the wall-clock compute time, which is compared with that field left out.

Run on the code before the fix, this test fails within the first few pairs (runs with 19
retransmissions and zero torque at ticks 0 and 1).
"""
import os
import random
import subprocess
import sys
import time

import pytest
import rclpy

from hippo_bag.recorder_node import RecorderNode
from hippo_controller.controller_node import ControllerNode
from hippo_controller.reference_node import ReferenceNode
from hippo_ros.common import make_executor
from hippo_sim.simulator_node import SimulatorNode
from ros_harness import bag_content, fresh_domain_id, params

PAIRS = int(os.environ.get("HIPPO_DETERMINISM_PAIRS", "20"))
DURATION = 0.5                      # 50 ticks: what differs, differs from tick 0
ROLES = ("simulator", "reference", "controller", "recorder")
SENSED_ROLES = ROLES + ("estimator",)
SENSED_PAIRS = int(os.environ.get("HIPPO_DETERMINISM_SENSED_PAIRS", "4"))


class Participants:
    """One context (DDS participant) per role, on one domain, for the whole module; a fresh executor
    per role and run (``new_run``: rclpy's EventsExecutor here misses the endpoints of a node added
    after another was removed from it)."""

    def __init__(self):
        domain = fresh_domain_id()
        self.ctx, self.ex = {}, {}
        for role in SENSED_ROLES:
            ctx = rclpy.Context()
            rclpy.init(context=ctx, domain_id=domain)
            self.ctx[role] = ctx
        self.new_run()

    def new_run(self):
        for ex in self.ex.values():
            ex.shutdown()
        self.ex = {role: make_executor(ctx) for role, ctx in self.ctx.items()}

    def spin(self, seconds=None, until=None, timeout=60.0):
        """Spin every executor round robin, for ``seconds`` or until ``until()`` (TimeoutError after ``timeout``)."""
        end = time.monotonic() + (seconds if seconds is not None else timeout)
        while time.monotonic() < end:
            if until is not None and until():
                return
            for ex in self.ex.values():
                ex.spin_once(timeout_sec=0.0)
        if until is not None and not until():
            raise TimeoutError("the run did not end in time")

    def close(self):
        for ex in self.ex.values():
            ex.shutdown()
        for ctx in self.ctx.values():
            ctx.try_shutdown()


def _make(role, parts, bag, sensing="ideal"):
    ctx = parts.ctx[role]
    sensed = {} if sensing == "ideal" else {"sensing": sensing}
    if role == "simulator":
        node = SimulatorNode(context=ctx, parameter_overrides=params({"duration": DURATION, "wait_for_recorder": True,
                                                                     "lazy_publishers": False, "disturbance": True,
                                                                     **sensed}))
    elif role == "reference":
        node = ReferenceNode(context=ctx, parameter_overrides=params({"tick_period": 0.01,
                                                                     "lazy_publishers": False}))
    elif role == "controller":
        node = ControllerNode(context=ctx, parameter_overrides=params({"use_sim_time": True, "lazy_publishers": False,
                                                                      "control_law": "concave_passive", **sensed}))
    elif role == "estimator":
        from hippo_estimation.estimator_node import EstimatorNode

        node = EstimatorNode(context=ctx, parameter_overrides=params(sensed))
    else:
        node = RecorderNode(context=ctx, parameter_overrides=params({"path": bag}))
    parts.ex[role].add_node(node)
    return node


def record(parts, bag, late=None, delay=0.0, load=False, sensing="ideal"):
    """One recorded run: the nodes made in ROLES order (SENSED_ROLES with a sensing: the estimator
    too), ``late`` one ``delay`` s after the others, with one CPU-bound process per core during the
    start-up when ``load``. Returns the simulator's summary."""
    roles = ROLES if sensing == "ideal" else SENSED_ROLES
    burners = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(os.cpu_count() or 1)] \
        if load else []
    nodes = {}
    parts.new_run()
    try:
        for role in roles:
            if role != late:
                nodes[role] = _make(role, parts, bag, sensing)
        if late is not None:
            parts.spin(seconds=delay)
            nodes[late] = _make(late, parts, bag, sensing)
        sim = nodes["simulator"]
        parts.spin(until=lambda: sim.started)
    finally:
        for b in burners:
            b.kill()
            b.wait()
    parts.spin(until=lambda: sim.done, timeout=120.0)    # (the recorder has every per-tick topic by then)
    summary = sim.summary()
    parts.spin(seconds=0.05)                     # and the last 20 Hz visualisation messages
    for role in roles:
        nodes[role].destroy_node()             # the recorder writes its bag here
    return summary


def content(bag):
    """The bag directory's content, per topic and stamp (ros_harness.bag_content)."""
    return bag_content(os.path.join(bag, os.path.basename(bag) + "_0.mcap"))


def assert_same_run(want, bag, summary, what):
    """The bag of a run with a slowed start equal to the undisturbed run's ``want``, topic by topic and
    stamp by stamp, and no tick answered with zero torque."""
    got = content(bag)
    why = f"{what}; {summary['retransmissions']} retransmissions"
    assert set(got) == set(want), why
    for topic in want:
        assert got[topic] == want[topic], f"{why}: {topic} differs"
    assert summary["zero_torque_ticks"] == 0, why


@pytest.fixture(scope="module")
def parts():
    p = Participants()
    yield p
    p.close()


def test_lockstep_runs_are_identical_under_any_start_up(parts, tmp_path):
    reference = record(parts, str(tmp_path / "reference"))
    want = content(str(tmp_path / "reference"))
    ticks = int(round(DURATION * 100)) + 1
    assert len(want["/odometry"]) == ticks and len(want["/controller_state"]) == ticks, \
        {t: len(v) for t, v in want.items()}
    rng = random.Random(20)
    retransmitted = 0
    for i in range(PAIRS):
        late = ("controller", "reference", "recorder")[i % 3]
        delay = rng.uniform(0.0, 0.5)
        bag = str(tmp_path / f"run{i}")
        summary = record(parts, bag, late=late, delay=delay, load=i % 2 == 1)
        retransmitted += summary["retransmissions"] > 0
        assert_same_run(want, bag, summary, f"pair {i}: {late} {delay:.2f} s late, load {i % 2 == 1}")
    print(f"{PAIRS} runs with a slowed start equal to the undisturbed run ({reference['retransmissions']} "
          f"retransmissions); {retransmitted} of them had retransmitted ticks")


def test_sensed_lockstep_runs_are_identical_under_any_start_up(parts, tmp_path):
    """The same with the vehicle's own senses (vision: imu, pressure, vision_pose and sensor_tick from the
    simulator, the estimator's odometry): SENSED_PAIRS (4) pairs, the estimator, the controller, the
    reference or the recorder up to 0.5 s late, every second pair under load; every bag equal to the
    undisturbed run's on every topic, the senses' included."""
    reference = record(parts, str(tmp_path / "reference"), sensing="vision")
    want = content(str(tmp_path / "reference"))
    ticks = int(round(DURATION * 100)) + 1
    assert len(want["/odometry"]) == len(want["/imu"]) == len(want["/sensor_tick"]) == ticks, \
        {t: len(v) for t, v in want.items()}
    assert want["/vision_pose"]
    rng = random.Random(19)
    for i in range(SENSED_PAIRS):
        late = ("estimator", "controller", "reference", "recorder")[i % 4]
        delay = rng.uniform(0.0, 0.5)
        bag = str(tmp_path / f"run{i}")
        summary = record(parts, bag, late=late, delay=delay, load=i % 2 == 1, sensing="vision")
        assert_same_run(want, bag, summary, f"pair {i}: {late} {delay:.2f} s late, load {i % 2 == 1}")
    print(f"{SENSED_PAIRS} sensed runs with a slowed start equal to the undisturbed run "
          f"({reference['retransmissions']} retransmissions)")
