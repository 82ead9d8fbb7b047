#!/usr/bin/env bash
# Lint the workspace's Python (ruff, configured in pyproject.toml): scripts/lint.sh [ruff check args...]
# Sets the workspace up when needed (ruff comes from the pinned lock). .ci/run runs it before the tests.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/scripts/setup.sh" >&2
source "$ROOT/scripts/env.sh"
cd "$ROOT"
ruff check "$@" ros2_ws/src tests bench
