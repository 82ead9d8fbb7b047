#!/usr/bin/env bash
# Headless sweep over references, disturbance, rates and laws on every core (or a Dask cluster:
# --workers N, --scheduler tcp://HOST:PORT; resumable with --store DIR / --out DIR); --help for the options.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
case " $* " in *" -h "*|*" --help "*) ;; *) "$ROOT/scripts/setup.sh" >&2 ;; esac
source "$ROOT/scripts/env.sh"
exec python -m hippo_experiments.sweep "$@"
