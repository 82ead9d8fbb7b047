# Source me:  source scripts/env.sh
# Gives the hippo environment: the project venv, the ROS 2 prefixes (the venv's PyPI wheels, or a
# sourced apt Jazzy), the workspace overlay, and ROS isolation (own domain id, localhost-only
# discovery, per-shell log dir). Run scripts/setup.sh once first (scripts/test.sh does it for you).
_hippo_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
_hippo_venv="${HIPPO_VENV:-$_hippo_root/.venv}"
if [ ! -x "$_hippo_venv/bin/python" ] || [ ! -f "$_hippo_root/ros2_ws/install/setup.bash" ]; then
  echo "env.sh: the workspace is not set up; run $_hippo_root/scripts/setup.sh" >&2
  return 1 2>/dev/null || exit 1
fi
_hippo_u=$(set +o | grep nounset); set +u   # colcon's setup.bash is not set -u safe
if [ -z "${ROS_DISTRO:-}" ] || [[ ":${AMENT_PREFIX_PATH:-}:" != *":/opt/ros/jazzy:"* ]]; then
  export AMENT_PREFIX_PATH="$_hippo_venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
  export CMAKE_PREFIX_PATH="$_hippo_venv${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"
fi
source "$_hippo_venv/bin/activate"
source "$_hippo_root/ros2_ws/install/setup.bash"
eval "$_hippo_u"
export HIPPO_ROOT="$_hippo_root"
# isolation: a domain id of this checkout's own (the same in every shell, so scripts/param.sh finds
# what scripts/launch.sh started; export ROS_DOMAIN_ID first to choose), no network traffic
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( $(printf '%s' "$_hippo_root" | cksum | cut -d' ' -f1) % 90 + 10 ))}"
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
export ROS_LOG_DIR="${ROS_LOG_DIR:-$_hippo_root/.cache/ros_log}"
export NUMBA_CACHE_DIR="${NUMBA_CACHE_DIR:-$_hippo_root/.cache/numba}"
export MPLBACKEND="${MPLBACKEND:-Agg}"
unset _hippo_root _hippo_venv _hippo_u
