#!/usr/bin/env bash
# Benchmarks (not timed tests): scripts/bench.sh [headless|ros|all]   (default: all)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/scripts/setup.sh" >&2
source "$ROOT/scripts/env.sh"
what="${1:-all}"
case "$what" in
  headless) python "$ROOT/bench/headless_compare.py" ;;
  ros) python "$ROOT/bench/ros_rtf.py" ;;
  all) python "$ROOT/bench/headless_compare.py"; python "$ROOT/bench/ros_rtf.py" ;;
  *) echo "bench.sh: unknown benchmark '$what' (known: headless, ros, all)" >&2; exit 2 ;;
esac
