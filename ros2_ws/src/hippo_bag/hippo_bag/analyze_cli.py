"""scripts/analyze.sh BAG [BAG ...]: metrics table (and JSON, CSV, a report) from recorded runs."""
from __future__ import annotations

import argparse
import json
import sys

from .analysis import load_run
from .reader import BagError
from .report import table, write_csv, write_report


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="analyze.sh", description=(
        "Metrics of recorded hippo runs (MCAP bags), one row per bag labelled from its metadata: rms, "
        "mean/max error after 20 s, mean over the last 20 s, saturation fraction, control effort. "
        "Needs no ROS environment. Damaged or truncated bags are read as far as they are readable."))
    ap.add_argument("bags", nargs="+", metavar="BAG", help="MCAP files written by the recorder")
    ap.add_argument("--json", action="store_true", help="one JSON object per bag on stdout (the table goes to stderr)")
    ap.add_argument("--csv", metavar="FILE", help="also write the table as CSV")
    ap.add_argument("--report", metavar="DIR", help="write report.md and its figures into DIR")
    args = ap.parse_args(argv)
    runs, failed = [], 0
    for path in args.bags:
        try:
            run = load_run(path)
        except BagError as exc:
            print(f"analyze.sh: error: {exc}", file=sys.stderr)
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
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
