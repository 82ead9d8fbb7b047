"""The apriltag profile on its tank-sized reference (docs/sensing.md §1, "A tank-sized reference"):
the three laws, seeds 0-2, 100 s, robust design, without and with the paper's disturbance; the fraction
of the camera's frames with a tag in view (a fix), the estimate's RMS and each law's mean error after
20 s. Then C-Passive on the paper's curve with the same profile, which leaves the tag field.

    scripts/bench.sh apriltag [--seeds 0 1 2] [--duration 100] [--references tank paper]
        [--disturbance-scale 1]
"""
import argparse
import statistics
import time

from hippo_core.sensing import load_sensing
from hippo_experiments.headless import Scenario, run
from hippo_experiments.headless_cli import design_from_args

LAWS = ("pd", "passive", "concave_passive")


def one(law, dist, seed, ref, duration, design, scale=1.0):
    ax, ay, z_rate, period = ref
    s = Scenario(law=law, mode="sampled", sensing="apriltag", disturbance=dist, disturbance_scale=scale, seed=seed,
                 duration=duration,
                 ax=ax, ay=ay, z_rate=z_rate, period=period, design=design)
    r = run(s)
    m = r.summary()
    c = r.sensor_counts
    return dict(err=m["mean_after_20s"], sat=m["saturation_fraction"], fix=c["fixes_used"] / max(1, c["fixes_used"] + c["lost"]),
                pos=m.get("est_position_rms_m", float("nan")), vel=m.get("est_velocity_rms_mps", float("nan")))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--duration", type=float, default=100.0)
    ap.add_argument("--references", nargs="+", choices=("tank", "paper"), default=["tank", "paper"],
                    help="which references to fly (default both)")
    ap.add_argument("--disturbance-scale", type=float, default=1.0,
                    help="the disturbance's scale in the runs with it (1: the paper's; 0.15: tank-scaled, "
                         "docs/sensing.md §1)")
    a = ap.parse_args()
    design = design_from_args(argparse.Namespace(preset="robust"))
    tank = load_sensing("apriltag").reference
    t0 = time.perf_counter()
    print(f"apriltag, reference a_x {tank[0]:g} m, a_y {tank[1]:g} m, z_rate {tank[2]:g} m/s, P {tank[3]:g} s; "
          f"seeds {a.seeds}, {a.duration:g} s, robust design, disturbance scale {a.disturbance_scale:g}; "
          "mean error after 20 s per seed")
    print("| reference | disturbance | law | error per seed (m) | median | saturation | frames with a fix | estimate RMS position / velocity |")
    print("|---|---|---|---|---|---|---|---|")
    for name, ref, laws in (("tank", tank, LAWS), ("paper", (4.0, 8.0, 0.1, 60.0), ("concave_passive",))):
        if name not in a.references:
            continue
        for dist in (False, True):
            best = {}
            for law in laws:
                rs = [one(law, dist, seed, ref, a.duration, design, a.disturbance_scale) for seed in a.seeds]
                best[law] = [r["err"] for r in rs]
                med = statistics.median
                per_seed = " / ".join(f"{r['err']:.4f}" for r in rs)
                print(f"| {name} | {'on' if dist else 'off'} | {law} | {per_seed} | "
                      f"{med(best[law]):.4f} | {med(r['sat'] for r in rs):.2f} | "
                      f"{min(r['fix'] for r in rs):.3f}–{max(r['fix'] for r in rs):.3f} | "
                      f"{med(r['pos'] for r in rs) * 100:.2f} cm / {med(r['vel'] for r in rs) * 100:.2f} cm/s |", flush=True)
            if len(laws) == 3:
                wins = sum(1 for i in range(len(a.seeds)) if min(LAWS, key=lambda lw: best[lw][i]) == "concave_passive")
                print(f"|  |  | C-Passive best in | {wins}/{len(a.seeds)} seeds |  |  |  |  |", flush=True)
    print(f"({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
