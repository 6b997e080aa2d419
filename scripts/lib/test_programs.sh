# shellcheck shell=bash
# Sourced by scripts/kernel_test.sh and scripts/netns_test.sh: the built programs' paths.
#
#   load_test_programs SCRIPT FILE "TARGET..." VAR...
#
# FILE is the file CMake writes with the programs' paths (build/default/test/programs.env, the
# scripts' --programs). Empty: the `default` preset is configured, the TARGETs are built and its
# programs.env is read. Each VAR (TELEASSIST_RT, ...) must then name an executable; otherwise
# SCRIPT exits 1 naming the file and the program.
load_test_programs() {
  local script=$1 file=$2 targets=$3
  shift 3
  if [[ -z $file ]]; then
    file=build/default/test/programs.env
    cmake --preset default >/dev/null
    # shellcheck disable=SC2086 # the targets are one word each
    cmake --build --preset default -j "$(nproc)" --target $targets
  fi
  if [[ ! -r $file ]]; then
    echo "$script: --programs: cannot read '$file' (configure the default preset)" >&2
    exit 1
  fi
  # shellcheck source=/dev/null
  source "$file"
  local var
  for var in "$@"; do
    if [[ ! -x ${!var:-} ]]; then
      echo "$script: program '${!var:-$var}' (from $file) is not built" >&2
      exit 1
    fi
  done
}
