#!/usr/bin/env bash
# Monte Carlo robustness campaign (issue 10): noise x motor lag x mismatch x disturbance x law, each
# draw a job on the campaign runner shared with sweep.sh (local pool, --workers N, --scheduler
# tcp://HOST:PORT; resumable store in --out DIR, --report-only); --help for the options.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
case " $* " in *" -h "*|*" --help "*) ;; *) "$ROOT/scripts/setup.sh" >&2 ;; esac
source "$ROOT/scripts/env.sh"
exec python -m hippo_experiments.robustness "$@"
