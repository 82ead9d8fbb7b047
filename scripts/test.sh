#!/usr/bin/env bash
# Run the hippo test suite: sets the workspace up when needed (scripts/setup.sh), then pytest.
#   scripts/test.sh [--fast] [pytest args...]      e.g.  scripts/test.sh -k sampled -x
# Default: the whole suite, every tier (.ci/run runs this). --fast: the unit and the in-process ROS
# tiers only, -m "unit or ros" (about 17 s of wall time on 2 cores once the numba caches are warm); a -m
# of your own given with --fast replaces that selection. The tiers unit, closed_loop, ros and launch are
# registered in pytest.ini and given to each test by tests/conftest.py. No test collected is an error.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
args=()
for a in "$@"; do
  if [ "$a" = "--fast" ]; then args=(-m "unit or ros" ${args[@]+"${args[@]}"}); else args+=("$a"); fi
done
"$ROOT/scripts/setup.sh" >&2
source "$ROOT/scripts/env.sh"
cd "$ROOT"
set +e
python -m pytest ${args[@]+"${args[@]}"}
rc=$?
set -e
if [ "$rc" = 5 ]; then echo "test.sh: pytest collected no tests" >&2; exit 1; fi
exit "$rc"
