#!/usr/bin/env bash
# The README's pictures of the mission families: scripts/mission_figures.sh [OUT_DIR] [--duration S]
# (hippo_experiments/mission_figures.py; default OUT_DIR docs/img)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/scripts/setup.sh" >&2
source "$ROOT/scripts/env.sh"
exec python -m hippo_experiments.mission_figures "$@"
