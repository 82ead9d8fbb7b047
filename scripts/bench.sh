#!/usr/bin/env bash
# Benchmarks (not timed tests): scripts/bench.sh [headless]   (default: all)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/scripts/setup.sh" >&2
source "$ROOT/scripts/env.sh"
what="${1:-all}"
case "$what" in
  headless|all) python "$ROOT/bench/headless_compare.py" ;;
  *) echo "bench.sh: unknown benchmark '$what' (known: headless, all)" >&2; exit 2 ;;
esac
