"""Recording that cannot drop silently: in lockstep a recorder that falls behind slows the run and the
bag stays complete; a stalled process of any kind (SIGSTOP/SIGCONT) or CPU-bound load on both cores
leaves a bag equal, message for message, to the bag of an undisturbed run.

Runs scripts/launch.sh (four processes); compares bags per topic by stamp (a retransmitted tick is
recorded twice with the same bytes; one per stamp is kept). controller_state carries the wall-clock
compute time of each tick, which is compared decoded with that field left out.
"""
import json
import os
import signal
import subprocess
import time

import pytest
from ros_harness import bag_content, fresh_domain_id

pytestmark = pytest.mark.launch

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
LAUNCH = os.path.join(ROOT, "scripts", "launch.sh")
DURATION = 15.0
TICKS = int(DURATION * 100)
PER_TICK = ("/odometry", "/motor_commands", "/controller_state", "/clock")


def _start(bag, extra_env=None, duration=DURATION):
    env = dict(os.environ, HIPPO_SKIP_SETUP="1", **(extra_env or {}))
    return subprocess.Popen([LAUNCH, "--quiet", "--domain", str(fresh_domain_id()), "--law", "concave_passive",
                             "--disturbance", "on", "--duration", str(duration), "--record", bag], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _finish(proc, timeout=300):
    out, err = proc.communicate(timeout=timeout)
    assert proc.returncode == 0, err[-3000:]
    return json.loads(out.strip().splitlines()[-1])


def _children(pid):
    """PIDs of the launcher's node processes, by node name (from their command lines)."""
    out = {}
    for tid in os.listdir(f"/proc/{pid}/task"):
        with open(f"/proc/{pid}/task/{tid}/children") as fh:
            for c in fh.read().split():
                with open(f"/proc/{c}/cmdline", "rb") as f2:
                    cmd = f2.read().decode(errors="replace")
                for name in ("simulator", "controller", "reference", "recorder"):
                    if f"/{name}\0" in cmd or cmd.endswith(f"/{name}"):
                        out[name] = int(c)
    return out


def _wait(pred, timeout, what):
    deadline = time.monotonic() + timeout
    while not pred():
        if time.monotonic() > deadline:
            raise TimeoutError(what)
        time.sleep(0.02)


def _mcap(bag):
    """The .mcap of the bag directory that ``--record x.mcap`` writes (x/x_0.mcap)."""
    d = bag[:-5] if bag.endswith(".mcap") else bag
    return os.path.join(d, os.path.basename(d) + "_0.mcap")


def _content(bag):
    """topic → {stamp: comparable content}, one per stamp (ros_harness.bag_content)."""
    return bag_content(_mcap(bag))


def _assert_complete(content, ticks=TICKS):
    for topic in PER_TICK:
        assert len(content[topic]) == ticks + 1, (topic, len(content[topic]))
    assert len(content["/motor_torques"]) == ticks


def _assert_equal(a, b):
    assert set(a) == set(b)
    for topic in a:
        assert a[topic] == b[topic], topic


@pytest.fixture(scope="module")
def undisturbed(tmp_path_factory):
    bag = str(tmp_path_factory.mktemp("pace") / "undisturbed.mcap")
    summary = _finish(_start(bag))
    content = _content(bag)
    _assert_complete(content)
    assert summary["recording"]["missing_ticks"] == 0
    return content, os.path.getsize(_mcap(bag))


@pytest.fixture(scope="module")
def reference_bag(undisturbed):
    return undisturbed[0]


@pytest.fixture(scope="module")
def reference_size(undisturbed):
    return undisturbed[1]


# the load's longest window: alone here the bag reached four fifths in 5.9 s (76 recorder waits), and 8 s
# of it gave 40 waits; the 20 s it was took the other test worker's cores for 20 s in full runs
LOAD_S = 8.0
VICTIMS = ("recorder", "simulator", "controller", "reference")


def test_each_process_stalled_in_turn_leaves_the_bag_of_an_undisturbed_run(tmp_path, reference_bag, reference_size):
    """One run, each of the four processes stopped for 1 s in turn (SIGSTOP/SIGCONT) while it is under way,
    the next one after the bag has grown again: the bag equals the undisturbed run's, message for message."""
    bag = str(tmp_path / "stalled.mcap")
    proc = _start(bag)
    sizes = []
    try:
        _wait(lambda: len(_children(proc.pid)) == 4, 30, "the four nodes did not start")
        pids = _children(proc.pid)
        for i, victim in enumerate(VICTIMS):
            _wait(lambda: os.path.exists(_mcap(bag)) and os.path.getsize(_mcap(bag)) > (0.1 + 0.15 * i) * reference_size,
                  60, f"the run did not get to the stall of the {victim}")
            os.kill(pids[victim], signal.SIGSTOP)
            sizes.append(os.path.getsize(_mcap(bag)))
            time.sleep(1.0)                           # the stall itself (the stimulus, not a wait)
            os.kill(pids[victim], signal.SIGCONT)
        summary = _finish(proc)
    finally:
        if proc.poll() is None:
            proc.kill()
    # every stall came mid-run: the bag grew between them and after the last one
    assert sizes == sorted(sizes) and sizes[-1] < 0.8 * os.path.getsize(_mcap(bag)), sizes
    content = _content(bag)
    _assert_complete(content)
    _assert_equal(content, reference_bag)
    assert summary["recording"]["missing_ticks"] == 0
    assert summary["recorder_waits"] >= 1              # the simulator waited for the stopped recorder


def test_cpu_bound_load_on_both_cores_loses_nothing(tmp_path, reference_bag, reference_size):
    """Two CPU-bound processes on both cores while the run is under way (from a fifth of the undisturbed
    run's bag to four fifths of it, LOAD_S at most: the start-up under such load, with the recorder at nice 19,
    takes a minute and tests nothing more): the simulator waits for the starved recorder instead of
    thinning the bag, which equals the undisturbed run's message for message."""
    bag = str(tmp_path / "loaded.mcap")
    proc = _start(bag)
    burners = []
    try:
        _wait(lambda: os.path.exists(_mcap(bag)) and os.path.getsize(_mcap(bag)) > 0.2 * reference_size, 120,
              "the run did not get going")
        burners = [subprocess.Popen(["python3", "-c", "while True: pass"]) for _ in range(2)]
        t_load = time.monotonic()
        while os.path.getsize(_mcap(bag)) < 0.8 * reference_size and time.monotonic() - t_load < LOAD_S \
                and proc.poll() is None:
            time.sleep(0.05)
    finally:
        for b in burners:
            b.kill()
            b.wait()
    summary = _finish(proc)
    content = _content(bag)
    _assert_complete(content)
    _assert_equal(content, reference_bag)
    assert summary["recording"]["missing_ticks"] == 0
    assert summary["recorder_waits"] >= 1          # the load did bite: the simulator waited for the recorder
