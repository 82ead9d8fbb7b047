"""The launcher behind ``scripts/launch.sh``: one run of the hippo suite as separate processes.

``python -m hippo_bringup.launch --help`` explains every option. In short: check the options (exit 2
with a message that names the option), find the nodes' executables (``ros2 run`` where ros2cli
exists, else the same ament-index look-up by hand), start the simulator, the controller, the
reference and, with ``--record``, the recorder (at ``nice HIPPO_RECORDER_NICE``), wait for the
simulator to finish (a peer that dies first fails the run), stop every node with SIGINT (SIGKILL
after 15 s) and print one JSON line on stdout. SIGINT or SIGTERM stops the run the same way and
exits 130.

Children inherit the launcher's process group (tests and users stop a run through the launcher's
pid, and Ctrl-C in a terminal reaches every node directly too) and start with the default SIGINT
disposition: the launcher catches SIGINT and SIGTERM before it starts any node, and exec() resets a
caught signal to its default, also when the launcher itself was started with SIGINT ignored (as a
non-interactive shell does with ``cmd &``).

This module imports no rclpy; it needs hippo_core only for the list of laws and the design.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from typing import Any, Dict, List, Optional, Sequence, Tuple

from hippo_core.design import DESIGN_PRESETS, design_for, motor_lag, noise_sigmas
from hippo_core.estimator import estimator_process
from hippo_core.laws import LAW_IDS
from hippo_core.params import vehicle_file_problem, vehicle_path
from hippo_core.sensing import load_sensing
from hippo_core.thrusters import ThrusterProfile, load_thrusters, thruster_overrides

PROG = "launch.sh"
STOP_GRACE_S = 15.0         # SIGINT, then SIGKILL after this long: starved by busy cores, a node's stop took
# 1.3-1.9 s (six CPU-bound processes beside a run) and once more than 5 s in a full test run
STACK_DUMP_S = 0.5          # and before the SIGKILL, SIGUSR1 (a node's stacks into its log) this long
RECORDER_GRACE_S = 60.0     # the recorder's: at nice 19 on busy cores, draining and closing the bag may take a while
# (and the live node's: at nice 10 on busy cores, taking its DDS participant down took longer than 5 s)
POLL_S = 0.05               # the wait loop's period
SETTLE_S = 0.3              # after the simulator ends: let the last tick's answers (controller, recorder) through
MAX_DELAY_TICKS = 100       # the simulator's command_delay_ticks and the controller's predict_ticks range
MAX_DOMAIN_ID = 232         # the largest ROS_DOMAIN_ID rmw implementations accept
DISTURBANCES = ("on", "off")
MODES = ("lockstep", "realtime")
PEERS = ("controller", "reference", "recorder", "estimator", "live")    # one that dies before the simulator ends fails the run
LIVE_PORT = 8765            # --live without a port (foxglove_bridge's default)

# options that take a value: the value is the next argument, whatever it looks like (``--ax -1e3``,
# ``--law --quiet`` is the unknown law '--quiet'), as the shell version took it
VALUE_OPTIONS = ("--law", "--disturbance", "--duration", "--rate", "--mode", "--rtf", "--ax", "--ay",
                 "--domain", "--namespace", "--record", "--delay", "--trajectory", "--trajectory-param",
                 "--current", "--current-walk", "--vision-rate", "--vision-delay", "--vision-sigma", "--vision-outage",
                 "--thruster-curve", "--thruster-nmax", "--thruster-reverse", "--thruster-lag", "--thruster-delay")

# the single thruster overrides (as headless.sh's): option, metavar, what; their values replace the
# --thrusters profile's fields (hippo_core.thrusters.thruster_overrides) in a profile file the simulator reads
THRUSTER_OVERRIDES = (
    ("--thruster-curve", "A,B,C", "the thrust curve F(n) = A n² + B n + C [N, n in rev/s]"),
    ("--thruster-nmax", "REV_S", "the rotor speed of the full command"),
    ("--thruster-reverse", "R", "reverse thrust over forward thrust, in (0, 1]"),
    ("--thruster-lag", "S", "the rotor speed's first-order time constant (--motor-lag, when given, wins)"),
    ("--thruster-delay", "S", "the transport delay from command to rotor (whole ticks, added to --delay)"),
)
THRUSTER_FILE = "thrusters.yaml"     # in the run's log directory, when an override is given

DESCRIPTION = """\
Start the hippo suite (simulator, controller, reference; with --record also the recorder) as
separate processes and wait for the run."""

EPILOG = """\
how nodes start:
  `ros2 run PKG EXE --ros-args -r __ns:=NS -p name:=value ...` where ros2cli exists, else the same
  look-up by hand (the PyPI wheels have no ros2cli): the first AMENT_PREFIX_PATH prefix that has
  share/ament_index/resource_index/packages/PKG, then PREFIX/lib/PKG/EXE. The recorder alone runs
  at nice HIPPO_RECORDER_NICE (default 19), off the lockstep's critical path, from the moment it has
  subscribed (its start-up runs at the launcher's priority: at nice 19 on busy cores it took minutes).

isolation and logs:
  The run's ROS_DOMAIN_ID is --domain, else the environment's (scripts/env.sh gives each checkout
  one of its own); discovery is localhost-only (ROS_AUTOMATIC_DISCOVERY_RANGE from scripts/env.sh),
  and each node process takes the suite's Fast DDS profile (hippo_ros/data/fastdds.xml) unless
  FASTRTPS_DEFAULT_PROFILES_FILE names one of your own.
  Every run gets a directory RUN_DIR = ${TMPDIR:-/tmp}/hippo-run.XXXXXXXX with ROS_LOG_DIR=RUN_DIR/ros_log,
  each node's output in RUN_DIR/NAME.log (also on stderr unless --quiet) and the simulator's
  RUN_DIR/summary.json.

stopping, output, exit status:
  The run ends when the simulator has run --duration; a controller, reference or recorder that exits
  before it fails the run. Ctrl-C or SIGTERM stops every node cleanly (SIGINT, SIGKILL after 15 s; the
  recorder, which may still be closing its bag, after 60 s) and
  exits 130; no process is left behind. At the end one line of JSON goes to stdout: the simulator's
  summary (sim_time_s, wall_time_s, real_time_factor, ticks, rejected_commands, ...) plus law,
  disturbance, mode, rate_hz, interrupted, run_dir, pids, bag and exit_codes. The exit status is 0,
  1 if a node failed or could not be found, 2 for a bad option, 130 after a signal.
  Switch the law of a running controller with scripts/param.sh set [NS]/controller control_law LAW.

environment:
  HIPPO_SKIP_SETUP=1     scripts/launch.sh does not run scripts/setup.sh first
  HIPPO_RECORDER_NICE=N  the recorder's nice level (default 19)
  TMPDIR                 where the run directory is made (default /tmp)

examples:
  scripts/launch.sh --law concave_passive --disturbance on --duration 100
  scripts/launch.sh --law passive --record runs/          # bag directory runs/passive_dist-off_100Hz_<date>/
  scripts/launch.sh --law pd --record /tmp/pd --quiet | tail -n 1     # /tmp/pd/{metadata.yaml,pd_0.mcap}
  scripts/launch.sh --mode realtime --rtf 1 --duration 600 --domain 42
      # and in another shell: ROS_DOMAIN_ID=42 scripts/param.sh set /controller control_law pd
  scripts/launch.sh --law concave_passive --disturbance on --delay 1 --predict
  scripts/launch.sh --law passive --published --rate 200
  scripts/launch.sh --law concave_passive --design robust --odom-noise tank --motor-lag 0.05 --model-motor-lag 0.05
  scripts/launch.sh --namespace /hippo1 --domain 12"""


class UsageError(Exception):
    """A bad command line: the message names the option and what is wrong with its value (exit 2)."""


class LaunchError(Exception):
    """A node cannot be started (exit 1)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):      # argparse's own complaints, in launch.sh's one-line form
        raise UsageError(f"{message} (see --help)")


def build_parser() -> argparse.ArgumentParser:
    laws = ", ".join(LAW_IDS)
    p = _Parser(prog=PROG, description=DESCRIPTION, epilog=EPILOG, allow_abbrev=False,
                formatter_class=argparse.RawDescriptionHelpFormatter,
                usage="%(prog)s [--law L] [--disturbance on|off] [--duration S] [--rate HZ]\n"
                      "                 [--mode lockstep|realtime] [--rtf X] [--ax M --ay M] [--domain N]\n"
                      "                 [--trajectory NAME[:FILE] [--trajectory-param K=V ...]]\n"
                      "                 [--current SPEED,HEADING[,ELEVATION] [--current-walk MU,SIGMA]]\n"
                      "                 [--namespace NS] [--record PATH] [--published] [--no-governor]\n"
                      "                 [--design sampled|robust] [--estimator-noise P] [--model-motor-lag S]\n"
                      "                 [--delay N [--predict]] [--sensing P [--estimator-process P]\n"
                      "                 [--vision-rate HZ] [--vision-delay S] [--vision-sigma M,DEG] [--vision-outage S,S]]\n"
                      "                 [--thrusters P [--thruster-curve A,B,C] [--thruster-nmax N] [--thruster-reverse R]\n"
                      "                 [--thruster-lag S] [--thruster-delay S]] [--allocation P]\n"
                      "                 [--live [PORT]] [--quiet]")
    run = p.add_argument_group("the run")
    run.add_argument("--law", metavar="L", default="passive", help=f"control law: {laws} (default: passive)")
    run.add_argument("--disturbance", metavar="on|off", default="off",
                     help="the model's disturbance on or off (default: off)")
    run.add_argument("--duration", metavar="S", default="100", help="sim time of the run in s, > 0 (default: 100)")
    run.add_argument("--rate", metavar="HZ", default="100",
                     help="control rate in Hz, > 0: the simulator's tick, the controller's period (default: 100)")
    run.add_argument("--mode", metavar="lockstep|realtime", default="lockstep",
                     help="lockstep: every tick waits for the controller's command, as fast as the nodes answer "
                          "(deterministic); realtime: paced by the wall clock at --rtf, the latest command is held "
                          "(default: lockstep)")
    run.add_argument("--rtf", metavar="X", default="1", help="real-time factor of --mode realtime, > 0 (default: 1)")
    run.add_argument("--ax", metavar="M", default="4", help="a_x of the infinity-shaped reference in m (default: 4)")
    run.add_argument("--ay", metavar="M", default="8", help="a_y of the infinity-shaped reference in m (default: 8)")
    run.add_argument("--trajectory", metavar="NAME[:FILE]", default="infinity",
                     help="the mission: infinity (default), circle, helix, lawnmower, waypoints:FILE (docs/trajectories.md)")
    run.add_argument("--trajectory-param", metavar="K=V", action="append", default=[],
                     help="a parameter of the trajectory (repeat), e.g. radius=3")
    law = p.add_argument_group("design and latency")
    law.add_argument("--published", action="store_true",
                     help="run Passive/C-Passive as published (continuous-time design) instead of the "
                          "sampled-data design (docs/sampled-data-design.md)")
    law.add_argument("--no-governor", action="store_true",
                     help="the sampled-data design without C-Passive's saturation governor (docs §9)")
    law.add_argument("--design", metavar="NAME", default="sampled",
                     help=f"the design of the laws, one of {', '.join(DESIGN_PRESETS)}: sampled (docs §3-§9, the "
                          "paper's ideal scenario) or robust (§10: noisy odometry, slow motors, a plant that is "
                          "not the model) (default: sampled)")
    law.add_argument("--estimator-noise", metavar="PROFILE", default="",
                     help="the odometry noise the controller assumes, as for --odom-noise (default: the design's, "
                          "tank for robust)")
    law.add_argument("--model-motor-lag", metavar="S", default="0",
                     help="the motors' lag the controller assumes, as for --motor-lag (default: 0)")
    law.add_argument("--delay", metavar="N", default="0",
                     help=f"every command acts N control periods late, N in 0..{MAX_DELAY_TICKS} "
                          "(simulator command_delay_ticks; default: 0)")
    law.add_argument("--predict", action="store_true",
                     help="the controller's latency compensation for --delay N (predict_ticks = N)")
    real = p.add_argument_group("reality: a plant that is not the model (simulator parameters)")
    real.add_argument("--odom-noise", metavar="PROFILE", default="none",
                      help="noise of the odometry the controller sees (the true state goes to ground_truth/odometry): "
                           "none, good, tank, harsh or 'sp,sa_deg,sv,sr_deg' (default: none)")
    real.add_argument("--motor-lag", metavar="S", default="0",
                      help="the motors' first-order lag in s, or 'UP,DOWN' spin-up/spin-down (default: 0)")
    real.add_argument("--vehicle", metavar="FILE|NAME", default="",
                      help="the vehicle the controller (and estimator) assume and the plant is, unless --plant-vehicle: "
                           "a vehicle YAML or hippocampus (the paper's, default), hippo3 (the lab's simulation model)")
    real.add_argument("--plant-vehicle", metavar="FILE|NAME", default="",
                      help="the plant's own vehicle YAML or bundled name, hippo3 (default: --vehicle's, which the "
                           "controller assumes)")
    real.add_argument("--mismatch", metavar="F", default="0",
                      help="seeded random factors on the plant's parameters, F in [0, 0.6) (default: 0)")
    real.add_argument("--seed", metavar="N", default="0", help="seed of the noise and the mismatch (default: 0)")
    real.add_argument("--current", metavar="SPEED,HEADING_DEG[,ELEVATION_DEG]", default="",
                      help="the water's current, world NED (heading it flows toward; docs/currents.md)")
    real.add_argument("--current-walk", metavar="MU,SIGMA", default="",
                      help="a seeded Gauss-Markov current about --current (1/s, m/s)")
    sens = p.add_argument_group("sensing (issue 19, docs/sensing.md)")
    sens.add_argument("--sensing", metavar="PROFILE", default="ideal",
                      help="what the vehicle measures: ideal (the full odometry), mocap, vision, apriltag, vision_current "
                           "or a profile YAML; not ideal: the simulator publishes imu, pressure and vision_pose, and an "
                           "estimator node makes the odometry (default: ideal)")
    sens.add_argument("--vision-rate", metavar="HZ", default="", help="rate of the pose fixes (default: the profile's)")
    sens.add_argument("--vision-delay", metavar="S", default="",
                      help="delay of each fix from the time it was taken, a whole number of ticks (default: the profile's)")
    sens.add_argument("--vision-sigma", metavar="M,DEG", default="",
                      help="σ of a fix's position and angles (default: the profile's)")
    sens.add_argument("--vision-outage", metavar="S_EVERY,S_LONG", default="",
                      help="mean time between outages and their mean length, 0,0: none (default: the profile's)")
    sens.add_argument("--estimator-process", metavar="NAME", default="nominal",
                      help="the estimator's process noise: nominal, robust or 'sa,sj,sw,swj' (default: nominal)")
    thr = p.add_argument_group("thrusters (issue 18, docs/hippocampus.md §7)")
    thr.add_argument("--thrusters", metavar="PROFILE", default="ideal",
                     help="how the simulator's thrusters turn a command into thrust: ideal, hippocampus (quadratic "
                          "curve, dead band, reverse 0.78, rotor lag, 110 ms delay) or a profile YAML (default: ideal)")
    for option, meta, what in THRUSTER_OVERRIDES:
        thr.add_argument(option, metavar=meta, default="", help=f"{what} (default: the profile's)")
    thr.add_argument("--allocation", metavar="PROFILE", default="linear",
                     help="the controller's allocation: linear or a thruster profile whose curve it inverts, the "
                          "stack's mixer (default: linear)")
    thr.add_argument("--command-input", metavar="TOPIC", default="motor_commands",
                     help="what the simulator follows: motor_commands (hippo_msgs, motor units) or thruster_command "
                          "(the stack's ActuatorControls, which the controller publishes too; docs/hippocampus.md §8) "
                          "(default: motor_commands)")
    ros = p.add_argument_group("ROS, recording, output")
    ros.add_argument("--domain", metavar="N", default="",
                     help=f"ROS_DOMAIN_ID of the run, 0..{MAX_DOMAIN_ID} (default: the environment's)")
    ros.add_argument("--namespace", metavar="NS", default="", help="run every node in namespace NS (e.g. /hippo1)")
    ros.add_argument("--record", metavar="PATH", default="",
                     help="record every topic of the run with the hippo_bag recorder node into a bag directory in "
                          "rosbag2's layout (DIR/metadata.yaml + DIR/NAME_0.mcap, as `ros2 bag record -s mcap` writes "
                          "it): DIR = PATH (PATH.mcap: DIR = PATH without .mcap; an existing bag directory there is "
                          "replaced, any other file or non-empty directory there is an error), or a bag directory "
                          "named after the run (LAW_dist-on|off_RATEHz_DATE) inside PATH when PATH ends with / or is "
                          "an existing directory that is not a bag")
    ros.add_argument("--live", metavar="PORT", default=None,
                     help="also serve the run live over the Foxglove WebSocket protocol (hippo_viewer's live node, "
                          f"foxglove-sdk) on 127.0.0.1:PORT (default port {LIVE_PORT}; 0: any free one; the address "
                          "from HIPPO_LIVE_ADDRESS): Foxglove Studio, or scripts/view.sh --live ws://127.0.0.1:PORT "
                          "(docs/viewer.md); a lockstep run goes as fast as it can, --mode realtime paces it")
    ros.add_argument("--quiet", action="store_true",
                     help="no progress and no node output on stderr (the nodes' output still goes to RUN_DIR/NAME.log)")
    tools = p.add_argument_group("for scripts")
    tools.add_argument("--check-law", metavar="L", nargs="+",
                       help="only check that each L is a control law: exit 0, or exit 2 naming the one that is not")
    return p


def _join_values(argv: Sequence[str]) -> List[str]:
    """``--opt VALUE`` -> ``--opt=VALUE`` for the options that take a value, so argparse takes any VALUE."""
    out, i = [], 0
    while i < len(argv):
        a = argv[i]
        if a == "--live":          # an optional value: a port number, if one follows
            has = i + 1 < len(argv) and re.fullmatch(r"[0-9]+", argv[i + 1]) is not None
            out.append(f"--live={argv[i + 1] if has else LIVE_PORT}")
            i += 2 if has else 1
        elif a in VALUE_OPTIONS:
            if i + 1 >= len(argv):
                raise UsageError(f"option {a} needs a value")
            out.append(f"{a}={argv[i + 1]}")
            i += 2
        else:
            out.append(a)
            i += 1
    return out


def parse_args(argv: Optional[Sequence[str]] = None) -> argparse.Namespace:
    args, extra = build_parser().parse_known_args(_join_values(sys.argv[1:] if argv is None else argv))
    if extra:
        raise UsageError(f"unknown option '{extra[0]}' (see --help)")
    return args


# ---- validators: each returns the value as the nodes get it, or raises UsageError naming the option ----

def check_law(law: str, option: Optional[str] = "--law") -> str:
    """One of ``hippo_core.laws.LAW_IDS`` (the only list of laws)."""
    if law not in LAW_IDS:
        raise UsageError(f"{option + ': ' if option else ''}unknown control law '{law}'; valid: {', '.join(LAW_IDS)}")
    return law


def check_choice(option: str, value: str, valid: Sequence[str]) -> str:
    if value not in valid:
        raise UsageError(f"{option} must be {', '.join(valid[:-1])} or {valid[-1]}, got '{value}'")
    return value


def check_number(option: str, text: str, positive: bool = True) -> str:
    """A finite (and positive) decimal number, as a ROS double literal (``repr`` of the float)."""
    try:
        v = float(text)
    except ValueError:
        v = math.nan
    if not (math.isfinite(v) and (v > 0 or not positive)):
        raise UsageError(f"{option} must be a {'positive' if positive else 'finite'} number, got '{text}'")
    return repr(v)


def check_whole(option: str, text: str, top: int, what: str = "a whole number") -> int:
    if not (re.fullmatch(r"[0-9]+", text) and int(text) <= top):
        raise UsageError(f"{option} must be {what} in 0..{top}, got '{text}'")
    return int(text)


@dataclasses.dataclass(frozen=True)
class Settings:
    """A checked command line; the number fields are ROS double literals (``'100.0'``)."""
    law: str
    disturbance: str
    duration: str
    rate: str
    mode: str
    rtf: str
    ax: str
    ay: str
    domain: Optional[str]
    namespace: str
    record: str
    published: bool
    governor: bool
    delay: int
    predict: bool
    quiet: bool
    recorder_nice: int = 19
    live_port: Optional[int] = None
    live_nice: int = 10
    live_address: str = "127.0.0.1"
    odom_noise: str = "none"
    design: str = "sampled"
    estimator_noise: str = ""
    model_motor_lag: Tuple[float, float] = (0.0, 0.0)
    motor_lag: Tuple[float, float] = (0.0, 0.0)
    plant_vehicle: str = ""
    vehicle: str = ""               # the controller's model (and the plant's without plant_vehicle): a file
    mismatch: str = "0.0"
    seed: int = 0
    sensing: str = "ideal"
    vision: Tuple[Tuple[str, Any], ...] = ()    # the --vision-* overrides given, as (the nodes' vision_* parameter, value)
    estimator_process: str = "nominal"
    trajectory: str = "infinity"
    trajectory_params: str = ""      # "k=v,k=v", the nodes' trajectory_params
    current: str = ""
    current_walk: str = ""
    thrusters: str = "ideal"
    thruster_overrides: Tuple[Tuple[str, str], ...] = ()   # the --thruster-* given, as (option, value)
    allocation: str = "linear"
    command_input: str = "motor_commands"

    @property
    def period(self) -> str:
        """The tick period in s, rounded to whole ns as the nodes count it."""
        return repr(round(1e9 / float(self.rate)) / 1e9)

    @property
    def thruster_profile(self) -> ThrusterProfile:
        """The simulator's thrusters: the --thrusters profile with the --thruster-* overrides."""
        return thruster_profile(self.thrusters, self.thruster_overrides)

    @property
    def plant_delay(self) -> int:
        """The simulator's whole command latency in ticks: --delay plus the thrusters' transport delay."""
        return int(self.delay) + self.thruster_profile.delay_ticks(float(self.period))

    @property
    def predict_ticks(self) -> int:
        return self.plant_delay if self.predict else 0

    @property
    def sampled_design(self) -> bool:
        return design_for(self.published, self.governor).enabled


def settings_from(args: argparse.Namespace) -> Settings:
    """Check every option, in the order the shell version did; the first bad one raises UsageError."""
    law = check_law(args.law)
    disturbance = check_choice("--disturbance", args.disturbance, DISTURBANCES)
    mode = check_choice("--mode", args.mode, MODES)
    duration = check_number("--duration", args.duration)
    rate = check_number("--rate", args.rate)
    rtf = check_number("--rtf", args.rtf)
    ax = check_number("--ax", args.ax, positive=False)
    ay = check_number("--ay", args.ay, positive=False)
    delay = check_whole("--delay", args.delay, MAX_DELAY_TICKS, "a whole number of periods")
    domain = str(check_whole("--domain", args.domain, MAX_DOMAIN_ID)) if args.domain else None
    design = check_choice("--design", args.design, DESIGN_PRESETS)
    for option, parse, value in (("--odom-noise", noise_sigmas, args.odom_noise), ("--motor-lag", motor_lag, args.motor_lag),
                                 ("--estimator-noise", noise_sigmas, args.estimator_noise or "none"),
                                 ("--model-motor-lag", motor_lag, args.model_motor_lag)):
        try:
            parse(value)
        except ValueError as exc:
            raise UsageError(f"{option}: {exc}") from None
    lag = motor_lag(args.motor_lag)
    mismatch = check_number("--mismatch", args.mismatch, positive=False)
    if not 0.0 <= float(mismatch) < 0.6:
        raise UsageError(f"--mismatch must be in [0, 0.6), got '{args.mismatch}'")
    seed = check_whole("--seed", args.seed, 2 ** 31 - 1)
    from hippo_core.currents import current_vector, current_walk

    for option, parse, value in (("--current", current_vector, args.current),
                                 ("--current-walk", current_walk, args.current_walk)):
        try:
            parse(value)
        except ValueError as exc:
            raise UsageError(f"{option}: {exc}") from None
    for option, check in (("--sensing", lambda: load_sensing(args.sensing).validate(float(rate))),
                          ("--estimator-process", lambda: estimator_process(args.estimator_process))):
        try:
            check()
        except ValueError as exc:
            raise UsageError(f"{option}: {exc}") from None
    vision = check_vision(args, rate)
    sensing = os.path.abspath(args.sensing) if os.path.isfile(args.sensing) else args.sensing
    trajectory, trajectory_params = check_trajectory(args, ax, ay)
    profiles = {}
    for option, value in (("--thrusters", args.thrusters), ("--allocation", args.allocation)):
        if option == "--allocation" and value in ("", "linear"):
            profiles[option] = "linear"
            continue
        try:
            load_thrusters(value)
        except ValueError as exc:
            raise UsageError(f"{option}: {exc}") from None
        profiles[option] = os.path.abspath(value) if os.path.isfile(value) else value
    given = ((option, getattr(args, option[2:].replace("-", "_"))) for option, _, _ in THRUSTER_OVERRIDES)
    overrides = tuple((option, value) for option, value in given if value != "")
    for option, value in overrides:
        if option != "--thruster-curve":
            check_number(option, value, positive=False)
    try:
        thruster_profile(profiles["--thrusters"], overrides)
    except ValueError as exc:
        raise UsageError(f"{', '.join(o for o, _ in overrides)}: {exc}") from None
    vehicles = {}
    for option, value in (("--vehicle", args.vehicle), ("--plant-vehicle", args.plant_vehicle)):
        bad = vehicle_file_problem(value)
        if bad:
            raise UsageError(f"{option}: {bad}")
        vehicles[option] = os.path.abspath(vehicle_path(value)) if value else ""
    nice = os.environ.get("HIPPO_RECORDER_NICE") or "19"
    if not re.fullmatch(r"-?[0-9]+", nice) or not -20 <= int(nice) <= 19:
        raise UsageError(f"HIPPO_RECORDER_NICE must be a nice level, a whole number in -20..19, got '{nice}'")
    live_port = None if args.live is None else check_whole("--live", args.live, 65535, "a port number")
    live_nice = os.environ.get("HIPPO_LIVE_NICE") or "10"
    if not re.fullmatch(r"-?[0-9]+", live_nice):
        raise UsageError(f"HIPPO_LIVE_NICE must be a whole number (a nice level), got '{live_nice}'")
    return Settings(law=law, disturbance=disturbance, duration=duration, rate=rate, mode=mode, rtf=rtf, ax=ax, ay=ay,
                    domain=domain, namespace=args.namespace, record=args.record, published=args.published,
                    governor=not args.no_governor, delay=delay, predict=args.predict, quiet=args.quiet,
                    recorder_nice=int(nice), odom_noise=args.odom_noise, motor_lag=lag, live_port=live_port,
                    live_nice=int(live_nice), live_address=os.environ.get("HIPPO_LIVE_ADDRESS") or "127.0.0.1",
                    plant_vehicle=vehicles["--plant-vehicle"], vehicle=vehicles["--vehicle"],
                    mismatch=mismatch, seed=seed, design=design, estimator_noise=args.estimator_noise,
                    model_motor_lag=motor_lag(args.model_motor_lag), sensing=sensing, vision=vision,
                    estimator_process=args.estimator_process, trajectory=trajectory,
                    trajectory_params=trajectory_params, current=args.current, current_walk=args.current_walk,
                    thrusters=profiles["--thrusters"], thruster_overrides=overrides, allocation=profiles["--allocation"],
                    command_input=check_choice("--command-input", args.command_input,
                                               ("motor_commands", "thruster_command")))


def thruster_profile(thrusters: str, overrides: Sequence[Tuple[str, str]]) -> ThrusterProfile:
    """The profile ``thrusters`` with the --thruster-* ``overrides`` (option, value) applied."""
    given = {option[len("--thruster-"):]: value for option, value in overrides}
    return thruster_overrides(load_thrusters(thrusters), given.get("reverse"), given.get("lag"), given.get("delay"),
                              given.get("curve"), given.get("nmax"))


def write_thruster_file(s: Settings, run_dir: str) -> Optional[str]:
    """With --thruster-* overrides, the simulator's profile as a file in ``run_dir`` (its path), else None."""
    if not s.thruster_overrides:
        return None
    import yaml

    path = os.path.join(run_dir, THRUSTER_FILE)
    with open(path, "w") as fh:
        yaml.safe_dump({"thrusters": s.thruster_profile.fields()}, fh, sort_keys=False)
    return path


def check_vision(args: argparse.Namespace, rate: str):
    """The --vision-* overrides given, as the nodes' sensing parameters (``hippo_ros.sensors.sensing_parameters``;
    one not given keeps its default there, the profile's), checked by the nodes' own parameter specs and by
    the profile they make (``hippo_ros.sensors.profile_from_params``), so a bad one is a usage error before
    any node starts."""
    given = {o: v for o, v in (("--vision-rate", args.vision_rate), ("--vision-delay", args.vision_delay),
                               ("--vision-sigma", args.vision_sigma), ("--vision-outage", args.vision_outage)) if v != ""}
    if not given:
        return ()
    from hippo_ros.sensors import profile_from_params, sensing_parameters

    specs = {spec.name: spec for spec in sensing_parameters()}
    values = {name: spec.default for name, spec in specs.items() if name.startswith("vision_")}
    overrides = []
    for option, text in given.items():
        name = option[2:].replace("-", "_")
        try:
            v = tuple(float(x) for x in text.split(","))
        except ValueError:
            v = ()
        n = specs[name].length or 1
        if len(v) != n or not all(math.isfinite(x) for x in v):
            raise UsageError(f"{option} needs {'a number' if n == 1 else f'{n} numbers separated by a comma'}, got '{text}'")
        bad = specs[name].check(list(v) if n > 1 else v[0])
        if bad is None and (min(v) < 0.0 or (name == "vision_rate" and v[0] == 0.0)):
            bad = f"must be {'> 0' if name == 'vision_rate' else '>= 0'}, got '{text}'"
        if bad:
            raise UsageError(f"{option}: {bad}")
        values[name] = v if n > 1 else v[0]
        overrides.append((name, values[name]))
    try:
        profile_from_params(dict(values, sensing=args.sensing)).validate(float(rate))      # as each node makes it
    except ValueError as exc:
        raise UsageError(f"{', '.join(given)}: {exc}") from None
    return tuple(overrides)


def vision_params(s: "Settings") -> list:
    """The sensing overrides given, as node parameters (the simulator, the estimator and the controller make
    the same profile of them)."""
    return [(name, "[" + ", ".join(map(repr, map(float, v))) + "]" if isinstance(v, tuple) else repr(float(v)))
            for name, v in s.vision]


def check_trajectory(args: argparse.Namespace, ax: str, ay: str) -> Tuple[str, str]:
    """--trajectory and --trajectory-param as the nodes' trajectory, trajectory_params (a file made absolute:
    the nodes run elsewhere); built once here so a bad one is a usage error before any node starts."""
    from hippo_core.reference import PAPER_PERIOD, PAPER_Z_RATE
    from hippo_core.trajectories import TrajectoryError, build_trajectory, parse_spec

    name, f = parse_spec(args.trajectory)
    spec = f"{name}:{os.path.abspath(f)}" if f else name
    params = ",".join(args.trajectory_param or [])
    if any("," in p for p in args.trajectory_param or []):
        raise UsageError("--trajectory-param takes one K=V each (repeat the option)")
    try:
        build_trajectory(spec, params, (float(ax), float(ay), PAPER_Z_RATE, PAPER_PERIOD))
    except (TrajectoryError, ValueError, OSError) as exc:
        raise UsageError(f"--trajectory: {exc}") from None
    return spec, params


# ---- starting nodes ----

def resolve(pkg: str, exe: str) -> str:
    """What ``ros2 run PKG EXE`` would execute: PREFIX/lib/PKG/EXE of the first prefix that has PKG."""
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if prefix and os.path.exists(os.path.join(prefix, "share", "ament_index", "resource_index", "packages", pkg)):
            path = os.path.join(prefix, "lib", pkg, exe)
            if os.path.isfile(path) and os.access(path, os.X_OK):
                return path
            raise LaunchError(f"package '{pkg}' has no executable '{exe}' in {prefix}/lib/{pkg}")
    raise LaunchError(f"package '{pkg}' not found in AMENT_PREFIX_PATH")


def node_command(pkg: str, exe: str) -> List[str]:
    if shutil.which("ros2"):
        return ["ros2", "run", pkg, exe]
    return [resolve(pkg, exe)]


def yaml_string(text: str) -> str:
    """``text`` as a single-quoted YAML scalar: rcl parses ``-p name:=value`` as YAML, and a JSON object
    unquoted would be a mapping, not the string parameter."""
    return "'" + text.replace("'", "''") + "'"


def bag_path(record: str, s: Settings) -> Optional[str]:
    """The bag directory of ``--record`` (its parent is made; the recorder makes the directory), or None
    without recording. LaunchError if something other than a bag directory is in the way."""
    from hippo_bag.rosbag2 import bag_directory, is_bag_directory

    if not record:
        return None
    if record.endswith("/") or (os.path.isdir(record) and not is_bag_directory(record)
                                and not record.endswith(".mcap")):
        os.makedirs(record, exist_ok=True)
        rate = s.rate[:-2] if s.rate.endswith(".0") else s.rate
        return os.path.join(os.path.abspath(record),
                            f"{s.law}_dist-{s.disturbance}_{rate}Hz_{time.strftime('%Y%m%d-%H%M%S')}")
    bag = os.path.abspath(bag_directory(record))
    if os.path.lexists(bag) and not os.path.isdir(bag):
        raise LaunchError(f"--record {record}: {bag} exists and is not a directory (a recording is a bag "
                          "directory now); remove it or record elsewhere")
    if os.path.isdir(bag) and os.listdir(bag) and not is_bag_directory(bag):
        raise LaunchError(f"--record {record}: {bag} exists and is not a bag directory; not overwriting it")
    os.makedirs(os.path.dirname(bag), exist_ok=True)
    return bag


@dataclasses.dataclass
class Node:
    name: str
    pkg: str
    exe: str
    params: List[Tuple[str, object]]
    nice: Optional[int] = None

    def argv(self, namespace: str) -> List[str]:
        pre = ["nice", "-n", str(self.nice)] if self.nice is not None else []
        ns = ["-r", f"__ns:={namespace}"] if namespace else []
        params = []
        for k, v in self.params:
            params += ["-p", f"{k}:={_ros_literal(v)}"]
        return pre + node_command(self.pkg, self.exe) + ["--ros-args"] + ns + params


def _ros_literal(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    return str(v)


def run_info(s: Settings, domain: str) -> str:
    """The run's settings for the bag's ``hippo_run`` metadata (every value a string, as before; a waypoint
    file's points as ``waypoints``, so the bag alone names its trajectory)."""
    info = {
        "law": s.law, "disturbance": s.disturbance, "mode": s.mode, "rate_hz": s.rate, "duration_s": s.duration,
        "ax": s.ax, "ay": s.ay, "design": (("robust" if s.design == "robust" else "sampled-data") if s.sampled_design else "published"),
        "estimator_noise": s.estimator_noise or "(the design's)",
        "model_motor_lag": ",".join(map(repr, s.model_motor_lag)),
        "saturation_governor": _ros_literal(s.governor), "delay_ticks": str(s.delay),
        "predict_ticks": str(s.predict_ticks), "real_time_factor": s.rtf, "domain": domain,
        "namespace": s.namespace or "/", "odom_noise": s.odom_noise, "motor_lag": ",".join(map(repr, s.motor_lag)),
        "vehicle": s.vehicle, "plant_vehicle": s.plant_vehicle, "mismatch": s.mismatch, "seed": str(s.seed), "sensing": s.sensing,
        "vision_overrides": json.dumps({name: list(v) if isinstance(v, tuple) else v for name, v in s.vision}),
        "estimator_process": s.estimator_process, "trajectory": s.trajectory,
        "trajectory_params": s.trajectory_params, "current": s.current, "current_walk": s.current_walk,
        "thrusters": s.thrusters, "thruster_overrides": json.dumps(dict(s.thruster_overrides)),
        "allocation": s.allocation, "command_input": s.command_input}
    from hippo_core.trajectories import parse_spec, read_waypoints

    name, f = parse_spec(s.trajectory)
    if name == "waypoints" and f:
        info["waypoints"] = read_waypoints(f).tolist()
    return json.dumps(info)


def plan(s: Settings, run_dir: str, bag: Optional[str], domain: str) -> List[Node]:
    """The nodes of the run, in start order: the recorder first (it must be up before the first tick).
    Recorded, every node publishes every topic from the first tick on (``lazy_publishers`` false: the
    recorder gets what its subscriptions matched late from the publishers' history)."""
    sim_time = os.environ.get("SIMTIME") or "true"
    nodes = []
    if bag:
        nodes.append(Node("recorder", "hippo_bag", "recorder",
                          [("path", bag), ("run_info", yaml_string(run_info(s, domain))),
                           ("summary_file", os.path.join(run_dir, "recording.json")),
                           ("nice", max(s.recorder_nice, 0))],      # lowered by itself once it has subscribed
                          nice=s.recorder_nice if s.recorder_nice < 0 else None))
    if s.live_port is not None:     # (subscribes only what its clients ask for: the lazy publishers stay lazy)
        nodes.append(Node("live", "hippo_viewer", "live",
                          [("port", s.live_port), ("address", yaml_string(s.live_address)),
                           ("port_file", os.path.join(run_dir, "live.json"))], nice=s.live_nice))
    nodes.append(Node("simulator", "hippo_sim", "simulator", [
        ("mode", s.mode), ("control_period", s.period), ("duration", s.duration),
        ("disturbance", s.disturbance == "on"), ("real_time_factor", s.rtf),
        ("summary_file", os.path.join(run_dir, "summary.json")), ("wait_for_recorder", bool(bag)),
        ("command_delay_ticks", s.delay), ("odometry_noise", yaml_string(s.odom_noise)),
        ("motor_lag", "[" + ", ".join(map(repr, s.motor_lag)) + "]"), ("vehicle_file", s.plant_vehicle or s.vehicle or "''"),
        ("mismatch", s.mismatch), ("seed", s.seed), ("lazy_publishers", not bag), ("sensing", yaml_string(s.sensing)),
        ("current", yaml_string(s.current)), ("current_walk", yaml_string(s.current_walk)),
        ("thrusters", yaml_string(os.path.join(run_dir, THRUSTER_FILE) if s.thruster_overrides else s.thrusters)),
        ("command_input", s.command_input)] + vision_params(s)))
    if s.sensing != "ideal":
        nodes.append(Node("estimator", "hippo_estimation", "estimator", [
            ("sensing", yaml_string(s.sensing)), ("control_period", s.period),
            ("sync", "lockstep" if s.mode == "lockstep" else "any_source"),
            ("estimator_process", yaml_string(s.estimator_process)), ("command_delay_ticks", s.plant_delay),
            ("model_motor_lag", "[" + ", ".join(map(repr, s.model_motor_lag)) + "]"),
            ("vehicle_file", s.vehicle or "''"), ("allocation", yaml_string(s.allocation))] + vision_params(s)))
    nodes.append(Node("controller", "hippo_controller", "controller", [
        ("control_law", s.law), ("use_sim_time", sim_time), ("control_period", s.period),
        ("sampled_design", s.sampled_design), ("saturation_governor", s.governor),
        ("predict_ticks", s.predict_ticks), ("design", s.design), ("estimator_noise", yaml_string(s.estimator_noise)),
        ("model_motor_lag", "[" + ", ".join(map(repr, s.model_motor_lag)) + "]"), ("lazy_publishers", not bag),
        ("sensing", yaml_string(s.sensing)), ("estimator_process", yaml_string(s.estimator_process)),
        ("trajectory", yaml_string(s.trajectory)),
        ("trajectory_params", yaml_string(s.trajectory_params)), ("ax", s.ax), ("ay", s.ay),
        ("allocation", yaml_string(s.allocation)), ("vehicle_file", s.vehicle or "''")] + vision_params(s)))
    nodes.append(Node("reference", "hippo_controller", "reference", [
        ("ax", s.ax), ("ay", s.ay), ("lookahead_ticks", max(s.plant_delay, 1)),
        ("trajectory", yaml_string(s.trajectory)), ("trajectory_params", yaml_string(s.trajectory_params)),
        ("tick_period", s.period), ("lazy_publishers", not bag)]))
    return nodes


def _exit_code(returncode: int) -> int:
    """As a shell reports it: 128 + N for a process killed by signal N."""
    return 128 - returncode if returncode < 0 else returncode


def _pump(src, log_path: str) -> None:
    """Copy a node's output to its log file and to stderr (what ``tee`` did)."""
    with src, open(log_path, "wb") as log:
        while True:
            chunk = os.read(src.fileno(), 65536)
            if not chunk:
                return
            log.write(chunk)
            log.flush()
            try:
                sys.stderr.buffer.write(chunk)
                sys.stderr.flush()
            except (OSError, ValueError):
                pass


class Launch:
    def __init__(self, s: Settings):
        self.s = s
        self.procs: Dict[str, subprocess.Popen] = {}
        self.codes: Dict[str, int] = {}
        self.pumps: List[threading.Thread] = []
        self.interrupted = False
        self.run_dir = ""
        self.bag: Optional[str] = None

    def say(self, msg: str) -> None:
        if not self.s.quiet:
            print(f"[launch] {msg}", file=sys.stderr, flush=True)

    def _on_signal(self, signum, frame) -> None:
        self.interrupted = True

    def start(self, node: Node) -> None:
        argv = node.argv(self.s.namespace)
        log_path = os.path.join(self.run_dir, f"{node.name}.log")
        if self.s.quiet:
            with open(log_path, "wb") as log:
                p = subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT)
        else:
            p = subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
            t = threading.Thread(target=_pump, args=(p.stdout, log_path), name=f"pump-{node.name}", daemon=True)
            t.start()
            self.pumps.append(t)
        self.procs[node.name] = p

    def stop_all(self) -> None:
        """SIGINT every node still running, SIGKILL after STOP_GRACE_S (the recorder: RECORDER_GRACE_S, since
        a bag killed while it closes loses its summary)."""
        for p in self.procs.values():
            p.send_signal(signal.SIGINT)
        t0 = time.monotonic()
        for name, p in self.procs.items():
            deadline = t0 + (RECORDER_GRACE_S if name in ("recorder", "live") else STOP_GRACE_S)
            while p.poll() is None and time.monotonic() < deadline:
                time.sleep(POLL_S)
            if p.poll() is None:
                p.send_signal(signal.SIGUSR1)     # hippo_ros.common.stacks_on_sigusr1: every thread's stack to its log
                time.sleep(STACK_DUMP_S)
                print(f"{PROG}: {name} did not stop on SIGINT, killing it (its threads' stacks at that moment: "
                      f"the end of {self.run_dir}/{name}.log)", file=sys.stderr, flush=True)
                p.kill()

    def collect(self) -> None:
        for name, p in self.procs.items():
            if name not in self.codes:
                self.codes[name] = _exit_code(p.wait())
        for t in self.pumps:
            t.join(timeout=2.0)

    def wait(self) -> bool:
        """Until the simulator is done; True if a peer died first (its code is then never 0)."""
        sim = self.procs["simulator"]
        peers = [n for n in PEERS if n in self.procs]
        while not self.interrupted and sim.poll() is None:
            for name in peers:
                p = self.procs[name]
                if name not in self.codes and p.poll() is not None:
                    code = _exit_code(p.returncode)
                    print(f"{PROG}: {name} exited early (code {code}); stopping the run", file=sys.stderr, flush=True)
                    self.codes[name] = code or 1
                    return True
            time.sleep(POLL_S)
        return False

    def report(self) -> None:
        try:
            with open(os.path.join(self.run_dir, "summary.json")) as fh:
                out = json.load(fh)
        except (OSError, ValueError):
            out = {"sim_time_s": None, "wall_time_s": None, "real_time_factor": None, "ticks": None,
                   "rejected_commands": None}
        names = ["simulator", "controller", "reference"] + (["recorder"] if self.bag else []) + \
            (["estimator"] if "estimator" in self.procs else []) + \
            (["live"] if "live" in self.procs else [])
        if self.s.live_port is not None:    # the live node's address, as it wrote it once listening
            try:
                with open(os.path.join(self.run_dir, "live.json")) as fh:
                    out["live"] = json.load(fh)
            except (OSError, ValueError):
                out["live"] = None
        if self.bag:        # the recorder's own count: messages and missing ticks per topic
            try:
                with open(os.path.join(self.run_dir, "recording.json")) as fh:
                    out["recording"] = json.load(fh)
            except (OSError, ValueError):
                out["recording"] = None
            lost = (out["recording"] or {}).get("missing_ticks")
            if lost:
                print(f"launch.sh: the recorder missed {lost} ticks of per-tick topics (see 'recording' below and "
                      f"the bag's hippo_recording metadata)", file=sys.stderr, flush=True)
        out.update({"law": self.s.law, "disturbance": self.s.disturbance, "mode": self.s.mode,
                    "rate_hz": float(self.s.rate), "interrupted": self.interrupted, "run_dir": self.run_dir,
                    "pids": [self.procs[n].pid for n in names if n in self.procs], "bag": self.bag,
                    "exit_codes": {n: self.codes.get(n) for n in names}})
        info = json.loads(run_info(self.s, ""))      # every design and reality setting of the run
        for k in ("design", "estimator_noise", "model_motor_lag", "odom_noise", "motor_lag", "vehicle", "plant_vehicle",
                  "mismatch", "seed", "delay_ticks", "predict_ticks", "sensing", "thrusters", "allocation"):
            out.setdefault(k, info[k])
        print(json.dumps(out), flush=True)

    def run(self) -> int:
        s = self.s
        if s.domain is not None:
            os.environ["ROS_DOMAIN_ID"] = s.domain
        domain = os.environ.get("ROS_DOMAIN_ID", "")
        # every executable is found before anything is made or started: a missing one starts no node
        try:
            for node in plan(s, "RUN_DIR", "BAG" if s.record else None, domain):
                node.argv(s.namespace)
        except LaunchError as exc:
            print(f"{PROG}: {exc}", file=sys.stderr)
            return 1
        try:
            self.bag = bag_path(s.record, s)
        except (LaunchError, OSError) as exc:
            print(f"{PROG}: {exc}", file=sys.stderr)
            return 1
        self.run_dir = tempfile.mkdtemp(prefix="hippo-run.", dir=os.environ.get("TMPDIR") or "/tmp")
        os.environ["ROS_LOG_DIR"] = os.path.join(self.run_dir, "ros_log")
        write_thruster_file(s, self.run_dir)
        self.say(f"ROS_DOMAIN_ID={domain}  logs: {self.run_dir}  "
                 f"(switch the law: scripts/param.sh set {s.namespace}/controller control_law LAW)")
        # caught before the first node starts: the nodes then begin with the default dispositions (exec
        # resets a caught signal), even if this process was started with SIGINT ignored
        signal.signal(signal.SIGINT, self._on_signal)
        signal.signal(signal.SIGTERM, self._on_signal)
        start_failed = False
        for node in plan(s, self.run_dir, self.bag, domain):
            if self.interrupted:
                break
            try:
                self.start(node)
            except OSError as exc:
                print(f"{PROG}: cannot start {node.name}: {exc}", file=sys.stderr, flush=True)
                start_failed = True
                break
        if not (self.interrupted or start_failed):
            p = self.procs
            self.say(f"started simulator ({p['simulator'].pid}), controller ({p['controller'].pid}), "
                     f"reference ({p['reference'].pid})"
                     + (f", recorder ({p['recorder'].pid}) -> {self.bag}" if self.bag else "")
                     + (f", live ({p['live'].pid}) on {s.live_address}:{s.live_port}" if "live" in p else "")
                     + f": {s.law}, disturbance {s.disturbance}, {s.mode}, {s.rate} Hz, {s.duration} s")
        peer_died = self.wait() if not (self.interrupted or start_failed) else False
        if not (peer_died or start_failed or self.interrupted):
            time.sleep(SETTLE_S)
        told = self.interrupted
        if told:
            self.say("stopping (signal)")
        self.stop_all()
        self.collect()
        if self.interrupted and not told:
            self.say("stopping (signal)")
        self.report()
        if self.interrupted:
            return 130
        rc = 0
        for name in ["simulator"] + [n for n in PEERS if n in self.procs]:
            code = self.codes.get(name)
            if code == 130 and (peer_died or start_failed):
                # stopped by this launcher's SIGINT while still starting, because another node failed: not a
                # failure of its own (the run has failed through the other)
                rc = 1
                print(f"{PROG}: {name} was stopped while starting (exit 130); its output: {self.run_dir}/{name}.log",
                      file=sys.stderr)
            elif code != 0:
                rc = 1
                print(f"{PROG}: {name} failed (exit {'?' if code is None else code}); its output: "
                      f"{self.run_dir}/{name}.log", file=sys.stderr)
        return rc


def main(argv: Optional[Sequence[str]] = None) -> int:
    try:
        args = parse_args(argv)
        if args.check_law:
            for law in args.check_law:
                check_law(law, option=None)
            return 0
        s = settings_from(args)
    except UsageError as exc:
        print(f"{PROG}: {exc}", file=sys.stderr)
        return 2
    return Launch(s).run()


if __name__ == "__main__":
    sys.exit(main())
