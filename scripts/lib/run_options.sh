# shellcheck shell=bash
# Sourced by scripts/soak.sh and scripts/timing_report.sh (their common options) and by
# scripts/bench_system.sh (require_cyclictest).
#
#   run_option NAME MIN_SECONDS "$@"   handles the option at $1 — --seconds S (a whole number
#                                      ≥ MIN_SECONDS), --out DIR, --build DIR, -h/--help (calls the
#                                      caller's `usage`) — setting secs, out or build and
#                                      run_shift (the arguments it took); anything else exits 2
#                                      naming NAME and the argument
#   require_cyclictest NAME            exits 2 naming NAME when cyclictest is not installed
run_option() {
  local name=$1 min=$2
  shift 2
  case $1 in
    --seconds)
      [[ ${2:-} =~ ^[0-9]+$ && $2 -ge $min ]] ||
        { echo "$name: --seconds: expected a whole number ≥ $min, got '${2:-}'" >&2; exit 2; }
      secs=$2 ;;
    --out)
      [[ -n ${2:-} ]] || { echo "$name: --out: expected a directory" >&2; exit 2; }
      out=$2 ;;
    --build)
      [[ -n ${2:-} ]] || { echo "$name: --build: expected a build directory" >&2; exit 2; }
      build=$2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "$name: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
  # shellcheck disable=SC2034  # read by the caller
  run_shift=2
}

require_cyclictest() {
  command -v cyclictest >/dev/null ||
    { echo "$1: cyclictest missing (scripts/setup.sh installs rt-tests)" >&2; exit 2; }
}
