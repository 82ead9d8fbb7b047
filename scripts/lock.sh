#!/usr/bin/env bash
# Re-resolve requirements/requirements.in into the pinned requirements/pypi.lock (needs network to PyPI).
# pip freeze cannot be used: the ROS wheels carry egg-info dists (action_msgs, ...) that are not on PyPI.
set -euo pipefail
case "${1:-}" in -h|--help) sed -n '2,3p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;; esac
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
"${HIPPO_PYTHON:-python3}" -m venv "$tmp/venv"
"$tmp/venv/bin/python" -m pip install -q --upgrade pip 2>&1 | grep -v "^WARNING: Location" || true
"$tmp/venv/bin/python" -m pip install -q --dry-run --ignore-installed --report "$tmp/report.json" \
  -r "$ROOT/requirements/requirements.in" 2>&1 | grep -v "^WARNING: Location" || true
"$tmp/venv/bin/python" - "$tmp/report.json" "$ROOT/requirements/pypi.lock" <<'PY'
import json, sys
report, out = sys.argv[1], sys.argv[2]
pins = sorted(f"{i['metadata']['name']}=={i['metadata']['version']}" for i in json.load(open(report))["install"])
with open(out, "w") as fh:
    fh.write("# Resolved, pinned set for requirements/requirements.in (PyPI, Python 3.11, x86_64).\n"
             "# Regenerate with scripts/lock.sh; scripts/setup.sh installs exactly this with --no-deps.\n")
    fh.write("\n".join(pins) + "\n")
print(f"wrote {len(pins)} pins to {out}")
PY
