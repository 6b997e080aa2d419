#!/usr/bin/env bash
# The endurance run (docs/timing.md "Endurance"): teleassist-hil (the 1-DOF scenario plant,
# looping), teleassist-rt and teleassist-classifier on shm for S seconds, cyclictest beside them,
# with a classifier SIGKILL + restart, a drive fault, a JR3 silence and a bus-off injected in turn
# and recovered; checks RSS, drops, event gaps, allocations, overruns against cyclictest and
# every fault's stop and recovery; writes report.md and report.json; exits 1 on a failed check.
#
#   scripts/soak.sh [--seconds S] [--out DIR] [--build DIR]
#
#   --seconds S  length of teleassist-rt's run (default 3600, at least 60)
#   --out DIR    where the report and the logs go (default build/soak)
#   --build DIR  the build tree of the default preset (default build/default); the programs it
#                needs are built there first (cmake --preset default) if they are missing
#   --self-test  only check that the checks flag bad data (a leaking RSS, late cycles, a fault
#                that did not stop or did not recover)
set -euo pipefail
cd "$(dirname "$0")/.."
secs=3600
out=build/soak
build=build/default
usage() { sed -n '2,16p' "$0" | sed 's/^# \{0,1\}//'; }
# shellcheck source=scripts/lib/run_options.sh
source scripts/lib/run_options.sh
while (($#)); do
  case $1 in
    --self-test) exec /usr/bin/python3 scripts/soak.py --self-test ;;
    *) run_option soak 60 "$@"; shift "$run_shift" ;;
  esac
done
require_cyclictest soak

# shellcheck source=scripts/lib/build_programs.sh
source scripts/lib/build_programs.sh
build_programs "$build" hil_mocks/teleassist-hil rt_core/teleassist-rt classifier_service/teleassist-classifier
exec /usr/bin/python3 scripts/soak.py --seconds "$secs" --out "$out" --build "$build"
