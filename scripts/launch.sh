#!/usr/bin/env bash
# Start the hippo suite (simulator, controller, reference) as separate processes and wait for the run.
#
#   scripts/launch.sh [--law L] [--disturbance on|off] [--duration S] [--rate HZ]
#                     [--mode lockstep|realtime] [--rtf X] [--ax M --ay M] [--domain N]
#                     [--namespace NS] [--record PATH] [--published] [--no-governor] [--delay N [--predict]] [--quiet]
#
# --delay N makes every command act N control periods late (simulator command_delay_ticks);
# --predict turns on the controller's latency compensation for it (predict_ticks = N).
# --published runs Passive/C-Passive as published (continuous-time design) instead of the
# sampled-data design; --no-governor runs the design without C-Passive's saturation governor
# (docs/sampled-data-design.md §9). --record PATH records every topic of the run to one MCAP file (PATH, or a file named after the run
# inside PATH when PATH is a directory or ends with /) with the hippo_bag recorder node.
# Nodes are started with `ros2 run PKG EXE --ros-args -p name:=value ...` where ros2cli exists and
# with the same look-up by hand where it does not (first AMENT_PREFIX_PATH prefix that has the
# package, then PREFIX/lib/PKG/EXE). Each run gets an isolated ROS_DOMAIN_ID (--domain, else the
# environment's), localhost-only discovery and its own log directory. Ctrl-C or SIGTERM stops every
# node cleanly; no process is left behind. At the end one line of JSON goes to stdout (sim_time_s,
# wall_time_s, real_time_factor, ticks, rejected_commands, exit codes, ...); the exit status is
# non-zero if a node failed.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
usage() { sed -n '2,20p' "$0" | sed 's/^# \{0,1\}//'; }
LAW=passive DIST=off DURATION=100 RATE=100 MODE=lockstep RTF=1 AX=4 AY=8 DOMAIN="" NS="" QUIET=0 RECORD="" DESIGN=true GOVERNOR=true DELAY=0 PREDICT=0
source "$ROOT/scripts/_common.sh"
while [ $# -gt 0 ]; do
  case "$1" in
    --law) need "$@"; LAW="$2"; shift 2 ;;
    --disturbance) need "$@"; DIST="$2"; shift 2 ;;
    --duration) need "$@"; DURATION="$2"; shift 2 ;;
    --rate) need "$@"; RATE="$2"; shift 2 ;;
    --mode) need "$@"; MODE="$2"; shift 2 ;;
    --rtf) need "$@"; RTF="$2"; shift 2 ;;
    --ax) need "$@"; AX="$2"; shift 2 ;;
    --ay) need "$@"; AY="$2"; shift 2 ;;
    --domain) need "$@"; DOMAIN="$2"; shift 2 ;;
    --namespace) need "$@"; NS="$2"; shift 2 ;;
    --record) need "$@"; RECORD="$2"; shift 2 ;;
    --published) DESIGN=false; shift ;;
    --no-governor) GOVERNOR=false; shift ;;
    --delay) need "$@"; DELAY="$2"; shift 2 ;;
    --predict) PREDICT=1; shift ;;
    --quiet) QUIET=1; shift ;;
    -h|--help) usage; exit 0 ;;
    *) die "unknown option '$1' (see --help)" ;;
  esac
done
check_law "$LAW"
case "$DIST" in on|off) ;; *) die "--disturbance must be on or off, got '$DIST'" ;; esac
case "$MODE" in lockstep|realtime) ;; *) die "--mode must be lockstep or realtime, got '$MODE'" ;; esac
num() {  # a positive decimal number, printed as a ROS double literal
  python3 -c 'import math,sys; v=float(sys.argv[1]); assert math.isfinite(v) and (v>0 or sys.argv[2]=="any"); print(repr(v))' "$1" "$2" 2>/dev/null \
    || { [ "$2" = any ] && die "$3 must be a finite number, got '$1'" || die "$3 must be a positive number, got '$1'"; }
}
DURATION=$(num "$DURATION" pos --duration); RATE=$(num "$RATE" pos --rate); RTF=$(num "$RTF" pos --rtf)
AX=$(num "$AX" any --ax); AY=$(num "$AY" any --ay)
PERIOD=$(python3 -c "print(repr(round(1e9/float('$RATE'))/1e9))")
DISTB=false; [ "$DIST" = on ] && DISTB=true
[[ "$DELAY" =~ ^[0-9]+$ ]] && [ "$DELAY" -le 100 ] || die "--delay must be a whole number of periods in 0..100, got '$DELAY'"
PRED_TICKS=0; [ "$PREDICT" = 1 ] && PRED_TICKS=$DELAY
LOOKAHEAD=$(( DELAY > 1 ? DELAY : 1 ))

[ "${HIPPO_SKIP_SETUP:-0}" = 1 ] || "$ROOT/scripts/setup.sh" >&2
source "$ROOT/scripts/env.sh"
[ -n "$DOMAIN" ] && export ROS_DOMAIN_ID="$DOMAIN"
RUN_DIR="$(mktemp -d "${TMPDIR:-/tmp}/hippo-run.XXXXXX")"
export ROS_LOG_DIR="$RUN_DIR/ros_log"
say() { [ "$QUIET" = 1 ] || printf '[launch] %s\n' "$*" >&2; }
say "ROS_DOMAIN_ID=$ROS_DOMAIN_ID  logs: $RUN_DIR  (switch the law: scripts/param.sh set ${NS:-}/controller control_law LAW)"

resolve() {  # what `ros2 run PKG EXE` would execute
  local pkg=$1 exe=$2 prefix
  local IFS=:
  for prefix in $AMENT_PREFIX_PATH; do
    if [ -e "$prefix/share/ament_index/resource_index/packages/$pkg" ]; then
      [ -x "$prefix/lib/$pkg/$exe" ] && { echo "$prefix/lib/$pkg/$exe"; return 0; }
      echo "launch.sh: package '$pkg' has no executable '$exe' in $prefix/lib/$pkg" >&2; return 1
    fi
  done
  echo "launch.sh: package '$pkg' not found in AMENT_PREFIX_PATH" >&2; return 1
}
NSARGS=(); [ -n "$NS" ] && NSARGS=(-r "__ns:=$NS")
BAG=""
if [ -n "$RECORD" ]; then
  if [ -d "$RECORD" ] || [[ "$RECORD" == */ ]]; then
    mkdir -p "$RECORD"; BAG="$(cd "$RECORD" && pwd)/${LAW}_dist-${DIST}_${RATE%.0}Hz_$(date +%Y%m%d-%H%M%S).mcap"
  else
    mkdir -p "$(dirname "$RECORD")"; BAG="$(cd "$(dirname "$RECORD")" && pwd)/$(basename "$RECORD")"
  fi
fi
PEERS=(controller reference); [ -n "$BAG" ] && PEERS+=(recorder)
declare -A PID=()
start() {  # [NICE_LEVEL=N] start NAME PKG EXE ROS-ARGS...; a subshell with exec so SIGINT reaches the node
  local name=$1 pkg=$2 exe=$3; shift 3
  local -a pre=()
  [ -n "${NICE_LEVEL:-}" ] && pre=(nice -n "$NICE_LEVEL")
  local out="$RUN_DIR/$name.log"
  if command -v ros2 >/dev/null 2>&1; then
    if [ "$QUIET" = 1 ]; then ( exec "${pre[@]}" ros2 run "$pkg" "$exe" --ros-args "${NSARGS[@]}" "$@" ) >"$out" 2>&1 &
    else ( exec "${pre[@]}" ros2 run "$pkg" "$exe" --ros-args "${NSARGS[@]}" "$@" ) > >(tee "$out" >&2) 2>&1 & fi
  else
    local path; path=$(resolve "$pkg" "$exe") || exit 1
    if [ "$QUIET" = 1 ]; then ( exec "${pre[@]}" "$path" --ros-args "${NSARGS[@]}" "$@" ) >"$out" 2>&1 &
    else ( exec "${pre[@]}" "$path" --ros-args "${NSARGS[@]}" "$@" ) > >(tee "$out" >&2) 2>&1 & fi
  fi
  PID[$name]=$!
}

stop_all() {  # SIGINT every node still running, SIGKILL after 5 s
  local n
  for n in "${!PID[@]}"; do kill -INT "${PID[$n]}" 2>/dev/null || true; done
  local deadline=$((SECONDS + 5))
  for n in "${!PID[@]}"; do
    while kill -0 "${PID[$n]}" 2>/dev/null && [ $SECONDS -lt $deadline ]; do sleep 0.05; done
    if kill -0 "${PID[$n]}" 2>/dev/null; then
      echo "launch.sh: $n did not stop on SIGINT, killing it" >&2; kill -KILL "${PID[$n]}" 2>/dev/null || true
    fi
  done
}
declare -A CODE=()
collect() {  # exit codes of every node (a failing `wait` must not end the script under set -e)
  local n
  for n in "${!PID[@]}"; do
    if [ -z "${CODE[$n]:-}" ]; then wait "${PID[$n]}" 2>/dev/null && CODE[$n]=0 || CODE[$n]=$?; fi
  done
}
INTERRUPTED=0
on_signal() { INTERRUPTED=1; say "stopping (signal)"; stop_all; collect; report; exit 130; }
report() {
  python3 - "$RUN_DIR/summary.json" "$LAW" "$DIST" "$MODE" "$RATE" "$INTERRUPTED" "$RUN_DIR" \
      "${PID[simulator]:-} ${PID[controller]:-} ${PID[reference]:-} ${PID[recorder]:-}" \
      "$BAG" "simulator=${CODE[simulator]:-}" "controller=${CODE[controller]:-}" "reference=${CODE[reference]:-}" \
      ${BAG:+"recorder=${CODE[recorder]:-}"} <<'PY'
import json, sys
path, law, dist, mode, rate, interrupted, run_dir, pids, bag, *codes = sys.argv[1:]
try:
    s = json.load(open(path))
except (OSError, ValueError):
    s = {"sim_time_s": None, "wall_time_s": None, "real_time_factor": None, "ticks": None, "rejected_commands": None}
s.update({"law": law, "disturbance": dist, "mode": mode, "rate_hz": float(rate), "interrupted": interrupted == "1",
          "run_dir": run_dir, "pids": [int(p) for p in pids.split()], "bag": bag or None,
          "exit_codes": {c.split("=")[0]: (int(c.split("=")[1]) if c.split("=")[1] else None) for c in codes}})
print(json.dumps(s), flush=True)
PY
}
trap on_signal INT TERM

WAIT_REC=false
if [ -n "$BAG" ]; then
  WAIT_REC=true
  INFO=$(python3 -c 'import json,sys; k=sys.argv[1::2]; v=sys.argv[2::2]; print(json.dumps(dict(zip(k,v))).replace("'"'"'", ""))' \
    law "$LAW" disturbance "$DIST" mode "$MODE" rate_hz "$RATE" duration_s "$DURATION" ax "$AX" ay "$AY" \
    design "$([ $DESIGN = true ] && echo sampled-data || echo published)" saturation_governor "$GOVERNOR" delay_ticks "$DELAY" predict_ticks "$PRED_TICKS" \
    real_time_factor "$RTF" domain "$ROS_DOMAIN_ID" namespace "${NS:-/}")
  # run_info is parsed as YAML by rcl: single-quote it so the JSON stays one string
  # the recorder is off the lockstep's critical path: let the OS prefer the other nodes (only the recorder)
  NICE_LEVEL=${HIPPO_RECORDER_NICE:-19} start recorder hippo_bag recorder -p path:="$BAG" -p "run_info:='$INFO'"
fi
start simulator hippo_sim simulator -p mode:=$MODE -p control_period:=$PERIOD -p duration:=$DURATION \
  -p disturbance:=$DISTB -p real_time_factor:=$RTF -p summary_file:="$RUN_DIR/summary.json" \
  -p wait_for_recorder:=$WAIT_REC -p command_delay_ticks:=$DELAY
start controller hippo_controller controller -p control_law:=$LAW -p use_sim_time:=${SIMTIME:-true} \
  -p control_period:=$PERIOD -p sampled_design:=$DESIGN -p saturation_governor:=$GOVERNOR -p predict_ticks:=$PRED_TICKS
start reference hippo_controller reference -p ax:=$AX -p ay:=$AY -p use_sim_time:=${SIMTIME:-true} \
  -p lookahead_ticks:=$LOOKAHEAD -p tick_period:=$PERIOD
say "started simulator (${PID[simulator]}), controller (${PID[controller]}), reference (${PID[reference]})${BAG:+, recorder (${PID[recorder]}) -> $BAG}: $LAW, disturbance $DIST, $MODE, ${RATE} Hz, ${DURATION} s"

# wait for the simulator to finish; a peer that dies first is a failure
PEER_DIED=0
while :; do
  if ! kill -0 "${PID[simulator]}" 2>/dev/null; then break; fi
  for n in "${PEERS[@]}"; do
    if [ -z "${CODE[$n]:-}" ] && ! kill -0 "${PID[$n]}" 2>/dev/null; then
      wait "${PID[$n]}" 2>/dev/null && CODE[$n]=0 || CODE[$n]=$?
      echo "launch.sh: $n exited early (code ${CODE[$n]}); stopping the run" >&2
      PEER_DIED=1
      [ "${CODE[$n]}" = 0 ] && CODE[$n]=1
      break 2
    fi
  done
  sleep 0.05 & wait $! 2>/dev/null || true
done
# let the last tick's answers (controller state, recorder) get through before stopping the peers
[ "$PEER_DIED" = 0 ] && sleep 0.3
stop_all
collect
report
rc=0
for n in simulator "${PEERS[@]}"; do
  if [ "${CODE[$n]:-1}" != 0 ]; then
    rc=1; echo "launch.sh: $n failed (exit ${CODE[$n]:-?}); its output: $RUN_DIR/$n.log" >&2
  fi
done
exit $rc
