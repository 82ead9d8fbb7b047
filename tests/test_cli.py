"""scripts/headless.sh: JSON output, the comparison, files, and clear errors for bad input."""
import json
import os
import subprocess
import sys

import pytest
import yaml

KEYS = {"law", "disturbance", "mode", "rate_hz", "duration_s", "rms", "mean_after_20s", "max_after_20s",
        "mean_last_20s", "saturation_fraction"}


def cli(*args, timeout=600):
    return subprocess.run([sys.executable, "-m", "hippo_experiments.headless_cli", *args],
                          capture_output=True, text=True, timeout=timeout)


def test_script_json_last_line(root):
    out = subprocess.run([os.path.join(root, "scripts", "headless.sh"), "--law", "concave_passive",
                          "--disturbance", "on", "--duration", "21", "--json"],
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    rec = json.loads(out.stdout.strip().splitlines()[-1])
    assert KEYS <= set(rec)
    assert rec["law"] == "concave_passive" and rec["disturbance"] == "on" and rec["mode"] == "paper"
    assert rec["duration_s"] == 21.0 and rec["steps"] == 210000
    assert 0 < rec["mean_after_20s"] < 0.2 and 0.0 <= rec["saturation_fraction"] <= 1.0
    assert "100%" in out.stderr          # progress on stderr


def test_compare_json_one_line_per_run():
    out = cli("--compare", "--mode", "sampled", "--rate", "200", "--duration", "2", "--json")
    assert out.returncode == 0, out.stderr
    recs = [json.loads(line) for line in out.stdout.strip().splitlines()]
    assert [(r["law"], r["disturbance"]) for r in recs] == [
        ("pd", "off"), ("passive", "off"), ("concave_passive", "off"),
        ("pd", "on"), ("passive", "on"), ("concave_passive", "on")]
    assert all(r["mode"] == "sampled" and r["rate_hz"] == 200.0 and r["mean_after_20s"] is None for r in recs)
    assert "C-Passive" in out.stderr     # the table goes to stderr with --json


def test_out_and_figures(tmp_path):
    out = cli("--law", "pd", "--mode", "sampled", "--duration", "3", "--out", str(tmp_path), "--format", "csv",
              "--figures", "--quiet")
    assert out.returncode == 0, out.stderr
    csv = tmp_path / "pd_nodist_sampled_100Hz.csv"
    lines = csv.read_text().splitlines()
    assert lines[0].startswith("t,x,y,z,") and len(lines) == 302
    pngs = sorted(p.name for p in tmp_path.glob("*.png"))
    assert len(pngs) == 2
    for p in tmp_path.glob("*.png"):
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 10000
    assert json.loads((tmp_path / "summary.json").read_text())[0]["law"] == "pd"


@pytest.mark.parametrize("args,match", [
    (["--law", "lqr"], "invalid choice: 'lqr' (choose from"),
    (["--rate", "0"], "--rate must be positive"),
    (["--rate", "-100"], "--rate must be positive"),
    (["--step", "abc"], "--step must be a number"),
    (["--duration", "0"], "--duration must be positive"),
    (["--mode", "sampled", "--rate", "100", "--duration", "0.015"], "not a whole number of control periods"),
])
def test_bad_arguments(args, match):
    out = cli(*args)
    assert out.returncode == 2
    assert match in out.stderr


def test_bad_vehicle_file(tmp_path):
    from hippo_core.params import DEFAULT_VEHICLE_FILE

    doc = yaml.safe_load(open(DEFAULT_VEHICLE_FILE))
    del doc["vehicle"]["mass"]
    p = tmp_path / "nomass.yaml"
    p.write_text(yaml.safe_dump(doc))
    out = cli("--vehicle", str(p), "--duration", "1")
    assert out.returncode == 2 and "missing entry 'mass'" in out.stderr and str(p) in out.stderr
    doc = yaml.safe_load(open(DEFAULT_VEHICLE_FILE))
    doc["vehicle"]["inertia"]["value"][2] *= -1.0                  # a negative I_z
    p.write_text(yaml.safe_dump(doc))
    out = cli("--vehicle", str(p), "--duration", "1")
    assert out.returncode == 2 and "inertia[z]" in out.stderr


def test_custom_vehicle_file_is_used(tmp_path):
    from hippo_core.params import DEFAULT_VEHICLE_FILE

    doc = yaml.safe_load(open(DEFAULT_VEHICLE_FILE))
    doc["actuators"]["motor_limit"]["value"] = 1.0
    p = tmp_path / "weak.yaml"
    p.write_text(yaml.safe_dump(doc))
    a = json.loads(cli("--law", "pd", "--duration", "5", "--json", "--quiet").stdout.splitlines()[-1])
    b = json.loads(cli("--law", "pd", "--duration", "5", "--json", "--quiet", "--vehicle", str(p)).stdout.splitlines()[-1])
    assert b["saturation_fraction"] > a["saturation_fraction"]


def test_help_explains_modes():
    out = cli("--help")
    assert out.returncode == 0
    assert "Bogacki-Shampine" in out.stdout and "--compare" in out.stdout and "saturation_fraction" in out.stdout
