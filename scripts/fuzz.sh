#!/usr/bin/env bash
# Runs every libFuzzer target of test/fuzz (docs/fuzzing.md) for a fixed number of executions
# over its seed corpus, and writes one line of figures per target.
#
#   scripts/fuzz.sh [--runs N] [--max-seconds S] [--out DIR] [--build DIR] [--only TARGET]...
#
#   --runs N     executions per target (default 1000000)
#   --out DIR    where the figures, the logs, the grown corpora and any crash go (default
#                build/fuzz_runs)
#   --build DIR  the Clang build tree with -DTELEASSIST_FUZZ=ON (default build/fuzz; configured
#                with clang/clang++ and built here if missing)
#   --max-seconds S  stop each target after S s even before N executions (libFuzzer's
#                -max_total_time; the figures then show how many ran)
#   --only T     only the target T (config, model_file, sequences, jr3_frame, candump,
#                shm_header, canopen_frame); repeatable
#
# The seed corpus test/fuzz/corpus/T is read, never written: new inputs go to OUT/corpus/T.
# A crash is OUT/crash-T-* (libFuzzer's artifact); add it to test/fuzz/corpus/T once fixed.
# Exit 1 when a target crashed, leaked or timed out, 2 for bad arguments.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=1000000
out=build/fuzz_runs
build=build/fuzz
only=()
max_seconds=0
usage() { sed -n '2,19p' "$0" | sed 's/^# \{0,1\}//'; }
while (($#)); do
  case $1 in
    --runs)
      [[ ${2:-} =~ ^[0-9]+$ && $2 -ge 1 ]] || { echo "fuzz: --runs: expected a whole number ≥ 1, got '${2:-}'" >&2; exit 2; }
      runs=$2; shift 2 ;;
    --out)
      [[ -n ${2:-} ]] || { echo "fuzz: --out: expected a directory" >&2; exit 2; }
      out=$2; shift 2 ;;
    --build)
      [[ -n ${2:-} ]] || { echo "fuzz: --build: expected a build directory" >&2; exit 2; }
      build=$2; shift 2 ;;
    --max-seconds)
      [[ ${2:-} =~ ^[0-9]+$ ]] || { echo "fuzz: --max-seconds: expected a whole number of seconds, got '${2:-}'" >&2; exit 2; }
      max_seconds=$2; shift 2 ;;
    --only)
      [[ -d test/fuzz/corpus/${2:-/} ]] || { echo "fuzz: --only: expected a target of test/fuzz/corpus, got '${2:-}'" >&2; exit 2; }
      only+=("$2"); shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "fuzz: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
targets=()
for d in test/fuzz/corpus/*/; do
  t=$(basename "$d")
  if ((${#only[@]} == 0)) || [[ " ${only[*]} " == *" $t "* ]]; then targets+=("$t"); fi
done

missing=()
for t in "${targets[@]}"; do [[ -x $build/test/fuzz/fuzz_$t ]] || missing+=("fuzz_$t"); done
if ((${#missing[@]})); then
  command -v clang++ >/dev/null || { echo "fuzz: clang++ missing (libFuzzer comes with Clang)" >&2; exit 2; }
  echo "== building ${missing[*]} in $build (Clang, -DTELEASSIST_FUZZ=ON)" >&2
  [[ -f $build/CMakeCache.txt ]] || cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DTELEASSIST_FUZZ=ON \
    -DTELEASSIST_BUILD_BENCHMARKS=OFF >&2
  cmake --build "$build" -j"$(nproc)" --target "${missing[@]}" >&2
fi

mkdir -p "$out"
failed=0
printf '%-14s %10s %8s %8s %8s %8s %s\n' target runs seconds exec/s cov ft result | tee "$out/figures.txt"
for t in "${targets[@]}"; do
  mkdir -p "$out/corpus/$t"
  rc=0
  start=$(date +%s.%N)
  "$build/test/fuzz/fuzz_$t" -runs="$runs" -print_final_stats=1 -max_total_time="$max_seconds" -artifact_prefix="$out/crash-$t-" \
    "$out/corpus/$t" "test/fuzz/corpus/$t" >"$out/$t.log" 2>&1 || rc=$?
  secs=$(echo "$(date +%s.%N) - $start" | bc)
  done_line=$(grep -E '^#[0-9]+\s+DONE' "$out/$t.log" | tail -1 || true)
  last=$(grep -E '^#[0-9]+\s' "$out/$t.log" | tail -1 || true)
  executed=$(grep -E '^stat::number_of_executed_units:' "$out/$t.log" | awk '{print $2}' || true)
  cov=$(echo "${done_line:-$last}" | sed -nE 's/.*cov: ([0-9]+).*/\1/p')
  ft=$(echo "${done_line:-$last}" | sed -nE 's/.*ft: ([0-9]+).*/\1/p')
  execs=$(grep -E '^stat::average_exec_per_sec:' "$out/$t.log" | awk '{print $2}' || true)
  result=ok
  if ((rc != 0)); then result="FAILED (exit $rc, see $out/$t.log)"; failed=1; fi
  printf '%-14s %10s %8.0f %8s %8s %8s %s\n' "$t" "${executed:-?}" "$secs" "${execs:-?}" \
    "${cov:-?}" "${ft:-?}" "$result" | tee -a "$out/figures.txt"
done
exit "$failed"
