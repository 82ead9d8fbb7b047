#!/usr/bin/env bash
# A recorded run (or a live one) in Foxglove Studio 1.48, headless, as screenshots (docs/viewer.md):
#   scripts/view.sh BAG [--layout FILE] [--time S] --screenshot OUT.png [--panels DIR]
#   scripts/view.sh --live ws://127.0.0.1:PORT --screenshot OUT.png [--count N --interval S]
# A thin wrapper of ros2_ws/src/hippo_viewer/hippo_viewer/view.py (--help: every option). The input is
# checked before any browser starts; the browser side comes from scripts/setup.sh --viewer.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
[ -f "$ROOT/ros2_ws/install/setup.bash" ] || "$ROOT/scripts/setup.sh" >&2
source "$ROOT/scripts/env.sh"
exec python -m hippo_viewer.view "$@"
