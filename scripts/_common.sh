# Helpers shared by the shell entry points (sourced, not run).
die() { echo "$(basename "$0"): $*" >&2; exit 2; }
need() { [ $# -ge 2 ] || die "option $1 needs a value"; }
