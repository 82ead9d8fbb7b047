#!/usr/bin/env bash
# Metrics table, JSON/CSV and a report from recorded runs:  scripts/analyze.sh BAG [BAG ...] [--json]
#   [--csv FILE] [--report DIR]   (BAG: a bag directory, an .mcap file, or a directory of them; needs no
#   ROS environment at run time: mcap + mcap-ros2-support)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
[ -f "$ROOT/ros2_ws/install/setup.bash" ] || "$ROOT/scripts/setup.sh" >&2
source "$ROOT/scripts/env.sh"
exec python -m hippo_bag.analyze_cli "$@"
