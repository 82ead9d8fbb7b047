#!/usr/bin/env bash
# One-command set-up of the hippo workspace.
#
#   scripts/setup.sh [--force] [--viewer]
#
# 1. installs the apt prerequisites that are missing (cmake, g++, make, Python headers/venv),
# 2. creates the project venv (.venv, or $HIPPO_VENV) from the pinned lock requirements/pypi.lock
#    (ROS 2 Jazzy wheels from PyPI + numpy, scipy, numba, matplotlib, mcap, pytest, hypothesis),
#    installed by uv (requirements/uv.txt; pip where uv cannot be had);
#    where a ROS 2 Jazzy install is already sourced (Ubuntu 24.04, apt) the venv sees the system
#    packages instead and only the non-ROS tools are installed into it (requirements/system-ros.txt),
#    with every module compiled to bytecode (beside the build: a shell with PYTHONDONTWRITEBYTECODE=1 never
#    writes it, and each process then compiles numba, numpy and rclpy at its start),
# 3. colcon-builds ros2_ws,
# 4. compiles the numba kernels into their cache (python -m hippo_experiments.warm),
# 5. with --viewer only: scripts/setup_viewer.sh, the browser side of scripts/view.sh (Debian's
#    chromium, the npm packages of viewer/; docs/viewer.md).
# Idempotent: each step is skipped when the stamp of its inputs is unchanged, so a second run with
# nothing changed takes a few seconds. --force redoes every step.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${HIPPO_VENV:-$ROOT/.venv}"
FORCE=0
VIEWER=0
for a in "$@"; do
  case "$a" in
    --force) FORCE=1 ;;
    --viewer) VIEWER=1 ;;
    -h|--help) sed -n '2,19p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "setup.sh: unknown option '$a' (see --help)" >&2; exit 2 ;;
  esac
done
say() { printf '[setup] %s\n' "$*" >&2; }
sha() { sha256sum | cut -c1-16; }
# pip on these machines warns about each absent local index location: keep real messages only
quiet_pip() { "$VENV/bin/python" -m pip "$@" 2>&1 | { grep -v "^WARNING: Location 'file:" || true; }; return "${PIPESTATUS[0]}"; }

# ---- which ROS world -------------------------------------------------------------------------
if [ -n "${ROS_DISTRO:-}" ] && [ "${ROS_DISTRO}" = jazzy ] && [ -d "/opt/ros/jazzy" ] \
   && [[ ":${AMENT_PREFIX_PATH:-}:" == *":/opt/ros/jazzy:"* ]]; then
  WORLD=system
else
  WORLD=pypi
fi
PY="${HIPPO_PYTHON:-python3}"
[ "$WORLD" = system ] && PY=/usr/bin/python3
say "ROS world: $WORLD (python: $("$PY" -c 'import sys; print(sys.executable, sys.version.split()[0])'))"

# ---- 1. apt prerequisites ----------------------------------------------------------------------
missing=()
for t in cmake g++ make; do command -v "$t" >/dev/null 2>&1 || missing+=("$t"); done
if ! "$PY" -c 'import sysconfig, os, sys; sys.exit(0 if os.path.exists(os.path.join(sysconfig.get_paths()["include"], "Python.h")) else 1)'; then
  missing+=(python3-dev)
fi
if ! "$PY" -c 'import venv, ensurepip' >/dev/null 2>&1; then missing+=(python3-venv); fi
if [ ${#missing[@]} -gt 0 ]; then
  say "installing apt packages: ${missing[*]}"
  SUDO=""
  if [ "$(id -u)" != 0 ]; then
    command -v sudo >/dev/null 2>&1 && SUDO=sudo || { echo "setup.sh: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  fi
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}" >/dev/null
fi

# ---- 2. venv from the lock ---------------------------------------------------------------------
if [ "$WORLD" = pypi ]; then REQ="$ROOT/requirements/pypi.lock"; else REQ="$ROOT/requirements/system-ros.txt"; fi
want="$( (cat "$REQ"; echo "$WORLD"; "$PY" -c 'import sys; print(sys.version)') | sha)"
have="$(cat "$VENV/.hippo-stamp" 2>/dev/null || true)"
if [ "$FORCE" = 1 ] || [ "$want" != "$have" ]; then
  if [ ! -x "$VENV/bin/python" ]; then
    say "creating venv $VENV"
    if [ "$WORLD" = system ]; then "$PY" -m venv --system-site-packages "$VENV"; else "$PY" -m venv "$VENV"; fi
  fi
  say "installing $(grep -cvE '^\s*(#|$)' "$REQ") pinned packages from ${REQ#$ROOT/} (first time: about a minute)"
  quiet_pip install -q --disable-pip-version-check --upgrade "pip>=23" >/dev/null
  if [ "$WORLD" = pypi ]; then
    # uv (requirements/uv.txt) installs the lock in parallel; pip where uv cannot be had or fails.
    # --native-tls: the system's certificate store, as pip's (without it uv trusts only its own bundled
    # roots, and behind a TLS-inspecting proxy with SSL_CERT_FILE unset it failed: UnknownIssuer)
    if quiet_pip install -q --disable-pip-version-check -r "$ROOT/requirements/uv.txt" >/dev/null 2>&1 \
       && "$VENV/bin/uv" pip install --quiet --native-tls --python "$VENV/bin/python" --no-deps -r "$REQ"; then
      :
    else
      say "uv was not available or failed: installing with pip"
      quiet_pip install -q --disable-pip-version-check --no-deps -r "$REQ"
    fi
  else
    # keep the system's numpy (apt: 1.26); the tools must resolve against it
    "$VENV/bin/python" -c 'import numpy; print("numpy==" + numpy.__version__)' > "$VENV/numpy-constraint.txt"
    quiet_pip install -q --disable-pip-version-check -c "$VENV/numpy-constraint.txt" -r "$REQ"
  fi
  echo "$want" > "$VENV/.hippo-stamp"
else
  say "venv up to date ($VENV)"
fi

# ---- 2b. bytecode ------------------------------------------------------------------------------
# The venv's modules compiled to bytecode once, here, beside the build: a shell with
# PYTHONDONTWRITEBYTECODE=1 (set in many container images) never writes the caches, and every node,
# CLI and test process then compiled numba, numpy and rclpy from source at its start, about 1.5 s of
# CPU each (docs/reliability.md §5). Tests directories of the packages are left out.
mkdir -p "$ROOT/ros2_ws/log"
bytecode=0
if [ "$FORCE" = 1 ] || [ "$want" != "$(cat "$VENV/.hippo-bytecode" 2>/dev/null || true)" ]; then bytecode=1; fi
if [ "$bytecode" = 1 ]; then
  say "compiling the venv's modules to bytecode"
  site="$("$VENV/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')"
  "$VENV/bin/python" -m compileall -q -j 0 -x '/tests?/' "$site" > "$ROOT/ros2_ws/log/bytecode.log" 2>&1 &
  bytecode_pid=$!
fi

# ---- 3. colcon build, 4. the numba kernels compiled into the cache (side by side) ---------------
# 4 (hippo_experiments.warm: the paper loop, then the loop with the estimator's current state, beside the sampled loop on
# two cores; the test processes, the nodes and the headless runs then load them instead of compiling
# the same kernels at once; the cache is keyed by the sources' digest, so this follows every change) needs only
# hippo_core, which colcon links first: it starts then, while the message packages compile (C, most
# of the build's time). numba keys its cache by the source's path, so the kernels are compiled from
# the path the workspace imports them from, build/hippo_core.
WS="$ROOT/ros2_ws"
src_sha="$( (cd "$WS" && find src -type f ! -path '*/__pycache__/*' ! -name '*.nbi' ! -name '*.nbc' -print0 | sort -z | xargs -0 sha256sum; cat "$VENV/.hippo-stamp") | sha)"
export NUMBA_CACHE_DIR="${NUMBA_CACHE_DIR:-$ROOT/.cache/numba}"
warm_stamp="$NUMBA_CACHE_DIR/.hippo-warm-stamp"
build=0; warm=0
if [ "$FORCE" = 1 ] || [ "$src_sha" != "$(cat "$WS/install/.hippo-stamp" 2>/dev/null || true)" ]; then build=1; fi
if [ "${HIPPO_JIT:-1}" != 0 ] && { [ "$FORCE" = 1 ] || [ "$src_sha" != "$(cat "$warm_stamp" 2>/dev/null || true)" ]; }; then warm=1; fi
mkdir -p "$WS/log"
warm_kernels() {
  # the kernels, once hippo_core is linked at build/hippo_core (by this build, or an earlier one)
  local waited=0
  until [ -e "$WS/build/hippo_core/hippo_core/_jit.py" ]; do
    if [ "$build" = 1 ] && ! kill -0 "$build_pid" 2>/dev/null; then return 1; fi
    sleep 0.5; waited=$((waited + 1))
    [ "$waited" -lt 1200 ] || { echo "setup.sh: build/hippo_core did not appear within 10 min" >&2; return 1; }
  done
  (
    export PYTHONPATH="$WS/build/hippo_core:$WS/src/hippo_experiments${PYTHONPATH:+:$PYTHONPATH}"
    "$VENV/bin/python" -m hippo_experiments.warm paper sensing > "$WS/log/warm-paper.log" 2>&1 &
    p1=$!
    "$VENV/bin/python" -m hippo_experiments.warm sampled > "$WS/log/warm-sampled.log" 2>&1 || { cat "$WS/log/warm-sampled.log" >&2; exit 1; }
    wait "$p1" || { cat "$WS/log/warm-paper.log" >&2; exit 1; }
  ) || { echo "setup.sh: compiling the kernels failed (logs: $WS/log/warm-*.log)" >&2; return 1; }
}
if [ "$build" = 1 ]; then
  say "colcon build (ros2_ws)"
  (
    set +u
    if [ "$WORLD" = system ]; then source /opt/ros/jazzy/setup.bash; fi
    source "$VENV/bin/activate"
    if [ "$WORLD" = pypi ]; then
      export AMENT_PREFIX_PATH="$VENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
      export CMAKE_PREFIX_PATH="$VENV${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"
    fi
    cd "$WS"
    # ros2_ws/src/vendor/tf2_msgs stands in for geometry2's tf2_msgs, which the PyPI wheels lack, and
    # vendor/hippo_control_msgs for the HippoCampus stack's messages; where an installed underlay (a
    # prefix of AMENT_PREFIX_PATH outside this workspace) has the real one, that one is used
    skip=()
    for pkg in tf2_msgs hippo_control_msgs; do
      IFS=: read -r -a prefixes <<< "${AMENT_PREFIX_PATH:-}"
      for pre in ${prefixes[@]+"${prefixes[@]}"} $([ "$WORLD" = system ] && echo /opt/ros/jazzy); do
        case "$pre" in "$WS"/*) continue ;; esac
        if [ -d "$pre/share/$pkg" ]; then skip+=("$pkg"); break; fi
      done
    done
    if [ ${#skip[@]} -gt 0 ]; then skip=(--packages-skip "${skip[@]}"); fi
    python -m colcon build --symlink-install --event-handlers console_cohesion- summary- ${skip[@]+"${skip[@]}"} \
      --cmake-args -DBUILD_TESTING=OFF -DPython3_EXECUTABLE="$VENV/bin/python" \
      > "$WS/build.log" 2>&1 || { tail -n 60 "$WS/build.log" >&2; echo "setup.sh: colcon build failed (full log: $WS/build.log)" >&2; exit 1; }
  ) &
  build_pid=$!
fi
if [ "$warm" = 1 ]; then
  say "compiling the kernels into numba's cache (first time after a change: about a minute)"
  warm_kernels & warm_pid=$!
fi
if [ "$build" = 1 ]; then
  wait "$build_pid" || { [ "$warm" = 1 ] && kill "$warm_pid" 2>/dev/null; exit 1; }
  # the workspace's own modules and the generated message modules, to bytecode as the venv's (2b)
  "$VENV/bin/python" -m compileall -q -j 0 "$WS/src" "$WS/install" > "$WS/log/bytecode-ws.log" 2>&1 || true
  echo "$src_sha" > "$WS/install/.hippo-stamp"
else
  say "workspace up to date"
fi
if [ "$warm" = 1 ]; then
  wait "$warm_pid" || exit 1
  mkdir -p "$(dirname "$warm_stamp")"
  echo "$src_sha" > "$warm_stamp"
fi
if [ "$bytecode" = 1 ]; then
  # (compileall exits 1 when a file does not compile: some packages ship templates named .py)
  wait "$bytecode_pid" || true
  echo "$want" > "$VENV/.hippo-bytecode"
fi
if [ "$VIEWER" = 1 ]; then
  if [ "$FORCE" = 1 ]; then "$ROOT/scripts/setup_viewer.sh" --force; else "$ROOT/scripts/setup_viewer.sh"; fi
fi
say "done. Environment: source scripts/env.sh"
