#!/usr/bin/env bash
# The main job: the paper's comparison through the ROS 2 suite, recorded and analysed.
#
#   scripts/run_experiment.sh [--law L ...] [--disturbance off|on|both] [--duration S] [--rate HZ]
#                             [--ax M --ay M] [--out DIR] [--published | --no-governor]
#                             [--odom-noise P] [--motor-lag S] [--plant-vehicle FILE] [--mismatch F] [--seed N]
#                             [--design sampled|robust] [--estimator-noise P] [--model-motor-lag S]
#                             [--sensing ideal|mocap|vision|apriltag|FILE] [--vision-rate HZ] [--vision-delay S]
#                             [--vision-sigma M,DEG] [--vision-outage S_EVERY,S_LONG] [--estimator-process P]
#                             [--vehicle FILE] [--trajectory NAME[:FILE] [--trajectory-param K=V ...]]
#                             [--current SPEED,HEADING[,ELEVATION] [--current-walk MU,SIGMA]]
#                             [--thrusters P [--thruster-curve A,B,C] [--thruster-nmax N] [--thruster-reverse R]
#                             [--thruster-lag S] [--thruster-delay S]] [--allocation P] [--command-input TOPIC]
#
# With no arguments: PD, Passive and C-Passive, each without and with disturbance, 100 s of sim time
# at 100 Hz in lockstep, six bag directories in runs/<timestamp>/, the metrics table on stdout, and
# runs/<timestamp>/report.md (+ figures), metrics.csv and metrics.json. --law may be repeated or
# comma-separated (launch.sh's laws: pd, passive, concave_passive, concave_pd, hippocampus,
# hippocampus_tuned). Passive and C-Passive run the
# sampled-data design (--published: as published; --no-governor: without C-Passive's saturation
# governor; --design robust: the robust design of docs §10). The reality options go to every run's
# simulator, the design options to its controller; --sensing starts the estimator too, and the bags
# hold imu, pressure, vision_pose and the estimate as odometry, the analysis the truth (docs/sensing.md;
# see scripts/launch.sh --help); the mission, the water and the thrusters options go to every run as
# launch.sh takes them, and the analysis takes each bag's own trajectory. Exit status non-zero if a run failed.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
usage() { sed -n '2,25p' "$0" | sed 's/^# \{0,1\}//'; }
LAWS=() DIST=both DURATION=100 RATE=100 AX=4 AY=8 OUT="" EXTRA=()
source "$ROOT/scripts/_common.sh"
while [ $# -gt 0 ]; do
  case "$1" in
    --law) need "$@"; IFS=, read -r -a more <<< "$2"; LAWS+=("${more[@]}"); shift 2 ;;
    --disturbance) need "$@"; DIST="$2"; shift 2 ;;
    --duration) need "$@"; DURATION="$2"; shift 2 ;;
    --rate) need "$@"; RATE="$2"; shift 2 ;;
    --ax) need "$@"; AX="$2"; shift 2 ;;
    --ay) need "$@"; AY="$2"; shift 2 ;;
    --out) need "$@"; OUT="$2"; shift 2 ;;
    --published) EXTRA+=(--published); shift ;;
    --no-governor) EXTRA+=(--no-governor); shift ;;
    --odom-noise|--motor-lag|--plant-vehicle|--mismatch|--seed|--design|--estimator-noise|--model-motor-lag|\
    --sensing|--vision-rate|--vision-delay|--vision-sigma|--vision-outage|--estimator-process|\
    --vehicle|--trajectory|--trajectory-param|--current|--current-walk|--thrusters|--allocation|--command-input|\
    --thruster-curve|--thruster-nmax|--thruster-reverse|--thruster-lag|--thruster-delay)
      need "$@"; EXTRA+=("$1" "$2"); shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) die "unknown option '$1' (see --help)" ;;
  esac
done
[ ${#LAWS[@]} -gt 0 ] || LAWS=(pd passive concave_passive)
case "$DIST" in off) DISTS=(off) ;; on) DISTS=(on) ;; both) DISTS=(off on) ;; *) die "--disturbance must be off, on or both, got '$DIST'" ;; esac

"$ROOT/scripts/setup.sh" >&2
export HIPPO_SKIP_SETUP=1
# every law before the first run: the launcher knows them (hippo_core.laws.LAW_IDS, the only list)
bad=$(source "$ROOT/scripts/env.sh" && python -m hippo_bringup.launch --check-law "${LAWS[@]}" 2>&1) || die "${bad#launch.sh: }"
OUT="${OUT:-$ROOT/runs/$(date +%Y%m%d-%H%M%S)}"
mkdir -p "$OUT"
OUT="$(cd "$OUT" && pwd)"
total=$(( ${#LAWS[@]} * ${#DISTS[@]} )); i=0; failed=0; bags=()
echo "[experiment] $total run(s) of ${DURATION} s at ${RATE} Hz into $OUT" >&2
for d in "${DISTS[@]}"; do
  for l in "${LAWS[@]}"; do
    i=$((i + 1))
    bag="$OUT/${l}_dist-${d}"            # a bag directory: metadata.yaml + ${l}_dist-${d}_0.mcap
    printf '[experiment] %d/%d %s, disturbance %s ... ' "$i" "$total" "$l" "$d" >&2
    t0=$SECONDS
    if res=$("$ROOT/scripts/launch.sh" --quiet --law "$l" --disturbance "$d" --duration "$DURATION" --rate "$RATE" \
               --ax "$AX" --ay "$AY" --record "$bag" "${EXTRA[@]}"); then
      python3 -c 'import json,sys; d=json.loads(sys.argv[1].splitlines()[-1]); print("%g s sim in %.1f s (%sx real time), %d ticks, %d rejected" % (d["sim_time_s"], d["wall_time_s"], d["real_time_factor"], d["ticks"], d["rejected_commands"]))' "$res" >&2
      echo "$res" | tail -n 1 >> "$OUT/runs.jsonl"
      bags+=("$bag")
    else
      failed=$((failed + 1)); echo "FAILED after $((SECONDS - t0)) s" >&2
      echo "$res" | tail -n 1 >> "$OUT/runs.jsonl"
      [ -d "$bag" ] && bags+=("$bag")
    fi
  done
done
[ ${#bags[@]} -gt 0 ] || { echo "run_experiment.sh: no run produced a bag" >&2; exit 1; }
source "$ROOT/scripts/env.sh"
python -m hippo_bag.analyze_cli "${bags[@]}" --csv "$OUT/metrics.csv" --report "$OUT" --json > "$OUT/metrics.json" 2> "$OUT/analysis.log" || failed=$((failed + 1))
grep -v '^analyze.sh: wrote' "$OUT/analysis.log" || true
echo "[experiment] bag directories (rosbag2 layout): ${bags[*]}" >&2
echo "[experiment] report: $OUT/report.md   metrics: $OUT/metrics.csv, $OUT/metrics.json" >&2
[ "$failed" = 0 ] || { echo "run_experiment.sh: $failed run(s) or analyses failed" >&2; exit 1; }
