#!/usr/bin/env bash
# Benchmarks (not timed tests): scripts/bench.sh [headless|ros|campaign|all] [ARGS...]   (default: all)
# campaign: bench/campaign_bench.py (Dask against the local pool, 2 workers over 1, ~2,000 jobs); ARGS go to it
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/scripts/setup.sh" >&2
source "$ROOT/scripts/env.sh"
what="${1:-all}"
case "$what" in
  headless) python "$ROOT/bench/headless_compare.py" ;;
  ros) python "$ROOT/bench/ros_rtf.py" ;;
  campaign) shift; python "$ROOT/bench/campaign_bench.py" "$@" ;;
  all) python "$ROOT/bench/headless_compare.py"; python "$ROOT/bench/ros_rtf.py"; python "$ROOT/bench/campaign_bench.py" ;;
  *) echo "bench.sh: unknown benchmark '$what' (known: headless, ros, campaign, all)" >&2; exit 2 ;;
esac
