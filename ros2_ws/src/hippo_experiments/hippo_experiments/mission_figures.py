"""The README's pictures of the mission families (docs/trajectories.md §1): one headless run per law of
each family's mission of docs/trajectories.md §5, drawn by ``figures.mission_figure``.

Run: scripts/mission_figures.sh [OUT_DIR]   (default docs/img: mission-circle.png, ... -waypoints.png)
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile

from hippo_core.design import make_design
from hippo_core.laws import LAW_LABELS

from .figures import mission_figure
from .headless import Scenario, run_many

LAWS = ("pd", "passive", "concave_passive")
BOX = "x,y,z\n0,0,0\n6,1,0.3\n7,5,0.6\n1,4,0.3\n0,0,0\n"      # §5's closed box of waypoints (m, map_ned)


def missions(tmp: str) -> dict:
    """family → (title, trajectory, its parameters): the missions of docs/trajectories.md §5."""
    wp = os.path.join(tmp, "box.csv")
    with open(wp, "w") as fh:
        fh.write(BOX)
    return {"circle": ("circle, radius 3 m at 0.8 m/s", "circle", ("radius=3", "speed=0.8")),
            "helix": ("helix, radius 2 m at 0.6 m/s, 0.05 m/s down", "helix", ("radius=2", "speed=0.6", "pitch=1.0472")),
            "lawnmower": ("lawnmower, 4 legs of 8 m, 1.5 m turns at 0.7 m/s", "lawnmower",
                          ("legs=4", "leg=8", "spacing=3", "turn_radius=1.5", "speed=0.7")),
            "waypoints": ("waypoints, a closed box at 0.6 m/s, 0.3 m/s^2", f"waypoints:{wp}", ("speed=0.6", "accel=0.3"))}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="mission_figures.sh", description=__doc__.split("\n\n")[0])
    ap.add_argument("out", nargs="?", default=os.path.join(os.environ.get("HIPPO_ROOT", "."), "docs", "img"),
                    help="output directory (default: the checkout's docs/img)")
    ap.add_argument("--duration", type=float, default=60.0, help="s per run (default 60)")
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    design = make_design("robust")
    with tempfile.TemporaryDirectory() as tmp:
        fam = missions(tmp)
        scen = [Scenario(law=law, mode="sampled", duration=args.duration, design=design, odom_noise="tank", seed=0,
                         trajectory=spec, trajectory_params=params, log_rate_hz=20.0)
                for (_t, spec, params) in fam.values() for law in LAWS]
        res = run_many(scen, keep_results=True)
    for i, (name, (title, _s, _p)) in enumerate(fam.items()):
        rs = res[3 * i:3 * i + 3]
        errs = ", ".join(f"{LAW_LABELS[r.scenario.law]} {r.metrics['mean_after_20s']:.3f} m" for r in rs)
        path = mission_figure(rs, os.path.join(args.out, f"mission-{name}.png"),
                              f"{title}; robust design, tank noise, 100 Hz, still water\nmean error after 20 s: {errs}")
        print(f"mission_figures: wrote {path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
