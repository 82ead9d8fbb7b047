"""Measurement: the vertical limit of docs/trajectories.md §4 in closed loop, as the circles check a_max(V).

Steady straight climbs are helices wide enough that their turn costs nothing (radius 6 m): at 3-D speed V
and flight-path angle γ (descending), horizontal speed V cos γ and pitch 2πR tan γ. Per (V, γ): the
feasibility report's vertical fraction (the pitch torque over what the motors have after the thrust) and
the closed loop's mean error after 20 s and saturated share, Passive and C-Passive, robust design,
``tank`` noise, 100 Hz, seed 0.
Run: scripts/bench.sh climb_envelope   (HIPPO_BENCH_DURATION 60 s)
"""
import json
import math
import os
import sys

from hippo_core.design import make_design
from hippo_experiments.headless import Scenario, run_many

DURATION = float(os.environ.get("HIPPO_BENCH_DURATION", "60"))
LAWS = ("passive", "concave_passive")
RADIUS = 6.0
CASES = [(0.5, g) for g in (30, 40, 45, 50, 55, 60)] + [(1.0, g) for g in (15, 20, 25, 30, 35)]


def scenario(V, gamma_deg, law):
    g = math.radians(gamma_deg)
    params = (f"radius={RADIUS:g}", f"speed={V * math.cos(g):.6g}", f"pitch={2 * math.pi * RADIUS * math.tan(g):.6g}")
    return Scenario(law=law, mode="sampled", duration=DURATION, design=make_design("robust"), odom_noise="tank",
                    trajectory="helix", trajectory_params=params, log_rate_hz=1.0)


def main():
    scen = [scenario(V, g, law) for V, g in CASES for law in LAWS]
    res = run_many(scen, keep_results=True)
    rows = []
    for i, (V, g) in enumerate(CASES):
        f = scen[2 * i].reference.feasibility()
        row = {"speed": V, "gamma_deg": g, "vertical_fraction": round(f.vertical_fraction, 3),
               "lateral_fraction": round(f.lateral_fraction, 3)}
        for j, law in enumerate(LAWS):
            m = res[2 * i + j].metrics
            row[law] = {"mean_after_20s": m["mean_after_20s"], "saturation_fraction": m["saturation_fraction"]}
        rows.append(row)
    print(json.dumps({"duration_s": DURATION, "radius_m": RADIUS, "rows": rows}))
    lines = ["| V (m/s) | γ (deg) | vertical fraction | Passive error / sat. | C-Passive error / sat. |", "|---" * 5 + "|"]
    for r in rows:
        lines.append(f"| {r['speed']:g} | {r['gamma_deg']} | {100 * r['vertical_fraction']:.0f} % | "
                     + " | ".join(f"{r[law]['mean_after_20s']:.4f} / {r[law]['saturation_fraction']:.2f}" for law in LAWS)
                     + " |")
    print("\n".join(lines), file=sys.stderr)


if __name__ == "__main__":
    main()
