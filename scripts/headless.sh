#!/usr/bin/env bash
# Headless (ROS-free) closed-loop simulation: one run, or the paper's comparison (--compare).
# Sets the workspace up when needed. Run with --help for every option.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
case " $* " in *" -h "*|*" --help "*) ;; *) "$ROOT/scripts/setup.sh" >&2 ;; esac
[ -f "$ROOT/ros2_ws/install/setup.bash" ] || "$ROOT/scripts/setup.sh" >&2
source "$ROOT/scripts/env.sh"
exec python -m hippo_experiments.headless_cli "$@"
