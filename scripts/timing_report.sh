#!/usr/bin/env bash
# The timing report (docs/timing.md): every latency and speed figure of teleassist next to its
# reference, measured in one go on this machine, written as report.md, report.json and PNG plots.
#
#   scripts/timing_report.sh [--seconds S] [--out DIR] [--build DIR]
#
#   --seconds S  length of the cyclictest run and of the three-process run (default 10)
#   --out DIR    where the report goes (default build/timing_report)
#   --build DIR  the build tree of the default preset (default build/default); the programs it
#                needs are built there first (cmake --preset default) if they are missing
#
# Runs, one after the other: cyclictest (SCHED_FIFO 80, 1 kHz); teleassist-hil + teleassist-rt +
# teleassist-classifier on shm for S s (teleassist-rt's wake-up and compute time, event → label
# with the classifier's own time); bench_ipc (the shm ring vs a minimal SPSC ring vs iceoryx,
# the classifier's wake-up modes, the plain Cyclone DDS round trip). SCHED_FIFO and mlockall need
# root (or CAP_SYS_NICE and an rtprio limit); without them the figures are those of an ordinary
# process and the report says so.
set -euo pipefail
cd "$(dirname "$0")/.."
secs=10
out=build/timing_report
build=build/default
usage() { sed -n '2,17p' "$0" | sed 's/^# \{0,1\}//'; }
# shellcheck source=scripts/lib/run_options.sh
source scripts/lib/run_options.sh
while (($#)); do
  run_option timing_report 2 "$@"
  shift "$run_shift"
done
require_cyclictest timing_report
/usr/bin/python3 -c 'import matplotlib' 2>/dev/null || { echo "timing_report: python3-matplotlib missing (scripts/setup.sh installs it)" >&2; exit 2; }

# shellcheck source=scripts/lib/build_programs.sh
source scripts/lib/build_programs.sh
build_programs "$build" hil_mocks/teleassist-hil rt_core/teleassist-rt classifier_service/teleassist-classifier \
  test/bench/bench_ipc

mkdir -p "$out/samples"
rm -f "$out"/samples/*.txt "$out"/*.png
# shellcheck source=scripts/lib/system_run.sh
source scripts/lib/system_run.sh
write_system_config "ta-timing-$$" 232 "$out"

privileged=true
cyclic=(cyclictest -q -t 1 -i 1000 -D "${secs}s" -h 20000)
if [[ $(id -u) -eq 0 ]]; then cyclic+=(-m -p 80); else privileged=false; fi
echo "== cyclictest ${secs} s" >&2
"${cyclic[@]}" >"$out/cyclictest.txt"

echo "== teleassist-hil + teleassist-rt + teleassist-classifier ${secs} s" >&2
rt_policy=()
$privileged || rt_policy=(--rt-policy warn)
run_system "$build" "$out" "$secs" "${rt_policy[@]}" || {
  echo "timing_report: teleassist-rt failed (see $out/rt.log)" >&2
  exit 1
}

echo "== bench_ipc (rings, wake-up modes, DDS round trip)" >&2
records=$((secs * 500))
"$build/test/bench/bench_ipc" --records "$records" --throughput-records 500000 \
  --dds-rounds $((secs * 200)) --gap-us 1000 --samples "$out/samples" >"$out/bench_ipc.txt" 2>"$out/bench_ipc.log"

/usr/bin/python3 scripts/timing_report.py --dir "$out" --seconds "$secs" \
  --privileged "$privileged"
