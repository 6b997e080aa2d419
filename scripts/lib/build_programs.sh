# shellcheck shell=bash
# Sourced by scripts/timing_report.sh and scripts/soak.sh.
#
#   build_programs BUILD PATH...   builds every program BUILD/PATH that is missing (configuring
#                                  BUILD with the default preset first if needed)
build_programs() {
  local build=$1 p
  shift
  local missing=()
  for p in "$@"; do [[ -x $build/$p ]] || missing+=("$(basename "$p")"); done
  if ((${#missing[@]})); then
    echo "== building ${missing[*]} in $build" >&2
    [[ -f $build/CMakeCache.txt ]] || cmake --preset default -B "$build" >&2
    cmake --build "$build" -j"$(nproc)" --target "${missing[@]}" >&2
  fi
}
