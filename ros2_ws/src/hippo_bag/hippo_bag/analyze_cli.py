"""scripts/analyze.sh BAG [BAG ...]: metrics table (and JSON, CSV, a report) from recorded runs."""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile

from .reader import BagError
from .rosbag2 import is_bag_directory

EXIT_BAG_ERROR, EXIT_USAGE, EXIT_INCOMPLETE = 1, 2, 3


def _die(msg: str):
    print(f"analyze.sh: error: {msg}", file=sys.stderr)
    raise SystemExit(EXIT_USAGE)


def _probe_dir(d: str, what: str) -> None:
    """Fail (exit 2) unless a file can be created in the existing directory ``d``."""
    try:
        with tempfile.NamedTemporaryFile(dir=d, prefix=".analyze-probe-"):
            pass
    except OSError as exc:
        _die(f"{what}: cannot write into {d} ({exc.strerror or exc})")


def _check_csv(path: str) -> None:
    if os.path.isdir(path):
        _die(f"--csv {path}: is a directory; give the name of the CSV file to write")
    parent = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(parent):
        _die(f"--csv {path}: the directory {parent} does not exist")
    if os.path.exists(path) and not os.access(path, os.W_OK):
        _die(f"--csv {path}: the file exists and is not writable")
    _probe_dir(parent, f"--csv {path}")


def _prepare_report_dir(path: str) -> list:
    """Create the report directory (and missing parents) now, so a bad path fails before any work;
    returns the directories created (removed again if nothing gets written)."""
    if os.path.exists(path) and not os.path.isdir(path):
        _die(f"--report {path}: exists and is not a directory")
    created, d = [], os.path.abspath(path)
    while not os.path.isdir(d):
        created.append(d)
        parent = os.path.dirname(d)
        if parent == d:
            break
        if os.path.exists(parent) and not os.path.isdir(parent):
            _die(f"--report {path}: {parent} is not a directory")
        d = parent
    for c in reversed(created):
        try:
            os.mkdir(c)
        except OSError as exc:
            _remove_empty(created)
            _die(f"--report {path}: cannot create {c} ({exc.strerror or exc})")
    _probe_dir(os.path.abspath(path), f"--report {path}")
    return created


def _remove_empty(dirs: list) -> None:
    for d in dirs:                       # innermost first
        try:
            os.rmdir(d)
        except OSError:
            pass


def _expand(paths: list) -> list:
    """Bags from the arguments: an .mcap file or a bag directory (metadata.yaml + <name>_0.mcap, as the
    recorder and rosbag2 write it) as given; any other directory as the bags directly inside it (bag
    directories and .mcap files, in name order)."""
    out = []
    for p in paths:
        if os.path.isdir(p) and not is_bag_directory(p):
            bags = sorted(os.path.join(p, f) for f in os.listdir(p)
                          if (f.endswith(".mcap") and os.path.isfile(os.path.join(p, f)))
                          or is_bag_directory(os.path.join(p, f)))
            out.append(bags if bags else [(p, f"{p}: is a directory with no bags in it (no bag directory, "
                                              "no .mcap file)")])
        else:
            out.append([p])
    return [b for group in out for b in group]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="analyze.sh", formatter_class=argparse.RawDescriptionHelpFormatter, description=(
        "Metrics of recorded hippo runs (MCAP bags), one row per bag labelled from its metadata: rms, "
        "mean/max error after 20 s, mean over the last 20 s, saturation fraction, control effort, and\n"
        "the completeness of the bag: the ticks the run had (from the run metadata) and the ticks the bag\n"
        "holds per topic (odometry/setpoint/motor_commands/controller_state/motor_torques); a difference\n"
        "is a warning. Needs no ROS environment. Damaged or truncated bags are read as far as they are\n"
        "readable."), epilog=(
        "BAG is a bag directory (metadata.yaml + NAME_0.mcap, as the recorder and `ros2 bag record -s mcap`\n"
        "write it; one whose metadata.yaml is missing because the recorder was killed is read from its .mcap),\n"
        "an .mcap file, or a directory of bags: every bag directory and *.mcap file directly inside it, in\n"
        "name order (e.g. a runs/<timestamp> directory of scripts/run_experiment.sh).\n"
        "Output paths are checked before any bag is read: --csv needs an existing, writable directory;\n"
        "--report creates DIR (and its parents) if needed.\n"
        "Exit status: 0 every bag analysed; 1 a bag could not be analysed (the others still are); 2 bad\n"
        "usage or an output path that cannot be written; 3 (--strict only) a bag lacks ticks of its run\n"
        "or does not say how many ticks the run had."))
    ap.add_argument("bags", nargs="+", metavar="BAG", help="bag directories or MCAP files written by the recorder, or directories of them")
    ap.add_argument("--json", action="store_true", help="one JSON object per bag on stdout (the table goes to stderr)")
    ap.add_argument("--csv", metavar="FILE", help="also write the table as CSV")
    ap.add_argument("--report", metavar="DIR", help="write report.md and its figures into DIR")
    ap.add_argument("--strict", action="store_true",
                    help="exit with status 3 if a bag is not complete (a tick missing on any tick topic)")
    args = ap.parse_args(argv)
    created = _prepare_report_dir(args.report) if args.report else []
    if args.csv:
        _check_csv(args.csv)
    # the analysis (hippo_core, numba: about a second) only now that the options are good
    from .analysis import load_run
    from .report import table, write_csv, write_report

    runs, failed = [], 0
    for item in _expand(args.bags):
        if isinstance(item, tuple):
            print(f"analyze.sh: error: {item[1]}", file=sys.stderr)
            failed += 1
            continue
        try:
            run = load_run(item)
        except BagError as exc:
            print(f"analyze.sh: error: {exc}", file=sys.stderr)
            failed += 1
            continue
        except Exception as exc:  # noqa: BLE001 - one bag's unforeseen problem must not stop the others
            print(f"analyze.sh: error: {item}: could not be analysed ({type(exc).__name__}: {exc})", file=sys.stderr)
            failed += 1
            continue
        for w in run.warnings:
            print(f"analyze.sh: warning: {w}", file=sys.stderr)
        runs.append(run)
    if runs:
        tab = table(runs)
        print(tab, file=sys.stderr if args.json else sys.stdout)
        if args.json:
            for r in runs:
                print(json.dumps(r.summary()))
        if args.csv:
            write_csv(runs, args.csv)
            print(f"analyze.sh: wrote {args.csv}", file=sys.stderr)
        if args.report:
            print(f"analyze.sh: wrote {write_report(runs, args.report)}", file=sys.stderr)
    elif created:
        _remove_empty(created)
    incomplete = [r for r in runs if not r.complete] if args.strict else []
    for r in incomplete:
        why = "lacks ticks of its run" if r.ticks_run is not None else "does not say how many ticks its run had"
        print(f"analyze.sh: error: --strict: {r.path} {why}", file=sys.stderr)
    if failed:
        return EXIT_BAG_ERROR
    return EXIT_INCOMPLETE if incomplete else 0


if __name__ == "__main__":
    sys.exit(main())
