#!/usr/bin/env bash
# The browser side of scripts/view.sh (docs/viewer.md), installed only when asked for:
#
#   scripts/setup_viewer.sh [--force]        (also: scripts/setup.sh --viewer)
#
# 1. Debian's chromium (about 290 MB; its binary, not the /usr/bin/chromium wrapper, is what
#    playwright-core starts), and node/npm if the machine has none,
# 2. npm ci in viewer/: the packages pinned in viewer/package-lock.json (@foxglove/studio-base 1.48.0,
#    react and react-dom 17.0.2, http-server 14.1.1, playwright-core; about 200 MB).
# Idempotent: chromium is installed when missing, npm ci runs when package-lock.json (or node) changed
# since the last run (the stamp viewer/node_modules/.hippo-stamp). Independent of scripts/setup.sh's
# steps, so .ci/run runs it beside them. --force redoes the npm step.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
FORCE=0
for a in "$@"; do
  case "$a" in
    --force) FORCE=1 ;;
    -h|--help) sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "setup_viewer.sh: unknown option '$a' (see --help)" >&2; exit 2 ;;
  esac
done
say() { printf '[setup-viewer] %s\n' "$*" >&2; }

missing=()
# (installed, not merely known to dpkg: a removed package keeps its config files and `dpkg -s` still succeeds)
dpkg-query -W -f='${Status}' chromium 2>/dev/null | grep -q "install ok installed" || missing+=(chromium)
command -v node >/dev/null 2>&1 || missing+=(nodejs)
command -v npm >/dev/null 2>&1 || missing+=(npm)
if [ ${#missing[@]} -gt 0 ]; then
  say "installing apt packages: ${missing[*]} (chromium: about 290 MB, a minute or two)"
  SUDO=""
  if [ "$(id -u)" != 0 ]; then
    command -v sudo >/dev/null 2>&1 && SUDO=sudo || { echo "setup_viewer.sh: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  fi
  # (waits for another apt, such as scripts/setup.sh's, instead of failing on dpkg's lock)
  $SUDO apt-get -o DPkg::Lock::Timeout=600 update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get -o DPkg::Lock::Timeout=600 install -y -qq "${missing[@]}" >/dev/null
fi

VD="$ROOT/viewer"
want="$( (cat "$VD/package-lock.json"; node --version) | sha256sum | cut -c1-16)"
if [ "$FORCE" = 1 ] || [ "$want" != "$(cat "$VD/node_modules/.hippo-stamp" 2>/dev/null || true)" ]; then
  say "npm ci in viewer/ (Foxglove Studio 1.48, React 17, http-server, playwright-core; about half a minute)"
  (cd "$VD" && npm ci --no-audit --no-fund --loglevel=error >/dev/null) || { echo "setup_viewer.sh: npm ci in viewer/ failed" >&2; exit 1; }
  echo "$want" > "$VD/node_modules/.hippo-stamp"
else
  say "viewer packages up to date"
fi
say "done"
