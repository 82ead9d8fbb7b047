#!/usr/bin/env bash
# Get or set a parameter of a running node (where ros2cli is absent; else `ros2 param ...` works too).
#   scripts/param.sh set /controller control_law concave_passive
#   scripts/param.sh get /controller control_law
#   scripts/param.sh list /controller
# Uses the environment's ROS_DOMAIN_ID (scripts/launch.sh prints the one of its run).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$ROOT/scripts/env.sh"
exec python -m hippo_controller.param_tool "$@"
