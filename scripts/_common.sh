# Helpers shared by the shell entry points (sourced, not run).
die() { echo "$(basename "$0"): $*" >&2; exit 2; }
need() { [ $# -ge 2 ] || die "option $1 needs a value"; }
check_law() {
  case "$1" in pd|passive|concave_passive|concave_pd) ;;
    *) die "unknown control law '$1'; valid: pd, passive, concave_passive, concave_pd" ;; esac
}
