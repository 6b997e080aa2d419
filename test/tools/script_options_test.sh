#!/usr/bin/env bash
# scripts/soak.sh and scripts/timing_report.sh share their options (scripts/lib/run_options.sh):
# each bad argument exits 2 with a message naming the script, the option and what was expected.
set -uo pipefail
cd "$(dirname "$0")/../.."
failed=0
expect() {  # expect SCRIPT 'MESSAGE' ARGS...
  local script=$1 message=$2 err rc
  shift 2
  err=$(bash "scripts/$script" "$@" 2>&1 >/dev/null)
  rc=$?
  if [[ $rc -ne 2 || $err != *"$message"* ]]; then
    echo "FAIL: $script $*: exit $rc, '$err' (expected 2 and '$message')"
    failed=1
  fi
}
expect soak.sh "soak: --seconds: expected a whole number ≥ 60, got '59'" --seconds 59
expect soak.sh "soak: --seconds: expected a whole number ≥ 60, got 'x'" --seconds x
expect soak.sh "soak: --seconds: expected a whole number ≥ 60, got ''" --seconds
expect soak.sh "soak: --out: expected a directory" --out
expect soak.sh "soak: --build: expected a build directory" --build
expect soak.sh "soak: unknown argument '--bogus' (see --help)" --bogus
expect timing_report.sh "timing_report: --seconds: expected a whole number ≥ 2, got '1'" --seconds 1
expect timing_report.sh "timing_report: --out: expected a directory" --out
expect timing_report.sh "timing_report: --build: expected a build directory" --seconds 3 --build
expect timing_report.sh "timing_report: unknown argument '--self-test' (see --help)" --self-test
for script in soak.sh timing_report.sh; do
  bash "scripts/$script" --help | grep -q -- "--seconds S" || { echo "FAIL: $script --help"; failed=1; }
done
exit $failed
