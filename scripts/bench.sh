#!/usr/bin/env bash
# Benchmarks (not timed tests): scripts/bench.sh [headless|ros|ticks|any_source|crash|nees|process|campaign|live|
#   missions|any_source_path|climb_envelope|apriltag|
#   waypoint_losses|guidance_cap|sensed_thrusters|water_model|governor|discovery|all] [ARGS...]
#   headless    bench/headless_compare.py   the paper-mode comparison's wall time
#   ros         bench/ros_rtf.py            real-time factors: three processes (plain, recorded), one process
#   ticks       bench/tick_profile.py       where one lockstep tick's time goes (cProfile, one process)
#   any_source  bench/any_source.py         the any_source controller against a wall-paced source: error, latency
#   crash       bench/crash_loss.py         what a SIGKILL of the recorder costs a bag, in wall time
#   nees        bench/estimator_nees.py     the estimator's consistency (ANEES over 50 seeded vision runs)
#   process     bench/estimator_process_sweep.py  its consistency and tracking against the process noise
#   campaign    bench/campaign_bench.py     Dask against the local pool, 2 workers over 1 (ARGS go to it)
#   live        bench/live_cost.py          the live node's cost on the lockstep: plain, --live, --live watched
#   missions    bench/missions.py           the three laws on each mission family, still water and a current
#   any_source_path  bench/any_source_path.py  the any-source controller on a Path received at run time
#   climb_envelope   bench/climb_envelope.py   the feasibility report's vertical limit in closed loop
#   apriltag    bench/apriltag_tank.py      the apriltag profile's tag field on its tank-sized reference
#   waypoint_losses  bench/waypoint_losses.py  a missions campaign's lost waypoint cells taken apart (ARGS: its DIR)
#   guidance_cap     bench/guidance_cap.py     C-Passive's nominal floor against its guidance cap, beside HC-tuned
#   sensed_thrusters bench/sensed_thrusters.py vision on the stack's thrusters: tracking and the estimate
#   water_model      bench/water_model.py      the controller's model in the estimated water against still water
#   governor         bench/governor_screen.py  C-Passive's saturation governor screened on everything at once with vision
#   discovery        bench/discovery.py        a new node's endpoint matching: the project's Fast DDS profile against the defaults
# (default: all but campaign's long options)
set -euo pipefail
case "${1:-}" in -h|--help) sed -n '2,24p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;; esac
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/scripts/setup.sh" >&2
source "$ROOT/scripts/env.sh"
what="${1:-all}"
case "$what" in
  headless) python "$ROOT/bench/headless_compare.py" ;;
  ros) shift; python "$ROOT/bench/ros_rtf.py" "$@" ;;
  ticks) python "$ROOT/bench/tick_profile.py" ;;
  any_source) python "$ROOT/bench/any_source.py" ;;
  crash) python "$ROOT/bench/crash_loss.py" ;;
  nees) python "$ROOT/bench/estimator_nees.py" ;;
  process) shift; python "$ROOT/bench/estimator_process_sweep.py" "$@" ;;
  campaign) shift; python "$ROOT/bench/campaign_bench.py" "$@" ;;
  live) shift; python "$ROOT/bench/live_cost.py" "$@" ;;
  missions) python "$ROOT/bench/missions.py" ;;
  any_source_path) python "$ROOT/bench/any_source_path.py" ;;
  climb_envelope) python "$ROOT/bench/climb_envelope.py" ;;
  apriltag) shift; python "$ROOT/bench/apriltag_tank.py" "$@" ;;
  waypoint_losses) shift; python "$ROOT/bench/waypoint_losses.py" "$@" ;;
  guidance_cap) shift; python "$ROOT/bench/guidance_cap.py" "$@" ;;
  sensed_thrusters) shift; python "$ROOT/bench/sensed_thrusters.py" "$@" ;;
  water_model) shift; python "$ROOT/bench/water_model.py" "$@" ;;
  governor) shift; python "$ROOT/bench/governor_screen.py" "$@" ;;
  discovery) shift; python "$ROOT/bench/discovery.py" "$@" ;;
  all) for b in headless_compare ros_rtf tick_profile any_source crash_loss estimator_nees campaign_bench; do python "$ROOT/bench/$b.py"; done ;;
  *) echo "bench.sh: unknown benchmark '$what' (known: headless, ros, ticks, any_source, crash, nees, process, campaign, live, missions, any_source_path, climb_envelope, apriltag, waypoint_losses, guidance_cap, sensed_thrusters, water_model, governor, discovery, all)" >&2; exit 2 ;;
esac
