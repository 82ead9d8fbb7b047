"""Command line of the headless runner (scripts/headless.sh)."""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

from hippo_core.design import DESIGN_PRESETS, SampledDesign, make_design, motor_lag
from hippo_core.laws import LAW_IDS, LAW_LABELS

from .headless import MODES, Scenario, ScenarioError, paper_comparison, run, run_many, warm_up
from hippo_core.metrics import METRIC_KEYS

EPILOG = """\
examples:
  scripts/headless.sh --law concave_passive --disturbance on            # one paper-mode run, 100 s
  scripts/headless.sh --law passive --mode sampled --rate 200 --json    # a ROS-like sampled loop
  scripts/headless.sh --compare --figures --out runs/paper              # the paper's Figs. 4-7
  scripts/headless.sh --compare --mode sampled --rate 100 --json        # one JSON line per run

modes:
  paper    the authors' continuous-time loop: ode3 (Bogacki-Shampine) at h = 1e-4 s, the law in
           every solver stage, Simulink Derivative-block semantics, x(0) = 0 (model-spec §2)
  sampled  the law at --rate Hz with zero-order hold, plant integrated with RK4 substeps of at most
           1 ms, derivatives as backward differences over the sample period; Passive and C-Passive
           use the sampled-data design (docs/sampled-data-design.md) unless --published

metrics (m): rms over the run; mean/max over t >= 20 s; mean over the last 20 s; saturation_fraction
is the share of samples at which at least one motor command exceeds its limit before clipping.
"""


def number(name, positive=False):
    """argparse type: a finite number (and > 0 with ``positive``), with a message naming the option."""
    def conv(text):
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got '{text}'") from None
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"{name} must be finite, got {text}")
        if positive and not v > 0:
            raise argparse.ArgumentTypeError(f"{name} must be positive, got {text}")
        return v
    return conv


def positive_float(name):
    return number(name, positive=True)


def finite_float(name):
    return number(name)


def _bias_walk(text):
    try:
        vals = tuple(float(v) for v in text.split(","))
    except ValueError:
        vals = ()
    if len(vals) != 4:
        raise ScenarioError(f"--bias-walk needs four numbers 'BP,BA,BV,BR', got '{text}'")
    return vals


def design_from_args(ns) -> SampledDesign:
    """The design of the command line's design options (``make_design``: the one builder the controller
    node uses too): --published, --design, --no-governor, --estimator-noise, --model-motor-lag and the
    overrides. Options missing from ``ns`` take their defaults (other command lines share these)."""
    return make_design(getattr(ns, "preset", "sampled") or "sampled", bool(getattr(ns, "published", False)),
                       not getattr(ns, "no_governor", False), getattr(ns, "estimator_noise", None),
                       motor_lag(getattr(ns, "model_motor_lag", None) or 0.0),
                       guidance=getattr(ns, "guidance", None), guidance_gain=getattr(ns, "guidance_gain", None),
                       derivative_filter=getattr(ns, "derivative_filter", None))


def add_design_options(parser) -> None:
    """The controller-design options of every command line that builds a Scenario (headless.sh,
    sweep.sh; robustness.sh takes them from this parser): ``design_from_args`` reads them."""
    g = parser.add_argument_group("controller design (sampled mode)")
    g.add_argument("--design", dest="preset", choices=DESIGN_PRESETS, default="sampled",
                   help="sampled mode: the design of the laws: sampled (the sampled-data design of "
                        "docs/sampled-data-design.md §3-§9, the default for reproducing the paper's scenario) or "
                        "robust (§10: for odometry noise, slow motors and a plant that is not the model; "
                        "what a vehicle needs)")
    g.add_argument("--published", action="store_true",
                   help="sampled mode: run Passive/C-Passive as published instead of the sampled-data design")
    g.add_argument("--no-governor", action="store_true",
                   help="sampled-data design without the saturation governor of C-Passive's pitch-attitude "
                        "concave factor (docs/sampled-data-design.md §9)")
    g.add_argument("--model-motor-lag", default="0", metavar="S",
                   help="the motors' lag the controller assumes (as --motor-lag; default: 0, none): the robust "
                        "design's estimator and its attitude-rate cap use it, and so does --predict")
    g.add_argument("--estimator-noise", default=None, metavar="PROFILE",
                   help="the odometry noise the controller assumes (a profile as for --odom-noise; default: the "
                        "design's, tank for --design robust, none for sampled); not none: the estimator")
    g.add_argument("--guidance", choices=["line_of_sight", "velocity"], default=None,
                   help="override of the design: Θ_d from the line of sight (sampled) or from the velocity "
                        "command Ẋ_ref − Q1 X_e with an analytic Θ̇_d (robust)")
    g.add_argument("--derivative-filter", type=number("--derivative-filter"), default=None, metavar="S",
                   help="override of the design: τ of command filters for ν̇_f2 and ω̇_f (0: differences; robust: 0.1)")
    g.add_argument("--guidance-gain", type=number("--guidance-gain"), default=None, metavar="K",
                   help="override of the design: cap of Q1 in the velocity command (0: none; robust: 10)")


def add_sensing_options(parser) -> None:
    """The vehicle's own senses (issue 19, docs/sensing.md): the profile and its single overrides."""
    g = parser.add_argument_group("sensing (sampled mode; issue 19): what the vehicle measures")
    g.add_argument("--sensing", default="ideal", metavar="PROFILE",
                   help="ideal (the full odometry, with --odom-noise), mocap (pose 100 Hz, 10 ms late, 1 mm, 0.1°), "
                        "vision (position and yaw 10 Hz, 100 ms late, 5 cm, 2°, outages of 1 s every 20 s on "
                        "average), apriltag (the lab's AprilTag localisation: vision with 10 cm and 5.7°, "
                        "hippo_core/data/sensing_apriltag.yaml), vision_current (vision with the estimator's "
                        "current state, for water that moves: hippo_core/data/sensing_vision_current.yaml), each "
                        "with IMU and depth, or a YAML file of the "
                        "profile's fields; the controller "
                        "then sees the estimator's output (default: ideal)")
    g.add_argument("--vision-rate", type=positive_float("--vision-rate"), default=None, metavar="HZ",
                   help="rate of the pose fixes")
    g.add_argument("--vision-delay", type=number("--vision-delay"), default=None, metavar="S",
                   help="delay of each fix from the time it was taken (a whole number of ticks)")
    g.add_argument("--vision-sigma", default=None, metavar="M,DEG", help="σ of a fix's position and angles")
    g.add_argument("--vision-outage", default=None, metavar="S_EVERY,S_LONG",
                   help="mean time between outages and their mean length (0,0: none)")
    g.add_argument("--estimator-process", default="nominal", metavar="NAME",
                   help="the estimator's process noise: nominal (a model that is the plant), robust (a plant known "
                        "to be off the model: mismatch, a motor lag taken wrong) or 'σa,σj,σα,σjω' "
                        "(m/s², m/s³, rad/s², rad/s³; default: nominal)")


def add_thruster_options(parser) -> None:
    """The plant's thrusters and the controller's allocation (issue 18, docs/hippocampus.md §7)."""
    g = parser.add_argument_group("thrusters (sampled mode; issue 18): how a command becomes thrust")
    g.add_argument("--thrusters", default="ideal", metavar="PROFILE",
                   help="ideal (the thrust is the command), hippocampus (the stack's quadratic curve scaled to the "
                        "motor limit, its dead band below 13 %% of full speed, reverse at 0.78 of forward, a 50 ms "
                        "rotor lag, a 110 ms transport delay) or a YAML file of the profile's fields (default: ideal)")
    g.add_argument("--thruster-curve", default=None, metavar="A,B,C", help="F(n) = A n² + B n + C [N, n in rev/s]")
    g.add_argument("--thruster-nmax", type=positive_float("--thruster-nmax"), default=None, metavar="REV_S",
                   help="rotor speed of the full command")
    g.add_argument("--thruster-reverse", type=number("--thruster-reverse"), default=None, metavar="R",
                   help="reverse thrust over forward thrust, in (0, 1]")
    g.add_argument("--thruster-lag", type=number("--thruster-lag"), default=None, metavar="S",
                   help="the rotor speed's first-order time constant (--motor-lag, when given, wins)")
    g.add_argument("--thruster-delay", type=number("--thruster-delay"), default=None, metavar="S",
                   help="transport delay from command to rotor (whole ticks, added to --delay)")
    g.add_argument("--allocation", default="linear", metavar="PROFILE",
                   help="the controller's allocation: linear (commands = thrusts L⁻¹U) or a thruster profile or "
                        "file whose curve it inverts, the stack's mixer (default: linear)")


def thrusters_from_args(ns):
    """The ThrusterProfile of the thruster options (``hippo_core.thrusters``)."""
    from hippo_core.thrusters import load_thrusters, thruster_overrides

    return thruster_overrides(load_thrusters(ns.thrusters), ns.thruster_reverse, ns.thruster_lag, ns.thruster_delay,
                              ns.thruster_curve, ns.thruster_nmax)


def sensing_from_args(ns):
    """The SensingProfile of the sensing options (``hippo_core.sensing``)."""
    from hippo_core.sensing import load_sensing, sensing_overrides

    return sensing_overrides(load_sensing(ns.sensing), ns.vision_rate, ns.vision_delay, ns.vision_sigma,
                             ns.vision_outage)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="headless.sh",
        description="Headless (ROS-free) closed-loop simulation of the HippoCampus AUV with the "
                    "control laws of Fan & Werner: one run, or the paper's comparison (--compare).",
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--law", choices=list(LAW_IDS), default="passive", help="control law (default: passive)")
    p.add_argument("--disturbance", choices=["on", "off"], default="off", help="the paper's disturbance (default: off)")
    p.add_argument("--mode", choices=list(MODES), default="paper", help="simulation mode (default: paper)")
    p.add_argument("--rate", type=positive_float("--rate"), default=100.0, metavar="HZ",
                   help="control rate of the sampled mode in Hz (default: 100)")
    p.add_argument("--duration", type=positive_float("--duration"), default=100.0, metavar="S",
                   help="simulated time in s (default: 100)")
    p.add_argument("--ax", type=finite_float("--ax"), default=4.0, metavar="M", help="reference amplitude in x, m (default: 4)")
    p.add_argument("--ay", type=finite_float("--ay"), default=8.0, metavar="M", help="reference amplitude in y, m (default: 8)")
    p.add_argument("--z-rate", type=finite_float("--z-rate"), default=0.1, metavar="M_S", help="reference descent rate, m/s (default: 0.1)")
    p.add_argument("--period", type=positive_float("--period"), default=60.0, metavar="S", help="figure-eight period, s (default: 60)")
    add_trajectory_options(p)
    p.add_argument("--step", type=positive_float("--step"), default=1e-4, metavar="S", help="paper mode: ode3 step h, s (default: 1e-4)")
    p.add_argument("--substep", type=positive_float("--substep"), default=1e-3, metavar="S",
                   help="sampled mode: largest RK4 plant substep, s (default: 1e-3)")
    p.add_argument("--injection", choices=["acceleration", "force"], default="acceleration",
                   help="disturbance as an acceleration on v (the authors' model) or as a generalised force (default: acceleration)")
    p.add_argument("--saturation", choices=["clip", "scale"], default="clip",
                   help="per-motor clipping (paper) or direction-preserving scaling (default: clip)")
    add_design_options(p)
    p.add_argument("--delay", type=int, default=0, metavar="N",
                   help="sampled mode: every command acts N control periods late (default: 0)")
    p.add_argument("--predict", action="store_true",
                   help="sampled mode: latency compensation, the law on the state predicted through the queued commands "
                        "(over --delay and the thrusters' transport delay)")
    p.add_argument("--vehicle", metavar="FILE|NAME",
                   help="the controller's model (and the plant's, unless --plant-vehicle): a vehicle parameter YAML or "
                        "a bundled name, hippocampus (the paper's, default) or hippo3 (the lab's simulation model)")
    real = p.add_argument_group("reality (sampled mode; issue 10): a plant that is not the model")
    real.add_argument("--odom-noise", default="none", metavar="PROFILE",
                      help="odometry noise the law sees: none, good (1 mm, 0.1°, 5 mm/s, 0.1°/s), tank (5 mm, 0.3°, "
                           "1 cm/s, 0.3°/s), harsh (2 cm, 1°, 3 cm/s, 1°/s) or 'σp,σa_deg,σv,σr_deg' (default: none)")
    real.add_argument("--bias-walk", default="0,0,0,0", metavar="BP,BA,BV,BR",
                      help="random-walk biases of the odometry: σ per √s of position, attitude, velocity, rate "
                           "(m, rad, m/s, rad/s; default: none)")
    real.add_argument("--motor-lag", default="0", metavar="S",
                      help="the motors' first-order lag τ in s, or 'UP,DOWN' spin-up/spin-down (default: 0, instant)")
    real.add_argument("--plant-vehicle", metavar="FILE", default=None,
                      help="the plant's own vehicle YAML or bundled name (hippo3; default: the controller's, --vehicle)")
    real.add_argument("--mismatch", type=number("--mismatch"), default=0.0, metavar="F",
                      help="seeded random factors on the plant: mass, inertia, added mass ×U(1−F,1+F), damping "
                           "×U(1−1.5F,1+1.5F), restoring moment ×U(1−F,1+F) (default: 0)")
    real.add_argument("--current", default="", metavar="SPEED,HEADING_DEG[,ELEVATION_DEG]",
                      help="the water's current (world NED; heading it flows toward, 0 north, 90 east; elevation + up; "
                           "docs/currents.md)")
    real.add_argument("--current-walk", default="", metavar="MU,SIGMA",
                      help="a seeded Gauss-Markov current about --current: MU = 1/correlation time (1/s), SIGMA the "
                           "stationary sigma per component (m/s)")
    real.add_argument("--current-max", type=positive_float("--current-max"), default=1.0, metavar="M_S",
                      help="bound on the current's speed, m/s (default: 1)")
    real.add_argument("--seed", type=int, default=0, metavar="N", help="seed of the noise and the mismatch (default: 0)")
    add_sensing_options(p)
    add_thruster_options(p)
    p.add_argument("--gains", metavar="FILE", help="gain YAML (default: the authors' gains)")
    p.add_argument("--compare", action="store_true",
                   help="run the paper's comparison: PD, Passive, C-Passive, each without and with disturbance")
    p.add_argument("--out", metavar="DIR", help="write the time series (and summary.json) into DIR")
    p.add_argument("--format", choices=["npz", "csv"], default="npz", help="time-series format for --out (default: npz)")
    p.add_argument("--log-rate", type=positive_float("--log-rate"), metavar="HZ",
                   help="rate of the written time series (default: 1 kHz in paper mode, every sample in sampled mode)")
    p.add_argument("--figures", action="store_true", help="write the paper's Figs. 4-7 as PNG (into --out, default runs/headless)")
    p.add_argument("--json", action="store_true", help="machine-readable output: JSON object(s) on stdout, the table on stderr")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    return p


def add_trajectory_options(parser) -> None:
    """--trajectory NAME[:FILE] and --trajectory-param k=v (docs/trajectories.md); read by ``trajectory_from_args``."""
    parser.add_argument("--trajectory", default="infinity", metavar="NAME[:FILE]",
                        help="the mission: infinity (default; --ax/--ay/--z-rate/--period), circle, helix, lawnmower, "
                             "waypoints:FILE (YAML list or CSV x,y,z, map_ned)")
    parser.add_argument("--trajectory-param", action="append", default=[], metavar="K=V",
                        help="a parameter of the trajectory (repeat), e.g. radius=3 speed=0.8 (docs/trajectories.md)")


def trajectory_from_args(ns) -> dict:
    """The Scenario fields of --trajectory / --trajectory-param (infinity's parameters go to ax, ay, z_rate,
    period, so both spellings give one scenario)."""
    from hippo_core.trajectories import parse_params, parse_spec

    spec = getattr(ns, "trajectory", "infinity") or "infinity"
    params = parse_params(getattr(ns, "trajectory_param", None) or [])
    if parse_spec(spec)[0] == "infinity":
        out = {}
        for k, v in params.items():
            if k not in ("ax", "ay", "z_rate", "period"):
                raise ScenarioError(f"trajectory 'infinity' has no parameter '{k}'; its parameters: ax, ay, z_rate, period")
            try:
                out[k] = float(v)
            except ValueError:
                raise ScenarioError(f"trajectory parameter '{k}' must be a number, got {v!r}") from None
        return out
    return {"trajectory": spec, "trajectory_params": tuple(f"{k}={v}" for k, v in params.items())}


def _fmt(v, width=9):
    if v is None:
        return "-".rjust(width)
    return f"{v:{width}.4f}"


def table(summaries) -> str:
    head = f"{'law':<11} {'dist':<4} {'mode':<7} {'rate_hz':>8} " + " ".join(f"{k:>14}" for k in METRIC_KEYS)
    lines = [head, "-" * len(head)]
    for s in summaries:
        lines.append(f"{LAW_LABELS.get(s['law'], s['law']):<11} {s['disturbance']:<4} {s['mode']:<7} {s['rate_hz']:>8g} "
                     + " ".join(_fmt(s[k], 14) for k in METRIC_KEYS)
                     + ("" if s.get("diverged_at_s") is None else f"  DIVERGED at t = {s['diverged_at_s']:.3f} s"))
    return "\n".join(lines)


def write_series(res, out_dir: str, fmt: str) -> str:
    import numpy as np

    os.makedirs(out_dir, exist_ok=True)
    series = res.series()
    base = os.path.join(out_dir, res.scenario.label())
    if fmt == "npz":
        path = base + ".npz"
        np.savez_compressed(path, t_full=res.t, error_full=res.error, saturated_full=res.saturated, **series)
    else:
        path = base + ".csv"
        names = list(series)
        data = np.column_stack([series[n] for n in names])
        np.savetxt(path, data, delimiter=",", header=",".join(names), comments="", fmt="%.10g")
    return path


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    err = sys.stderr

    def note(msg):
        if not args.quiet:
            print(f"[headless] {msg}", file=err, flush=True)

    try:
        vehicle = None
        if args.vehicle:
            from hippo_core.params import load_vehicle

            vehicle = load_vehicle(args.vehicle)
        gains = None
        if args.gains:
            from hippo_core.gains import load_gains

            gains = load_gains(args.gains)
        common = dict(duration=args.duration, rate_hz=args.rate, step=args.step, max_substep=args.substep,
                      ax=args.ax, ay=args.ay, z_rate=args.z_rate, period=args.period, injection=args.injection,
                      saturation=args.saturation, log_rate_hz=args.log_rate, design=design_from_args(args),
                      delay_ticks=args.delay, predict=args.predict, odom_noise=args.odom_noise, bias_walk=_bias_walk(args.bias_walk),
                      motor_lag=args.motor_lag, vehicle_file=args.vehicle, plant_vehicle_file=args.plant_vehicle,
                      mismatch=args.mismatch,
                      seed=args.seed, sensing=sensing_from_args(args), estimator_process=args.estimator_process,
                      thrusters=thrusters_from_args(args), allocation=args.allocation)
        common.update(trajectory_from_args(args))
        common.update(current=args.current, current_walk=args.current_walk, current_max=args.current_max)
        if args.compare:
            scenarios = paper_comparison(mode=args.mode, **common)
        else:
            scenarios = [Scenario(law=args.law, disturbance=args.disturbance == "on", mode=args.mode, **common)]
        keep = bool(args.out or args.figures)
        if not keep and args.log_rate is None:
            # metrics only: keep the full logs small
            scenarios = [s.__class__(**{**s.__dict__, "log_rate_hz": 1.0}) for s in scenarios]
        for s in scenarios:
            s.validate()
            _ = s.n_steps
        feas = scenarios[0].reference.feasibility(vehicle)
        note(f"trajectory {scenarios[0].reference.spec()}: {feas.report()}")
        if not feas.feasible and args.quiet:
            print(f"headless.sh: warning: trajectory {scenarios[0].reference.spec()}: {feas.report()}", file=err)
        if gains is not None:
            missing = [s.law for s in scenarios if s.law not in gains]
            if missing:
                raise ScenarioError(f"gain file '{args.gains}' has no gains for {', '.join(sorted(set(missing)))}")
    except (ValueError, OSError) as exc:
        print(f"headless.sh: error: {exc}", file=err)
        return 2

    t0 = time.perf_counter()
    note("compiling / loading the kernels ...")
    warm_up()
    if len(scenarios) == 1:
        s = scenarios[0]
        last = [-1]

        def progress(frac):
            pct = int(frac * 100)
            if pct // 10 != last[0] // 10 or pct == 100:
                last[0] = pct
                note(f"{s.label()}: {pct:3d}% (t = {frac * s.duration:6.1f} s of {s.duration:g} s, "
                     f"{time.perf_counter() - t0:5.1f} s wall)")

        results = [run(s, vehicle=vehicle, gains=(gains or {}).get(s.law), progress=progress)]
    else:
        def progress(done, total, res):
            note(f"[{done}/{total}] {res.scenario.label()} done in {res.wall_time:.1f} s")

        results = run_many(scenarios, keep_results=True, progress=progress, vehicle=vehicle, gains=gains)
    summaries = [r.summary() for r in results]
    note(f"finished {len(results)} run(s) in {time.perf_counter() - t0:.1f} s wall")
    for r in results:
        if r.diverged_at is not None:
            note(f"WARNING: {r.scenario.label()}: the state became non-finite at t = {r.diverged_at:.4f} s; "
                 "metrics cover the run up to that time")

    if args.out or args.figures:
        out_dir = args.out or os.path.join("runs", "headless")
        os.makedirs(out_dir, exist_ok=True)
        if args.out:
            for r in results:
                note(f"wrote {write_series(r, out_dir, args.format)}")
            with open(os.path.join(out_dir, "summary.json"), "w") as fh:
                json.dump(summaries, fh, indent=1)
        if args.figures:
            from .figures import error_figure, paper_figures, trajectory_figure

            if args.compare:
                paths = paper_figures(results, out_dir)
            else:
                r = results[0]
                paths = [trajectory_figure(results, os.path.join(out_dir, f"trajectory_{r.scenario.label()}.png"),
                                           f"{LAW_LABELS[r.scenario.law]}, disturbance {'on' if r.scenario.disturbance else 'off'}"),
                         error_figure(results, os.path.join(out_dir, f"error_{r.scenario.label()}.png"),
                                      f"Tracking error, {LAW_LABELS[r.scenario.law]}")]
            for pth in paths:
                note(f"wrote {pth}")

    tab = table(summaries)
    if args.json:
        print(tab, file=err)
        for s in summaries:
            print(json.dumps(s), flush=True)
    else:
        print(tab)
    return 0


if __name__ == "__main__":
    sys.exit(main())
