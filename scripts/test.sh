#!/usr/bin/env bash
# Run the hippo test suite: sets the workspace up when needed (scripts/setup.sh), then pytest.
#   scripts/test.sh [--fast] [pytest args...]      e.g.  scripts/test.sh -k sampled -x
# Default: the whole suite, every tier (.ci/run runs this), over both cores: pytest-xdist with
# HIPPO_TEST_WORKERS workers (default 2; each claims ROS domain ids of its own, tests/ros_harness.py),
# the tests of a module that share a fixture kept on one worker (--dist loadgroup, tests/conftest.py).
# An -n of your own (-n 0: one process) or -p no:xdist replaces that. --fast: the unit and the in-process
# ROS tiers only, -m "unit or ros" (about a minute and a half of wall time here); a -m of your own given
# with --fast replaces that selection. The tiers unit, closed_loop, ros and launch are registered in
# pytest.ini and given to each test by tests/conftest.py. No test collected is an error.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
case " $* " in *" -h "*|*" --help "*) sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//'
  echo "pytest's own options: source scripts/env.sh; python -m pytest --help"; exit 0 ;; esac
args=()
workers=yes
for a in "$@"; do
  case "$a" in
    --fast) args=(-m "unit or ros" ${args[@]+"${args[@]}"}) ;;
    -n|-n*|--numprocesses|--numprocesses=*|no:xdist) workers=no; args+=("$a") ;;
    *) args+=("$a") ;;
  esac
done
if [ "$workers" = yes ]; then args=(-n "${HIPPO_TEST_WORKERS:-2}" --dist loadgroup ${args[@]+"${args[@]}"}); fi
"$ROOT/scripts/setup.sh" >&2
source "$ROOT/scripts/env.sh"
cd "$ROOT"
set +e
python -m pytest ${args[@]+"${args[@]}"}
rc=$?
set -e
if [ "$rc" = 5 ]; then echo "test.sh: pytest collected no tests" >&2; exit 1; fi
exit "$rc"
