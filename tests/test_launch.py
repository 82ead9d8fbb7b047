"""The suite as separate processes through scripts/launch.sh: clean runs, signals, failures, and
switching the law of a running controller from a shell (scripts/param.sh)."""
import json
import os
import re
import signal
import subprocess
import time

import pytest
from ros_harness import fresh_domain_id

from launching import launch

pytestmark = pytest.mark.launch


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:   # a zombie is gone for our purposes only if reaped; check its state
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().split()[2] != "Z"
    except OSError:
        return False


def summary(out, err=""):
    lines = out.strip().splitlines()
    assert lines, f"launch.sh printed no summary; its stderr:\n{err}"
    return json.loads(lines[-1])


def test_short_run_exits_cleanly(root):
    p = launch(root, "--law", "concave_pd", "--duration", "3", "--disturbance", "on", "--namespace", "/hippo1",
               domain=fresh_domain_id())
    out, err = p.communicate(timeout=120)
    assert p.returncode == 0, err
    s = summary(out, err)
    for key in ("sim_time_s", "wall_time_s", "real_time_factor", "ticks", "rejected_commands"):
        assert key in s
    assert s["sim_time_s"] == 3.0 and s["ticks"] == 300 and s["rejected_commands"] == 0
    assert s["exit_codes"] == {"simulator": 0, "controller": 0, "reference": 0}
    assert s["law"] == "concave_pd" and s["disturbance"] == "on"
    assert not any(_alive(pid) for pid in s["pids"])


def test_sigterm_stops_every_node(root, tmp_path):
    p = launch(root, "--duration", "1000", domain=fresh_domain_id(), extra_env={"TMPDIR": str(tmp_path)})

    def running():
        """Every node is up: the simulator's, the controller's and the reference's logs say so (a node still
        importing when the signal comes dies of it: under load the reference was, and the test failed)."""
        runs = list(tmp_path.glob("hippo-run.*"))
        if len(runs) != 1:
            return False
        logs = {n: (runs[0] / f"{n}.log").read_text() if (runs[0] / f"{n}.log").exists() else ""
                for n in ("simulator", "controller", "reference")}
        return "lockstep simulation" in logs["simulator"] and "control law" in logs["controller"] \
            and "trajectory" in logs["reference"]

    deadline = time.monotonic() + 120.0
    while not running():
        assert p.poll() is None and time.monotonic() < deadline, "the nodes did not come up"
        time.sleep(0.05)
    p.send_signal(signal.SIGTERM)
    out, err = p.communicate(timeout=60)
    assert p.returncode == 130, err
    s = summary(out, err)
    assert s["interrupted"] is True
    assert s["exit_codes"]["controller"] == 0 and s["exit_codes"]["reference"] == 0
    assert not any(_alive(pid) for pid in s["pids"])


_PROBE = ("import sys, rclpy.node\nfrom hippo_ros.common import run_node\n"
          "def make():\n    n = rclpy.node.Node('stack_probe')\n    print('up', file=sys.stderr, flush=True)\n"
          "    return n\nsys.exit(run_node(make))\n")


@pytest.mark.parametrize("who", ["run_node", "recorder"])
def test_sigusr1_writes_a_nodes_stacks_and_it_runs_on(who, tmp_path):
    """What the launcher sends a node that has not stopped 15 s after SIGINT, before it kills it: every
    thread's stack goes to the node's output (its log; faulthandler, hippo_ros.common.stacks_on_sigusr1), in
    run_node's nodes and in the recorder's own main, and the node runs on; SIGINT then stops it with 0."""
    argv, up, frame = {
        "run_node": (["-c", _PROBE], "up", "in run_node"),
        "recorder": (["-m", "hippo_bag.recorder_node", "--ros-args", "-p", f"path:={tmp_path / 'bag'}"],
                     "recording to", "in main"),
    }[who]
    env = dict(os.environ, ROS_DOMAIN_ID=str(fresh_domain_id()))
    p = subprocess.Popen(["python", *argv], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        lines = []
        deadline = time.monotonic() + 60.0
        while not any(up in line for line in lines):
            assert time.monotonic() < deadline and p.poll() is None, (p.poll(), lines)
            lines.append(p.stderr.readline())
        p.send_signal(signal.SIGUSR1)
        dump = []
        while not any(frame in line for line in dump):
            assert time.monotonic() < deadline and p.poll() is None, (p.poll(), dump)
            dump.append(p.stderr.readline())
        assert any("most recent call first" in line for line in dump), dump
        assert p.poll() is None
        p.send_signal(signal.SIGINT)
        assert p.wait(timeout=60) == 0
    finally:
        if p.poll() is None:
            p.kill()


def test_failing_node_fails_the_run(root):
    """--ax out of range: the reference and the controller (which checks the curve too) both reject it;
    whichever exits first stops the run, the others may be stopped by SIGINT before their own check (then
    0, CI saw it so, or 130 while still importing: said to be stopped, not failed), so the run fails through
    the first, named in stderr with the reason in its log."""
    p = launch(root, "--ax", "1000", "--duration", "5", domain=fresh_domain_id())
    out, err = p.communicate(timeout=120)
    assert p.returncode != 0
    s = summary(out, err)
    early = re.findall(r"launch\.sh: (\w+) exited early \(code (\d+)\)", err)
    assert len(early) == 1 and early[0][0] in ("reference", "controller"), err
    first = early[0][0]
    assert s["exit_codes"][first] not in (0, None) and f"{first} failed" in err
    for other in ("simulator", "controller", "reference"):   # stopped by the launcher while starting: not "failed"
        if other != first and s["exit_codes"][other] == 130:
            assert f"{other} was stopped while starting" in err and f"{other} failed" not in err, err
    log = open(os.path.join(s["run_dir"], f"{first}.log")).read()
    assert "ax" in log and "out of range" in log
    assert s["exit_codes"]["simulator"] in (0, 130) and s["ticks"] in (0, None)   # no tick ran without its curve
    assert not any(_alive(pid) for pid in s["pids"])


def test_bad_arguments(root):
    p = launch(root, "--law", "lqr", domain=fresh_domain_id())
    out, err = p.communicate(timeout=30)
    assert p.returncode == 2 and "unknown control law 'lqr'; valid: pd, passive, concave_passive, concave_pd, hippocampus, hippocampus_tuned" in err
    p = launch(root, "--rate", "0", domain=fresh_domain_id())
    out, err = p.communicate(timeout=30)
    assert p.returncode == 2 and "--rate must be a positive number" in err


def test_switch_law_from_a_shell(root):
    domain = fresh_domain_id()
    p = launch(root, "--mode", "realtime", "--rtf", "1", "--duration", "600", domain=domain)
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    param = os.path.join(root, "scripts", "param.sh")
    try:
        ok = subprocess.run([param, "set", "/controller", "control_law", "concave_passive", "--timeout", "30"],
                            env=env, capture_output=True, text=True, timeout=60)
        assert ok.returncode == 0 and "successful" in ok.stdout, ok.stderr
        got = subprocess.run([param, "get", "/controller", "control_law"], env=env, capture_output=True, text=True, timeout=60)
        assert got.stdout.strip() == "concave_passive"
        bad = subprocess.run([param, "set", "/controller", "control_law", "lqr"], env=env, capture_output=True,
                             text=True, timeout=60)
        assert bad.returncode == 1 and "valid values: pd, passive, concave_passive, concave_pd, hippocampus, hippocampus_tuned" in bad.stderr
        got = subprocess.run([param, "get", "/controller", "control_law"], env=env, capture_output=True, text=True, timeout=60)
        assert got.stdout.strip() == "concave_passive"
    finally:
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=60)
    s = summary(out, err)
    assert s["exit_codes"]["controller"] == 0
    assert not any(_alive(pid) for pid in s["pids"])


# ---- the launcher's command line (hippo_bringup.launch): rejected before any node starts ----

OPTIONS = ("--law", "--disturbance", "--duration", "--rate", "--mode", "--rtf", "--ax", "--ay", "--domain",
           "--namespace", "--record", "--published", "--no-governor", "--delay", "--predict", "--quiet",
           "--odom-noise", "--motor-lag", "--vehicle", "--plant-vehicle", "--mismatch", "--seed", "--design", "--estimator-noise",
           "--model-motor-lag", "--sensing", "--estimator-process", "--live", "--trajectory", "--trajectory-param",
           "--current", "--current-walk", "--thrusters", "--allocation", "--command-input", "--vision-rate",
           "--vision-delay", "--vision-sigma", "--vision-outage", "--thruster-curve", "--thruster-nmax",
           "--thruster-reverse", "--thruster-lag", "--thruster-delay")
BAD = [
    (("--law", "lqr"), "--law: unknown control law 'lqr'; valid: pd, passive, concave_passive, concave_pd, hippocampus, hippocampus_tuned"),
    (("--delay", "1.5"), "--delay must be a whole number of periods in 0..100, got '1.5'"),
    (("--odom-noise", "loud"), "--odom-noise: odometry noise 'loud': give one of none, good, tank, harsh or four "
                               "numbers 'σp,σa_deg,σv,σr_deg' >= 0 (m, deg, m/s, deg/s)"),
    (("--motor-lag", "-1"), "--motor-lag: motor lag '-1': give one time constant or 'UP,DOWN' in seconds, each in [0, 10]"),
    (("--mismatch", "0.7"), "--mismatch must be in [0, 0.6), got '0.7'"),
    (("--design", "fast"), "--design must be sampled or robust, got 'fast'"),
    (("--model-motor-lag", "x"), "--model-motor-lag: motor lag 'x': give one time constant or 'UP,DOWN' in seconds, "
                                 "each in [0, 10]"),
    (("--delay", "101"), "--delay must be a whole number of periods in 0..100, got '101'"),
    (("--delay", "-1"), "--delay must be a whole number of periods in 0..100, got '-1'"),
    (("--rate", "0"), "--rate must be a positive number, got '0'"),
    (("--rate", "-100"), "--rate must be a positive number, got '-100'"),
    (("--duration", "inf"), "--duration must be a positive number, got 'inf'"),
    (("--ax", "abc"), "--ax must be a finite number, got 'abc'"),
    (("--disturbance", "yes"), "--disturbance must be on or off, got 'yes'"),
    (("--mode", "fast"), "--mode must be lockstep or realtime, got 'fast'"),
    (("--domain", "999"), "--domain must be a whole number in 0..232, got '999'"),
    (("--sensing", "sonar"), "--sensing: sensing 'sonar': give one of ideal, mocap, vision, apriltag, vision_current or a YAML file of a profile"),
    (("--sensing", "vision", "--rate", "30"), "--sensing: sensing 'imu_rate' = 100 Hz must divide the tick rate 30 Hz or be a whole multiple of it, at most 20×"),
    (("--sensing", "vision", "--estimator-process", "fast"), "--estimator-process: estimator process noise 'fast': give "
                                                             "nominal or robust or four numbers 'σa,σj,σα,σjω' > 0 "
                                                             "(m/s², m/s³, rad/s², rad/s³)"),
    (("--trajectory", "spiral"), "--trajectory: unknown trajectory 'spiral'; families: infinity, circle, helix, "
                                 "lawnmower, waypoints, path (waypoints:FILE)"),
    (("--trajectory", "circle", "--trajectory-param", "radius=-1"), "--trajectory: trajectory 'circle': 'radius' must "
                                                                     "be > 0 (m), got -1.0"),
    (("--command-input", "wrench"), "--command-input must be motor_commands or thruster_command, got 'wrench'"),
    (("--vision-rate", "5"), "--vision-rate: the --vision-* overrides need a sensing profile other than 'ideal'"),
    (("--sensing", "vision", "--vision-sigma", "0.1"), "--vision-sigma needs 2 numbers separated by a comma, got '0.1'"),
    (("--sensing", "vision", "--vision-delay", "0.005"), "--vision-delay: sensing 'fix_delay' = 0.005 s must be a whole "
                                                         "number of ticks (1/100 s)"),
    (("--sensing", "vision", "--vision-rate", "0"), "--vision-rate: must be > 0, got '0'"),
    (("--thruster-lag", "0.05"), "--thruster-lag: the thruster overrides need a curve: --thrusters hippocampus, a "
                                 "file, or --thruster-curve"),
    (("--thrusters", "hippocampus", "--thruster-reverse", "1.5"), "--thruster-reverse: thrusters 'hippocampus*': "
                                                                  "reverse must be in (0, 1], got 1.5"),
    (("--thrusters", "hippocampus", "--thruster-delay", "x"), "--thruster-delay must be a finite number, got 'x'"),
    (("--rate",), "option --rate needs a value"),
    (("--frob",), "unknown option '--frob' (see --help)"),
]


# through the shell wrapper, a process each (about a second): one of each kind of check; every case of BAD
# goes through the launcher in-process below, with no process allowed to start
THROUGH_THE_SCRIPT = [b for b in BAD if b[0][0] in ("--law", "--design", "--delay", "--domain", "--frob")][:6]


@pytest.mark.parametrize("args,message", THROUGH_THE_SCRIPT, ids=[" ".join(a) for a, _ in THROUGH_THE_SCRIPT])
def test_bad_option_is_rejected_before_any_node(root, tmp_path, args, message):
    env = dict(os.environ, HIPPO_SKIP_SETUP="1", TMPDIR=str(tmp_path))
    p = subprocess.run([os.path.join(root, "scripts", "launch.sh"), "--quiet", *args], env=env,
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2, p.stderr
    assert p.stderr.strip() == f"launch.sh: {message}"
    assert p.stdout == ""                                   # no run, no summary
    assert not list(tmp_path.iterdir())                     # no run directory: nothing was started


@pytest.mark.parametrize("args,message", BAD, ids=[" ".join(a) for a, _ in BAD])
def test_bad_option_starts_no_process(monkeypatch, capsys, args, message):
    from hippo_bringup import launch as launcher

    def no_popen(*a, **kw):
        raise AssertionError(f"a process was started: {a}")

    monkeypatch.setattr(launcher.subprocess, "Popen", no_popen)
    monkeypatch.setattr(launcher.tempfile, "mkdtemp", no_popen)
    assert launcher.main(list(args)) == 2
    assert capsys.readouterr().err.strip() == f"launch.sh: {message}"


def test_design_options_reach_the_controller():
    """--design, --estimator-noise and --model-motor-lag become the controller's parameters and the run's
    metadata (what the node builds from them is tested in test_robust_design.py)."""
    from hippo_bringup import launch as launcher

    s = launcher.settings_from(launcher.build_parser().parse_args(
        ["--design", "robust", "--estimator-noise", "good", "--model-motor-lag", "0.05,0.03"]))
    ctl = dict(next(n for n in launcher.plan(s, "/tmp/x", None, "7") if n.name == "controller").params)
    assert (ctl["design"], ctl["estimator_noise"], ctl["model_motor_lag"]) == ("robust", "'good'", "[0.05, 0.03]")
    info = json.loads(launcher.run_info(s, "7"))
    assert (info["design"], info["estimator_noise"], info["model_motor_lag"]) == ("robust", "good", "0.05,0.03")


def test_vehicle_reaches_the_controller_the_estimator_and_the_plant():
    """--vehicle hippo3 (a bundled name, made a file path) is the controller's, the estimator's and the
    simulator's vehicle_file; --plant-vehicle overrides the simulator's only; an unknown one is rejected."""
    from hippo_bringup import launch as launcher
    from hippo_core.params import vehicle_path

    h3 = os.path.abspath(vehicle_path("hippo3"))
    s = launcher.settings_from(launcher.build_parser().parse_args(["--vehicle", "hippo3", "--sensing", "vision"]))
    nodes = {n.name: dict(n.params) for n in launcher.plan(s, "/tmp/x", None, "7")}
    assert {nodes[k]["vehicle_file"] for k in ("controller", "estimator", "simulator")} == {h3}
    s = launcher.settings_from(launcher.build_parser().parse_args(["--plant-vehicle", "hippo3"]))
    nodes = {n.name: dict(n.params) for n in launcher.plan(s, "/tmp/x", None, "7")}
    assert (nodes["simulator"]["vehicle_file"], nodes["controller"]["vehicle_file"]) == (h3, "''")
    assert json.loads(launcher.run_info(s, "7"))["plant_vehicle"] == h3
    with pytest.raises(launcher.UsageError, match="--vehicle: cannot read vehicle parameter file 'hippo4'"):
        launcher.settings_from(launcher.build_parser().parse_args(["--vehicle", "hippo4"]))


def test_command_input_reaches_the_simulator_and_the_metadata():
    from hippo_bringup import launch as launcher

    for value in ("motor_commands", "thruster_command"):
        s = launcher.settings_from(launcher.build_parser().parse_args(["--command-input", value]))
        sim = dict(next(n for n in launcher.plan(s, "/tmp/x", None, "7") if n.name == "simulator").params)
        assert sim["command_input"] == json.loads(launcher.run_info(s, "7"))["command_input"] == value


def test_thruster_overrides_reach_the_simulator_and_the_metadata(tmp_path):
    """--thruster-* replace the --thrusters profile's fields: the simulator reads the result from a profile file
    in the run's directory, the estimator and the controller's prediction count its delay, the metadata keeps
    the overrides given; without one the simulator gets the profile by name."""
    from hippo_bringup import launch as launcher
    from hippo_core.thrusters import load_thrusters, thruster_overrides

    args = ["--thrusters", "hippocampus", "--thruster-lag", "0.08", "--thruster-delay", "0.05",
            "--thruster-curve", "0.004,0.1,-0.5", "--sensing", "vision", "--predict"]
    s = launcher.settings_from(launcher.build_parser().parse_args(args))
    path = launcher.write_thruster_file(s, str(tmp_path))
    nodes = {n.name: dict(n.params) for n in launcher.plan(s, str(tmp_path), None, "7")}
    assert nodes["simulator"]["thrusters"] == launcher.yaml_string(path)
    want = thruster_overrides(load_thrusters("hippocampus"), lag=0.08, delay=0.05, curve="0.004,0.1,-0.5")
    assert load_thrusters(path).fields() == want.fields()
    assert nodes["estimator"]["command_delay_ticks"] == nodes["controller"]["predict_ticks"] == 5    # 0.05 s, not 0.11
    assert json.loads(json.loads(launcher.run_info(s, "7"))["thruster_overrides"]) == {
        "--thruster-lag": "0.08", "--thruster-delay": "0.05", "--thruster-curve": "0.004,0.1,-0.5"}
    s = launcher.settings_from(launcher.build_parser().parse_args(["--thrusters", "hippocampus"]))
    assert launcher.write_thruster_file(s, str(tmp_path / "none")) is None
    sim = dict(next(n for n in launcher.plan(s, str(tmp_path), None, "7") if n.name == "simulator").params)
    assert sim["thrusters"] == launcher.yaml_string("hippocampus")


def test_trajectory_reaches_both_nodes_and_the_metadata(tmp_path):
    """--trajectory and --trajectory-param become the reference's and the controller's trajectory parameters
    (a file made absolute) and the run's metadata."""
    from hippo_bringup import launch as launcher

    wp = tmp_path / "w.yaml"
    wp.write_text("- [0, 0, 0]\n- [3, 1, 0]\n- [5, 0, 0.5]\n")
    s = launcher.settings_from(launcher.build_parser().parse_args(
        ["--trajectory", f"waypoints:{wp}", "--trajectory-param", "speed=0.5", "--trajectory-param", "accel=0.2"]))
    nodes = {n.name: dict(n.params) for n in launcher.plan(s, "/tmp/x", None, "7")}
    for name in ("controller", "reference"):
        assert (nodes[name]["trajectory"], nodes[name]["trajectory_params"]) == (f"'waypoints:{wp}'", "'speed=0.5,accel=0.2'")
    info = json.loads(launcher.run_info(s, "7"))
    assert (info["trajectory"], info["trajectory_params"]) == (f"waypoints:{wp}", "speed=0.5,accel=0.2")
    assert info["waypoints"] == [[0, 0, 0], [3, 1, 0], [5, 0, 0.5]]     # the bag names its points without the file


def test_vision_overrides_make_the_headless_runs_profile_in_every_node():
    """--vision-rate/-delay/-sigma/-outage become the vision_* parameters of the simulator, the estimator and
    the controller (each makes its profile of them) and the run's metadata; the profile the nodes make of
    them is the one headless.sh makes of the same options."""
    import yaml

    from hippo_bringup import launch as launcher
    from hippo_experiments.headless_cli import build_parser as headless_parser
    from hippo_experiments.headless_cli import sensing_from_args
    from hippo_ros.sensors import profile_from_params, sensing_parameters

    defaults = {spec.name: spec.default for spec in sensing_parameters()}      # a parameter not given: the profile's
    every = ["--vision-rate", "5", "--vision-delay", "0.2", "--vision-sigma", "0.02,3", "--vision-outage", "0,0"]
    for given, meta in ((every, {"vision_rate": 5.0, "vision_delay": 0.2, "vision_sigma": [0.02, 3.0],
                                 "vision_outage": [0.0, 0.0]}),
                        (["--vision-rate", "5"], {"vision_rate": 5.0})):
        opts = ["--sensing", "vision", *given]
        s = launcher.settings_from(launcher.build_parser().parse_args(opts))
        nodes = {n.name: dict(n.params) for n in launcher.plan(s, "/tmp/x", None, "7")}
        want = sensing_from_args(headless_parser().parse_args(opts))
        assert want.fix_rate == 5.0
        if given is every:
            assert (want.fix_delay, want.fix_sigma_position, want.outage_every) == (0.2, 0.02, 0.0)
        for name in ("simulator", "estimator", "controller"):
            values = dict(defaults, **{k: yaml.safe_load(v) for k, v in nodes[name].items()
                                       if k == "sensing" or k.startswith("vision_")})
            assert profile_from_params(values) == want, (name, given)
        assert json.loads(json.loads(launcher.run_info(s, "7"))["vision_overrides"]) == meta


def test_run_experiment_forwards_only_options_the_launcher_knows(root):
    """Every option scripts/run_experiment.sh hands on to launch.sh as it is, launch.sh takes (its
    --vision-* options were once refused by the launcher: every such run failed)."""
    from hippo_bringup.launch import build_parser

    text = open(os.path.join(root, "scripts", "run_experiment.sh")).read()
    block = re.search(r"--odom-noise\|.*?\)\n\s*need", text, re.S).group(0)
    forwarded = set(re.findall(r"--[a-z-]+", block)) | {"--published", "--no-governor"}
    known = {o for a in build_parser()._actions for o in a.option_strings}
    assert {"--vision-rate", "--thruster-lag", "--trajectory", "--current"} <= forwarded <= known, forwarded - known
    usage = subprocess.run([os.path.join(root, "scripts", "run_experiment.sh"), "--help"], capture_output=True,
                           text=True, timeout=60).stdout
    assert all(o in usage for o in forwarded), sorted(o for o in forwarded if o not in usage)


def test_a_vision_rate_override_sets_the_fixes_of_a_run(root, tmp_path):
    """A recorded run with --vision-rate 5 --vision-outage 0,0: the fixes on vision_pose, logged at their
    stamps, come every 0.2 s (the profile's 10 Hz without the option)."""
    from ros_harness import bag_content

    bag = tmp_path / "bag"
    p = launch(root, "--law", "concave_passive", "--duration", "2", "--sensing", "vision", "--vision-rate", "5",
               "--vision-outage", "0,0", "--record", str(bag), domain=fresh_domain_id())
    out, err = p.communicate(timeout=180)
    assert p.returncode == 0, err
    stamps = sorted(bag_content(str(bag / "bag_0.mcap"))["/vision_pose"])
    assert len(stamps) >= 8 and set(_gaps(stamps)) == {200_000_000}, stamps


def _gaps(values):
    return [b - a for a, b in zip(values, values[1:])]


def test_check_law(root):
    from hippo_bringup import launch as launcher
    from hippo_core.laws import LAW_IDS

    assert launcher.main(["--check-law", *LAW_IDS]) == 0
    assert launcher.main(["--check-law", "pd", "lqr"]) == 2


def test_help_lists_every_option(root):
    p = subprocess.run([os.path.join(root, "scripts", "launch.sh"), "--help"], capture_output=True, text=True,
                       timeout=60)
    assert p.returncode == 0, p.stderr
    text = p.stdout
    assert text.startswith("usage: launch.sh ")
    for opt in OPTIONS + ("--check-law", "--help"):       # each at the start of a line of its own, with its help
        assert re.search(rf"^  (-h, )?{opt}( |$)", text, re.M), opt
    for law in ("pd", "passive", "concave_passive", "concave_pd"):
        assert law in text
    assert "examples:" in text and "HIPPO_RECORDER_NICE" in text and "exit_codes" in text
    # nothing the parser knows goes undocumented
    from hippo_bringup.launch import build_parser

    known = {s for a in build_parser()._actions for s in a.option_strings if s.startswith("--")}
    assert known == set(OPTIONS) | {"--check-law", "--help"}
    assert all(a.help for a in build_parser()._actions)


def test_run_experiment_rejects_an_unknown_law_before_any_run(root, tmp_path):
    out = tmp_path / "exp"
    p = subprocess.run([os.path.join(root, "scripts", "run_experiment.sh"), "--law", "pd,lqr", "--out", str(out)],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 2
    assert "run_experiment.sh: unknown control law 'lqr'; valid: pd, passive, concave_passive, concave_pd, hippocampus, hippocampus_tuned" in p.stderr
    assert "[experiment]" not in p.stderr and not out.exists()
