"""The suite as separate processes through scripts/launch.sh: clean runs, signals, failures, and
switching the law of a running controller from a shell (scripts/param.sh)."""
import json
import os
import signal
import subprocess
import time

from launching import launch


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
               domain=171)
    out, err = p.communicate(timeout=120)
    assert p.returncode == 0, err
    s = summary(out, err)
    for key in ("sim_time_s", "wall_time_s", "real_time_factor", "ticks", "rejected_commands"):
        assert key in s
    assert s["sim_time_s"] == 3.0 and s["ticks"] == 300 and s["rejected_commands"] == 0
    assert s["exit_codes"] == {"simulator": 0, "controller": 0, "reference": 0}
    assert s["law"] == "concave_pd" and s["disturbance"] == "on"
    assert not any(_alive(pid) for pid in s["pids"])


def test_sigterm_stops_every_node(root):
    p = launch(root, "--duration", "1000", domain=172)
    time.sleep(6.0)
    p.send_signal(signal.SIGTERM)
    out, err = p.communicate(timeout=60)
    assert p.returncode == 130, err
    s = summary(out, err)
    assert s["interrupted"] is True
    assert s["exit_codes"]["controller"] == 0 and s["exit_codes"]["reference"] == 0
    assert not any(_alive(pid) for pid in s["pids"])


def test_failing_node_fails_the_run(root):
    p = launch(root, "--ax", "1000", "--duration", "5", domain=173)    # out of the reference's range
    out, err = p.communicate(timeout=120)
    assert p.returncode != 0
    s = summary(out, err)
    assert s["exit_codes"]["reference"] not in (0, None)
    assert "reference" in err and "failed" in err
    log = open(os.path.join(s["run_dir"], "reference.log")).read()
    assert "ax" in log and "out of range" in log
    assert not any(_alive(pid) for pid in s["pids"])


def test_bad_arguments(root):
    p = launch(root, "--law", "lqr", domain=174)
    out, err = p.communicate(timeout=30)
    assert p.returncode == 2 and "unknown control law 'lqr'; valid: pd, passive, concave_passive, concave_pd" in err
    p = launch(root, "--rate", "0", domain=174)
    out, err = p.communicate(timeout=30)
    assert p.returncode == 2 and "--rate must be a positive number" in err


def test_switch_law_from_a_shell(root):
    domain = 175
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
        assert bad.returncode == 1 and "valid values: pd, passive, concave_passive, concave_pd" in bad.stderr
        got = subprocess.run([param, "get", "/controller", "control_law"], env=env, capture_output=True, text=True, timeout=60)
        assert got.stdout.strip() == "concave_passive"
    finally:
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=60)
    s = summary(out, err)
    assert s["exit_codes"]["controller"] == 0
    assert not any(_alive(pid) for pid in s["pids"])
