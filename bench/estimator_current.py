"""The sensing estimator's current state on the missions (docs/sensing.md §2, "A current state").

Flies mission draws of the ``missions`` preset (robust design, 100 s, the draws' current) with a
sensing profile, with and without the estimator's current state, and prints per run the tracking
error after 20 s, the estimate's position RMS and mean NEES, and the estimated current at the end
beside the truth. Usage:

    python bench/estimator_current.py [--families circle ...] [--waters still current walk]
        [--seeds 0 1] [--laws cpassive passive] [--walks 0 0.01] [--duration 100] [--sensing vision]
"""
from __future__ import annotations

import argparse

import numpy as np

from hippo_core.design import make_design
from hippo_core.sensing import load_sensing
from hippo_experiments.headless import Scenario, build, build_estimator
from hippo_experiments.mission_draws import draw_current, draw_mission


def fly(family, water, seed, law, walk, duration, sensing):
    """One run tick by tick through the classes the nodes use (Plant, Estimator, Controller), so the
    estimated current can be read; returns a dict of figures."""
    m = draw_mission(family, seed)
    cur, cwalk = draw_current(water, seed)
    prof = load_sensing(sensing).replace(estimator_current_walk=float(walk))
    sc = Scenario(law=law, mode="sampled", rate_hz=100.0, odom_noise="tank", seed=seed, duration=duration,
                  sensing=prof, design=make_design("robust"), trajectory=m["trajectory"],
                  trajectory_params=m["trajectory_params"], waypoints=m["waypoints"], current=cur,
                  current_walk=cwalk)
    ctrl, plant = build(sc)
    est = build_estimator(sc)
    ts = sc.sample_period
    n = int(round(duration / ts))
    cmd = np.zeros(4)
    err, pe, nees, sat = [], [], [], []
    tr = sc.reference
    for k in range(n + 1):
        t_ns = k * plant.period_ns
        sample = plant.sense(t_ns)
        est.step(t_ns, sample, cmd)
        z = est.x
        rs = tr.sample(t_ns / 1e9)
        out = ctrl.step(t_ns, z, np.concatenate(rs))
        cmd = np.array(out.torque)
        if k * ts >= 20.0:
            ref = rs[0]
            err.append(np.linalg.norm(plant.x[0:3] - ref))
            e = z - plant.x
            e[3:6] = (e[3:6] + np.pi) % (2 * np.pi) - np.pi
            pe.append(np.sum(e[0:3] ** 2))
            nees.append(float(e @ np.linalg.solve(est.covariance, e)))
            sat.append(out.saturated)
        plant.step(t_ns, cmd)
    return {"err": float(np.mean(err)), "pos_rms": float(np.sqrt(np.mean(pe))), "nees": float(np.mean(nees)),
            "sat": float(np.mean(sat)), "vc_hat": est.current, "vc": plant.current}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--families", nargs="+", default=["circle"])
    ap.add_argument("--waters", nargs="+", default=["still", "current"])
    ap.add_argument("--seeds", nargs="+", type=int, default=[0])
    ap.add_argument("--laws", nargs="+", default=["concave_passive", "passive"])
    ap.add_argument("--walks", nargs="+", type=float, default=[0.0, 0.01])
    ap.add_argument("--duration", type=float, default=100.0)
    ap.add_argument("--sensing", default="vision")
    a = ap.parse_args()
    print("family water seed law walk | error_m pos_rms_m nees sat | vc_hat vc")
    for fam in a.families:
        for water in a.waters:
            for seed in a.seeds:
                for law in a.laws:
                    for walk in a.walks:
                        r = fly(fam, water, seed, law, walk, a.duration, a.sensing)
                        print(f"{fam} {water} {seed} {law} {walk:g} | {r['err']:.4f} {r['pos_rms']:.4f} "
                              f"{r['nees']:.1f} {r['sat']:.2f} | {np.round(r['vc_hat'], 3)} {np.round(r['vc'], 3)}",
                              flush=True)


if __name__ == "__main__":
    main()
