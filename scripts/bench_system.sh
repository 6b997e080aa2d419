#!/usr/bin/env bash
# Event-to-label latency of the running system (teleassist-hil + teleassist-rt +
# teleassist-classifier on shm: CAN, the shm event stream and DDS on loopback) next to the two
# references measured in the same run on the same machine: cyclictest's wake-up latency
# (rt-tests, SCHED_FIFO 80, 1 kHz) and a plain Cyclone DDS ping-pong round trip (bench_ipc).
# Prints one table with the ratios (docs/ipc.md "Event-to-label latency").
#
#   scripts/bench_system.sh [SECONDS]     (default 20; needs root for SCHED_FIFO and mlockall)
#
# Uses the built programs of build/default (BUILD=dir to change) and writes its files to
# build/bench_system (OUT=dir). The system runs the 1-DOF configuration with the scripted
# operator push (like test/hil_mocks/system_process_test.cpp), so it needs no trained models
# beyond the shipped ones.
set -euo pipefail
cd "$(dirname "$0")/.."
secs=${1:-20}
build=${BUILD:-build/default}
out=${OUT:-build/bench_system}
mkdir -p "$out"
for p in hil_mocks/teleassist-hil rt_core/teleassist-rt classifier_service/teleassist-classifier \
  test/bench/bench_ipc; do
  [[ -x $build/$p ]] || { echo "bench_system: $build/$p not built (cmake --build --preset default)" >&2; exit 2; }
done
# shellcheck source=scripts/lib/run_options.sh
source scripts/lib/run_options.sh
require_cyclictest bench_system

# shellcheck source=scripts/lib/system_run.sh
source scripts/lib/system_run.sh
write_system_config "ta-bench-$$" 231 "$out"

echo "== cyclictest ${secs} s (SCHED_FIFO 80, 1 kHz)" >&2
cyclictest -q -m -t 1 -p 80 -i 1000 -D "${secs}s" -h 20000 >"$out/cyclictest.txt"
echo "== plain DDS ping-pong (bench_ipc)" >&2
"$build/test/bench/bench_ipc" --records 20000 --throughput-records 200000 --dds-rounds 5000 \
  >"$out/bench_ipc.txt"
echo "== the three processes ${secs} s" >&2
run_system "$build" "$out" "$secs"

/usr/bin/python3 - "$out" <<'PY'
import json, re, sys
out = sys.argv[1]
# cyclictest -h: "000042 000017" per µs bin, "# Max Latencies: 00123"
bins = []
for line in open(f"{out}/cyclictest.txt"):
    m = re.match(r"^(\d+)\s+(\d+)\s*$", line)
    if m:
        bins.append((int(m.group(1)), int(m.group(2))))
    m = re.match(r"# Max Latencies:\s+(\d+)", line)
    if m:
        ct_max = float(m.group(1))
total = sum(c for _, c in bins)
def pct(q):
    seen = 0
    for us, c in bins:
        seen += c
        if seen >= q * total:
            return float(us)
    return float(bins[-1][0])
ct = {"p50": pct(0.5), "p99": pct(0.99), "max": ct_max}
dds = None
for line in open(f"{out}/bench_ipc.txt"):
    if line.startswith("Cyclone DDS ping-pong RTT"):
        v = line.split()[4:7]
        dds = {"p50": float(v[0]), "p99": float(v[1]), "max": float(v[2])}
rt = json.load(open(f"{out}/rt.json"))
e2l = rt["event_to_label_us"]
app = rt["event_to_label_applied_us"]
wake = rt["wake_latency_us"]
print(f"{'(µs)':34} {'p50':>9} {'p99':>9} {'max':>9}")
def row(name, d):
    print(f"{name:34} {d['p50']:9.1f} {d['p99']:9.1f} {d['max']:9.1f}")
row("cyclictest wake-up", ct)
row("teleassist-rt wake-up", wake)
row("plain DDS round trip", dds)
row(f"event → label arrival ({e2l['count']})", e2l)
row("event → label applied in the cycle", app)
print(f"ratios: arrival p50 / DDS RTT p50 = {e2l['p50'] / dds['p50']:.2f}, "
      f"arrival p99 / cyclictest p99 = {e2l['p99'] / ct['p99']:.2f}, "
      f"arrival p99 / period (1000 µs) = {e2l['p99'] / 1000:.2f}")
print(f"labels accepted {rt['labels_accepted']}, rejected {rt['labels_rejected']}, "
      f"overruns {rt['overruns']}, safe stop cause {rt['safe_stop_cause']}")
PY
