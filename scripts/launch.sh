#!/usr/bin/env bash
# Start the hippo suite (simulator, controller, reference; with --record also the recorder) as
# separate processes and wait for the run; one line of JSON on stdout at the end.
# A thin wrapper of ros2_ws/src/hippo_bringup/hippo_bringup/launch.py: run with --help for every option.
# Sets the workspace up first unless HIPPO_SKIP_SETUP=1 (not for --help).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
case " $* " in
  *" -h "*|*" --help "*) [ -f "$ROOT/ros2_ws/install/setup.bash" ] || "$ROOT/scripts/setup.sh" >&2 ;;
  *) [ "${HIPPO_SKIP_SETUP:-0}" = 1 ] || "$ROOT/scripts/setup.sh" >&2 ;;
esac
source "$ROOT/scripts/env.sh"
exec python -m hippo_bringup.launch "$@"
