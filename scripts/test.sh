#!/usr/bin/env bash
# Run the whole hippo test suite: sets the workspace up when needed (scripts/setup.sh), then pytest.
#   scripts/test.sh [pytest args...]      e.g.  scripts/test.sh -k sampled -x
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/scripts/setup.sh" >&2
source "$ROOT/scripts/env.sh"
cd "$ROOT"
set +e
python -m pytest "$@"
rc=$?
set -e
if [ "$rc" = 5 ]; then echo "test.sh: pytest collected no tests" >&2; exit 1; fi
exit "$rc"
