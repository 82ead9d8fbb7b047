"""scripts/sweep.sh: a small grid end to end (jobs on every core, table, CSV/JSON, heat maps)."""
import csv
import json
import subprocess
import sys

from hippo_experiments.sweep import cells, grid, run_sweep


def test_sweep_small_grid(tmp_path):
    out = subprocess.run([sys.executable, "-m", "hippo_experiments.sweep", "--ax", "2,4", "--ay", "4,8",
                          "--disturbance", "both", "--duration", "30", "--out", str(tmp_path), "--json"],
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    recs = [json.loads(l) for l in out.stdout.strip().splitlines()]
    assert len(recs) == 2 * 2 * 2 * 3
    assert {(r["ax"], r["ay"], r["disturbance"], r["law"]) for r in recs} == {
        (a, b, d, l) for a in (2.0, 4.0) for b in (4.0, 8.0) for d in ("off", "on") for l in ("pd", "passive", "concave_passive")}
    rows = list(csv.DictReader(open(tmp_path / "sweep.csv")))
    assert len(rows) == 24 and "peak_ref_speed" in rows[0]
    for name in ("sweep_dist-off_100Hz.png", "sweep_dist-on_100Hz.png"):
        assert (tmp_path / name).read_bytes()[:4] == b"\x89PNG"
    cl = json.load(open(tmp_path / "cells.json"))
    assert len(cl) == 8
    # without disturbance, on these feasible references, the sampled-data C-Passive wins every cell
    assert all(c["winner"] == "concave_passive" for c in cl if c["disturbance"] == "off")
    assert "winner" in out.stderr


def test_sweep_accepts_any_executor():
    """The jobs are independent: any object with map() runs them (here: the builtin, serially)."""
    class Serial:
        def map(self, fn, items, chunksize=1):
            return map(fn, items)

    sc = grid([3.0], [6.0], [False], [200.0], ["pd", "concave_passive"], duration=25.0)
    res = run_sweep(sc, executor=Serial())
    c = cells(res)
    assert len(c) == 1 and c[0]["winner"] == "concave_passive"
    assert 0.8 < c[0]["peak_ref_speed"] < 1.0


def test_sweep_rejects_unknown_law():
    out = subprocess.run([sys.executable, "-m", "hippo_experiments.sweep", "--law", "pd,lqr"], capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 2 and "unknown control law 'lqr'" in out.stderr


def test_sweep_takes_the_sensing_profile():
    """--sensing reaches every run of the grid (the summary names it); a bad profile is an error first."""
    class Serial:
        def map(self, fn, items, chunksize=1):
            return map(fn, items)

    from hippo_core.design import make_design

    sc = grid([4.0], [8.0], [False], [100.0], ["concave_passive"], duration=25.0, design=make_design("robust"),
              sensing="vision", log_rate_hz=1.0)
    res = run_sweep(sc, executor=Serial())
    assert res[0]["sensing"] == "vision" and res[0]["mean_after_20s"] < 0.1
    out = subprocess.run([sys.executable, "-m", "hippo_experiments.sweep", "--sensing", "sonar"], capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 2 and "sensing 'sonar'" in out.stderr
