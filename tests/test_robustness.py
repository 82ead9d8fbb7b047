"""scripts/robustness.sh (issue 10's campaign): the quick preset end to end, the statistics, the targets."""
import csv
import dataclasses
import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from hippo_core.design import SampledDesign, noise_sigmas
from hippo_experiments import robustness as rb
from hippo_experiments.campaign import STORE_FILE

QUICK = [c.name for c in rb.QUICK_CONDITIONS]
LABELS = ("PD", "Passive", "C-Passive")


def _run(out, *extra, timeout=600):
    return subprocess.run([sys.executable, "-m", "hippo_experiments.robustness", "--preset", "quick", "--out",
                           str(out), *extra], capture_output=True, text=True, timeout=timeout)


def _store_lines(out):
    with open(os.path.join(out, "store", STORE_FILE)) as fh:
        return [json.loads(l) for l in fh if l.strip()]


def test_quick_preset_end_to_end_report_only_and_changes(tmp_path):
    first = _run(tmp_path)
    assert first.returncode == 0, first.stderr
    n_jobs = 3 * sum(len(c.seeds()) for c in rb.QUICK_CONDITIONS)
    assert n_jobs == 24 and f"{n_jobs} done, 0 failed" in first.stderr
    table = first.stdout
    blocks = table.split("targets:")[0]
    for name in QUICK:                                         # every condition, every law
        assert f"\n{name} " in blocks
    law_col = [l[21:31].strip() for l in blocks.splitlines() if len(l) > 31]
    for lab in LABELS:
        assert law_col.count(lab) == len(QUICK)
    # the verdicts of today's (sampled) design on the quick preset, each for a reason: tank noise drives
    # it into saturation and off the curve, a known 50 ms motor lag is beyond it (docs/reality.md, issue 10)
    verdicts = _verdicts(table)
    assert verdicts[("none", "median")] and verdicts[("mismatch0.2_dist", "max")]
    assert not any(verdicts[(c, k)] for c, k in (("tank", "median"), ("tank", "sat_median"), ("tank_dist", "median"),
                                                 ("tank_dist", "win"), ("lag50_known", "median")))

    rows = list(csv.DictReader(open(tmp_path / "robustness.csv")))
    assert {(r["condition"], r["law"]) for r in rows} == {(c, l) for c in QUICK for l in rb.LAWS}
    draws = list(csv.DictReader(open(tmp_path / "draws.csv")))
    assert len(draws) == n_jobs
    rep = json.load(open(tmp_path / "robustness.json"))
    assert rep["preset"] == "quick" and rep["laws"] == list(rb.LAWS) and rep["n_runs"] == n_jobs
    assert (tmp_path / "robustness.png").read_bytes()[:4] == b"\x89PNG"

    # the statistics and the win fraction follow from the per-draw errors
    for c in QUICK:
        errs = {l: {int(d["seed"]): float(d["error"]) for d in draws if d["condition"] == c and d["law"] == l}
                for l in rb.LAWS}
        seeds = sorted(errs["concave_passive"])
        wins = sum(errs["concave_passive"][s] < min(errs["pd"][s], errs["passive"][s]) for s in seeds)
        w = rep["win"][c]
        assert 0.0 <= w["fraction"] <= 1.0 and w["draws"] == len(seeds) and w["wins"] == wins
        assert w["fraction"] == pytest.approx(wins / len(seeds))
        for l in rb.LAWS:
            v = np.array(list(errs[l].values()))
            st = rep["stats"][c][l]
            assert st["n"] == len(v)
            assert st["median"] == pytest.approx(float(np.median(v)), rel=1e-9)
            assert st["max"] == pytest.approx(float(v.max()), rel=1e-9)
            assert st["p90"] == pytest.approx(float(np.percentile(v, 90)), rel=1e-9)
            row = next(r for r in rows if r["condition"] == c and r["law"] == l)
            assert float(row["median"]) == pytest.approx(st["median"], rel=1e-9)
    for t in rep["targets"]:
        assert t["condition"] in QUICK and isinstance(t["pass"], bool)

    # --report-only: the same tables from the store, nothing runs
    before = _store_lines(tmp_path)
    again = _run(tmp_path, "--report-only")
    assert again.returncode == 0, again.stderr
    assert again.stdout == table
    assert f"report from {tmp_path / 'store'}: {n_jobs} of {n_jobs} runs" in again.stderr
    assert "done" not in again.stderr and _store_lines(tmp_path) == before

    # more draws: only the new seeds run; a changed design option recomputes every run
    more = _run(tmp_path, "--draws", "3")
    assert more.returncode == 0, more.stderr
    assert "9 done, 0 failed, 0 retried, 24 skipped" in more.stderr     # 3 random conditions x 1 seed x 3 laws
    changed = _run(tmp_path, "--design", "robust")
    assert changed.returncode == 0, changed.stderr
    assert "24 done, 0 failed, 0 retried, 0 skipped" in changed.stderr
    # the robust design meets every target of the quick conditions but the saturation fraction: 25 s runs
    # weigh the start's saturated seconds four times as much as the targets' 100 s runs (0.09 there)
    robust = _verdicts(changed.stdout)
    assert len(robust) == 9 and [k for k, ok in robust.items() if not ok] == [("tank", "sat_median")], robust
    recs = _store_lines(tmp_path)
    assert len(recs) == 24 + 9 + 24 and len({r["key"] for r in recs}) == len(recs)


_KINDS = {"saturation fraction median": "sat_median", "best in": "win", "max <=": "max", "median <=": "median"}


def _verdicts(table):
    """{(condition, kind): passed} from the targets block that robustness.sh prints."""
    out = {}
    for line in table.split("targets:")[1].splitlines():
        line = line.strip()
        if not line.startswith(("[PASS]", "[FAIL]")):
            continue
        cond = line.split()[1]
        kind = next(k for text, k in _KINDS.items() if text in line)
        out[(cond, kind)] = line.startswith("[PASS]")
    return out


def test_statistics_and_win_fraction():
    rows = []
    errs = {0: (0.3, 0.2, 0.1), 1: (0.3, 0.05, 0.1), 2: (0.3, 0.1, 0.1), 3: (math.inf, 0.2, 0.15)}  # pd, passive, cp
    for seed, e in errs.items():
        for law, v in zip(rb.LAWS, e):
            rows.append({"condition": "c", "seed": seed, "law": law, "error": v, "saturation": 0.5,
                         "failed": v == math.inf})
    rows.append({"condition": "c", "seed": 4, "law": "pd", "error": 0.1, "saturation": 0.1, "failed": False})
    stats, win = rb.statistics(rows, ["c"], rb.LAWS)
    assert win["c"] == {"draws": 4, "wins": 2, "fraction": 0.5}     # seed 2 is a tie: not a win; seed 4 incomplete
    assert stats["c"]["concave_passive"]["median"] == pytest.approx(0.1)
    assert stats["c"]["pd"]["max"] == math.inf and stats["c"]["pd"]["failed"] == 1 and stats["c"]["pd"]["n"] == 5
    assert stats["c"]["passive"]["p90"] == pytest.approx(np.percentile([0.2, 0.05, 0.1, 0.2], 90))
    assert stats["c"]["pd"]["median"] == pytest.approx(0.3)           # [0.1, 0.3, 0.3, 0.3, inf]
    assert stats["c"]["pd"]["p90"] == math.inf
    assert rb._stat([0.1, 0.2, math.inf], 50) == 0.2 and rb._stat([0.1, math.inf], 50) == math.inf


def test_targets_pass_and_fail():
    def st(pd, p, cp, sat=0.05):
        return {l: {"median": m, "max": 2 * m, "p90": m, "sat_median": sat, "n": 1, "failed": 0}
                for l, m in zip(rb.LAWS, (pd, p, cp))}

    stats = {"none": st(0.17, 0.1, 0.017), "good": st(0.18, 0.11, 0.0215), "tank": st(0.2, 0.1, 0.02, sat=0.2)}
    win = {"tank": {"fraction": 0.9}}
    ev = {(t.condition, t.kind): rb.evaluate_target(t, stats, win) for t in rb.TARGETS if t.condition in stats}
    assert ev[("none", "median")]["pass"]
    assert not ev[("good", "within")]["pass"]                       # C-Passive 26 % above its noise-free figure
    assert ev[("good", "within")]["measured"] == pytest.approx(0.0215 / 0.017 - 1)
    assert ev[("tank", "median")]["pass"] and not ev[("tank", "sat_median")]["pass"]
    assert not ev[("tank", "win")]["pass"] and ev[("tank", "win")]["measured"] == 0.9


def test_design_options_are_headless_options():
    from hippo_experiments import headless_cli

    argv = ["--guidance", "velocity", "--guidance-gain", "2", "--derivative-filter", "0.02",
            "--estimator-noise", "tank", "--no-governor"]
    ns = rb.build_parser().parse_args(argv)
    d = rb.design_from_args(ns)
    assert d.guidance == "velocity" and d.guidance_gain == 2.0 and d.derivative_filter == 0.02
    assert d.estimator_noise == noise_sigmas("tank") and d.governor is False
    hp = headless_cli.build_parser()                           # the very design headless.sh builds
    assert d == headless_cli.design_from_args(hp.parse_args(argv))
    lagged = rb.design_from_args(ns, 0.05)
    assert lagged == headless_cli.design_from_args(hp.parse_args(argv + ["--model-motor-lag", "0.05"]))
    robust = rb.design_from_args(rb.build_parser().parse_args(["--design", "robust"]))
    assert robust == headless_cli.design_from_args(hp.parse_args(["--design", "robust"]))
    assert rb.design_from_args(rb.build_parser().parse_args([])) == SampledDesign()
    assert not rb.design_from_args(rb.build_parser().parse_args(["--published"])).enabled
    bad = subprocess.run([sys.executable, "-m", "hippo_experiments.robustness", "--guidance", "nope"],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "--guidance" in bad.stderr      # headless.sh's own choices


def test_conditions_jobs_and_the_assumed_motor_lag():
    c = rb.Condition("x", odom_noise="tank", motor_lag="0.05", model_motor_lag=0.025, draws=3)
    js = rb.jobs([c, rb.Condition("y")], rb.LAWS, {"duration": 25.0},
                 design_of=rb.design_factory(rb.build_parser().parse_args([])))
    assert len(js) == 3 * 3 + 3                                     # a condition without randomness: one draw
    by = {(j.condition, j.seed, j.law): j.scenario for j in js}
    s = by[("x", 2, "concave_passive")]
    assert s.seed == 2 and s.odom_noise == "tank" and s.motor_lag == "0.05" and s.mode == "sampled"
    assert s.design.model_motor_lag == (0.025, 0.025)              # the controller's assumed lag
    assert by[("y", 0, "pd")].design.model_motor_lag == (0.0, 0.0)
    plain = rb.jobs([c], ("passive",), {"duration": 25.0})           # without design_of: the base design + lag
    assert plain[0].scenario.design == dataclasses.replace(SampledDesign(), model_motor_lag=(0.025, 0.025))
    ns = rb.build_parser().parse_args(["--motor-lag", "0.05", "--model-motor-lag", "plant", "plant*0.5", "0",
                                       "--odom-noise", "none", "tank", "--disturbance", "both"])
    conds = rb.custom_conditions(ns)
    assert len(conds) == 3 * 2 * 2 and len({c.name for c in conds}) == len(conds)
    assert sorted({c.model_motor_lag for c in conds}) == [0.0, 0.025, 0.05]
    targets = {c.name: c for c in rb.TARGET_CONDITIONS}
    assert targets["all_dist"].model_motor_lag == 0.025 and targets["all_dist_50Hz"].rate_hz == 50.0
    assert sum(3 * len(c.seeds()) for c in rb.TARGET_CONDITIONS) == 798


def test_the_estimator_process_option_reaches_every_sensed_run():
    """--estimator-process was accepted and ignored by a custom grid (its runs took 'nominal'): it reaches
    the custom grid's runs, and replaces a preset's where the vehicle senses for itself."""
    ns = rb.build_parser().parse_args(["--sensing", "vision", "--estimator-process", "robust"])
    (c,) = rb.custom_conditions(ns)
    (j,) = rb.jobs([c], ("passive",), {"duration": 25.0})[:1]
    assert c.estimator_process == "robust" and j.scenario.estimator_process == "robust"
    assert rb.custom_conditions(rb.build_parser().parse_args(["--sensing", "vision"]))[0].estimator_process == "nominal"



def test_the_vision_overrides_reach_every_sensed_run_as_in_headless(capsys):
    """--vision-rate/-delay/-sigma/-outage (headless.sh's options, robustness.sh lacked them): each sensed
    run gets headless.sh's profile for the same options; an ideal run is untouched; the preset's runs without
    random outages keep none; no sensed condition, or a bad value, is an error before any run."""
    from hippo_core.sensing import load_sensing, sensing_overrides
    from hippo_experiments import headless_cli

    over = ["--vision-rate", "5", "--vision-delay", "0.2", "--vision-sigma", "0.1,3", "--vision-outage", "30,2"]
    ns = rb.build_parser().parse_args(["--sensing", "vision", "ideal"] + over)
    conds = rb.with_vision_overrides(rb.custom_conditions(ns), ns)
    by = {c.sensing: c for c in conds}
    want = headless_cli.sensing_from_args(headless_cli.build_parser().parse_args(["--sensing", "vision"] + over))
    got = rb.jobs([by["vision"]], ("passive",), {"duration": 25.0})[0].scenario.sensing
    assert got == dataclasses.replace(want, outage_window=(0.0, 0.0)) and got != load_sensing("vision")
    assert (got.fix_rate, got.fix_delay, got.outage_every) == (5.0, 0.2, 30.0)
    assert by["ideal"].vision == () and "--vision-rate 5" in by["vision"].describe()
    preset = {c.name: c for c in rb.with_vision_overrides(rb.preset_conditions("sensing", ns)[0], ns)}
    steady = preset["vision_steady"].sensing_profile()
    assert steady.fix_rate == 5.0 and steady.outage_every == 0.0
    assert preset["vision"].sensing_profile() == sensing_overrides(load_sensing("vision"), 5, 0.2, "0.1,3", "30,2")
    assert rb.main(["--odom-noise", "tank", "--vision-rate", "5", "--draws", "1"]) == 2
    assert "--vision-* overrides need" in capsys.readouterr().err
    assert rb.main(["--sensing", "vision", "--vision-sigma", "0.1", "--draws", "1"]) == 2
    assert "--vision-sigma M,DEG" in capsys.readouterr().err



# ---- issue 22: the missions preset -----------------------------------------------------------

def test_mission_draws_are_seeded_feasible_and_inside_the_box():
    from hippo_experiments import mission_draws as md
    from hippo_experiments.headless import Scenario

    for fam in md.FAMILIES:
        draws = [md.draw_mission(fam, seed) for seed in range(4)]
        md._draw.cache_clear()                                     # drawn again from the seed, not the cache
        assert [md.draw_mission(fam, seed) for seed in range(4)] == draws
        assert len({(d["trajectory_params"], d["waypoints"]) for d in draws}) == 4   # another seed, another mission
        for d in draws:
            s = Scenario(mode="sampled", trajectory=d["trajectory"], trajectory_params=d["trajectory_params"],
                         waypoints=d["waypoints"])
            s.validate()
            f = s.reference.feasibility()                          # the library's own report, from the Scenario
            assert max(f.speed_fraction, f.lateral_fraction, f.vertical_fraction, f.combined_fraction) <= md.FEASIBLE
            assert f.vertical_fraction == pytest.approx(d["vertical_fraction"], abs=1e-4)
            assert f.combined_fraction == pytest.approx(d["combined_fraction"], abs=1e-4)
            assert f.speed_fraction == pytest.approx(d["speed_fraction"], abs=1e-4)
            if fam == "waypoints":
                pts = np.array(d["waypoints"])
                assert np.all(pts >= [b[0] for b in md.BOX]) and np.all(pts <= [b[1] for b in md.BOX])
                assert d["waypoints"][0] == d["waypoints"][-1] == (0.0, 0.0, 0.0)   # closed: it repeats
            else:
                x = s.reference.sample_many(np.linspace(0.0, 100.0, 2001))[:, 0:3]
                assert np.all(x[:, 2] >= -1e-9) and np.all(x[:, 2] <= md.BOX[2][1] + 1e-9)   # under water, < 2 m
    cur = {w: md.draw_current(w, 3) for w in md.WATERS}
    assert cur["still"] == ("", "") and cur["current"][0] == cur["walk"][0] and cur["walk"][1] == md.WALK
    assert float(cur["current"][0].split(",")[0]) == md.CURRENT_SPEED
    assert md.draw_current("current", 4) != cur["current"]        # the heading is the seed's


def test_a_mission_is_the_same_for_every_law_and_travels_to_the_workers(tmp_path):
    import pickle

    from hippo_core.trajectories import make_trajectory

    conds = [c for c in rb.MISSION_CONDITIONS if c.family in ("waypoints", "helix")]
    conds = [dataclasses.replace(c, draws=2) for c in conds]
    js = rb.jobs(conds, rb.LAWS, {"duration": 25.0})
    assert len(js) == len(conds) * 2 * 3
    by = {}
    for j in js:
        by.setdefault((j.condition, j.seed), []).append(j)
    for (cond, seed), group in by.items():
        assert [j.law for j in group] == list(rb.LAWS)
        first = dataclasses.replace(group[0].scenario, law="x")
        assert all(dataclasses.replace(j.scenario, law="x") == first for j in group)   # all but the law
        assert all(j.mission == group[0].mission for j in group)
        s = group[0].scenario
        assert s.odom_noise == "tank" and s.seed == seed and (s.current != "") == (not cond.endswith("still"))
    # one seed's mission is the same in every water, its current is not
    fam = {(j.condition.split("_")[0], j.seed): j.scenario for j in js if j.condition.endswith("walk")}
    for j in js:
        w = fam[(j.condition.split("_")[0], j.seed)]
        assert (j.scenario.trajectory_params, j.scenario.waypoints) == (w.trajectory_params, w.waypoints)
    # a Scenario carries its points, not a file: it pickles, and rebuilds the very spline of the same points in a file
    s = next(j.scenario for j in js if j.scenario.waypoints)
    back = pickle.loads(pickle.dumps(s))
    assert back == s and np.array_equal(back.reference.description, s.reference.description)
    f = tmp_path / "w.csv"
    f.write_text("x,y,z\n" + "".join(",".join(repr(c) for c in p) + "\n" for p in s.waypoints))
    from_file = make_trajectory(f"waypoints:{f}", s.trajectory_params)
    assert np.array_equal(from_file.description, s.reference.description)
    # bad points as data: a clear error naming the point, before anything runs
    from hippo_experiments.headless import ScenarioError
    bad = dataclasses.replace(s, waypoints=s.waypoints[:2] + ((float("nan"), 0.0, 0.0),) + s.waypoints[3:])
    with pytest.raises(ScenarioError, match="inline waypoints, point 2: not finite"):
        bad.validate()
    with pytest.raises(ScenarioError, match="belong to the trajectory 'waypoints'"):
        dataclasses.replace(s, trajectory="circle", trajectory_params=()).validate()


def test_missions_preset_end_to_end(tmp_path):
    out = tmp_path / "m"
    r = subprocess.run([sys.executable, "-m", "hippo_experiments.robustness", "--preset", "missions", "--draws", "1",
                        "--duration", "22", "--out", str(out)], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    n = len(rb.MISSION_CONDITIONS) * 3
    assert f"{n} done, 0 failed" in r.stderr
    verdicts = _verdicts(r.stdout)
    for c in rb.MISSION_CONDITIONS:                                 # every family and water, with its targets
        assert f"\n{c.name} " in r.stdout.split("targets:")[0]
        assert (c.name, "win") in verdicts and (c.name, "median") in verdicts
        assert ((c.name, "max") in verdicts) == (c.water != "still")
    assert "targets are issue 22's" in r.stdout
    rep = json.load(open(out / "robustness.json"))
    assert rep["design"]["preset"] == "robust" and rep["preset"] == "missions"
    missions = json.load(open(out / "missions.json"))
    assert len(missions) == len(rb.MISSION_CONDITIONS)
    draws = list(csv.DictReader(open(out / "draws.csv")))
    assert len(draws) == n and all(d["trajectory"] == d["condition"].split("_")[0] for d in draws)
    wp = next(m for m in missions if m["family"] == "waypoints")
    assert wp["waypoints"] and "--trajectory waypoints:" in wp["rerun"]
    assert os.path.isfile(wp["rerun"].split("--trajectory waypoints:")[1].split()[0])
    assert (out / "robustness.png").read_bytes()[:4] == b"\x89PNG"


def test_missions_preset_takes_the_vehicles_own_senses(tmp_path):
    ns = rb.build_parser().parse_args(["--preset", "missions", "--sensing", "ideal", "vision", "--draws", "3"])
    conds, duration = rb.preset_conditions("missions", ns)
    n = len(rb.MISSION_CONDITIONS)
    assert duration == 100.0 and len(conds) == 2 * n and len({c.name for c in conds}) == 2 * n
    sensed = [c for c in conds if c.sensing == "vision"]
    assert len(sensed) == n and all(c.name.endswith("_vision") and c.draws == 3 for c in sensed)
    (j,) = rb.jobs(sensed[:1], ("concave_passive",), {"duration": 25.0})[:1]
    plain = rb.jobs(conds[:1], ("concave_passive",), {"duration": 25.0})[0]
    assert j.scenario.sensing_profile.name == "vision" and j.mission["trajectory"] == plain.mission["trajectory"]
    assert j.scenario.trajectory_params == plain.scenario.trajectory_params     # the same draw, sensed
    targets = rb.mission_targets(conds)
    assert {t.condition for t in targets} == {c.name for c in conds}
    ns = rb.build_parser().parse_args(["--preset", "missions", "--families", "waypoints", "helix"])
    conds, _ = rb.preset_conditions("missions", ns)                 # one family's conditions, every water
    assert sorted(c.name for c in conds) == sorted(f"{f}_{w}" for f in ("helix", "waypoints") for w in rb.WATERS)
    with pytest.raises(ValueError, match="--families belongs to --preset missions"):
        rb.preset_conditions("quick", ns)
    ns = rb.build_parser().parse_args(["--preset", "missions", "--families", "circle", "--rate", "100", "50"])
    conds, _ = rb.preset_conditions("missions", ns)                 # the same draws at 50 Hz, named so
    assert [(c.name, c.rate_hz) for c in conds if c.water == "still"] == [("circle_still", 100.0),
                                                                          ("circle_still_50Hz", 50.0)]
    assert rb.main(["--preset", "missions", "--families", "circle", "--rate", "50", "--draws", "1", "--law", "pd",
                    "--duration", "1", "--report-only", "--out", str(tmp_path / "m")]) in (0, 1)   # not a usage error
