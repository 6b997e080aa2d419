#!/usr/bin/env bash
# The main job (README): on a fresh Debian machine, set up, build, and run one real-time HIL
# trial of the hard-drive exchange (DESIGN §3.1) with all three processes —
#   teleassist-hil         the simulated JR3s and CiA 402 drives on shm: CAN buses, the plant
#                          (two Panda arms, the rack, the drive) and the operator model, which
#                          publishes the operator's input and ground truth over DDS;
#   teleassist-classifier  the HMM classifier on the shm event stream, labels over DDS;
#   teleassist-rt          the 1 kHz controller (admittance, assistance, agreement criterion
#                          and correction, safety supervisor), recording every cycle —
# then prints the classification summary and the paths of the report and the plots.
# About a minute of real time after the build. OUT=dir changes the output directory.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cmake --preset default >/dev/null
cmake --build --preset default -j "$(nproc)" --target teleassist teleassist-rt \
  teleassist-classifier teleassist-hil
bin=build/default
config=config/hard_drive.yaml
models=config/models/hard_drive.yaml
out=${OUT:-build/demo}
rm -rf "$out"
mkdir -p "$out/trial"

pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
}
trap cleanup EXIT

echo "== teleassist-hil: plant and operator of $config (until the scenario is finished)"
"$bin/hil_mocks/teleassist-hil" --config "$config" --until-finished --duration 180 --seed 1 --verbose \
  >"$out/hil.log" 2>&1 &
hil=$!
pids+=("$hil")
echo "== teleassist-classifier: $models"
"$bin/classifier_service/teleassist-classifier" --config "$config" --models "$models" \
  --stats-json "$out/classifier.json" >"$out/classifier.log" 2>&1 &
pids+=($!)
sleep 0.5
echo "== teleassist-rt: 1 kHz, recording to $out/trial/hil_trial.csv"
# --rt-policy warn: runs on a machine without RT limits too (the statistics say what failed).
"$bin/rt_core/teleassist-rt" --config "$config" --rt-policy warn \
  --record "$out/trial/hil_trial.csv" --stats-json "$out/rt.json" >"$out/rt.log" 2>&1 &
rt=$!
pids+=("$rt")
start=$SECONDS
while kill -0 "$hil" 2>/dev/null; do
  sleep 2
  if [[ -t 1 ]]; then
    printf '\r  %3d s  %s' $((SECONDS - start)) "$(tail -n 1 "$out/hil.log" | cut -c1-100)"
  else
    echo "  $((SECONDS - start)) s  $(tail -n 1 "$out/hil.log" | cut -c1-100)"
  fi
done
[[ -t 1 ]] && echo
wait "$hil" || { echo "teleassist-hil failed, see $out/hil.log" >&2; exit 1; }
kill -TERM "$rt"
wait "$rt" || { echo "teleassist-rt failed, see $out/rt.log" >&2; exit 1; }
trap - EXIT
cleanup

echo "== controller"
cat "$out/rt.log"
/usr/bin/python3 - "$out/rt.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
e = s["event_to_label_us"]
print(f"  cycles {s['cycles']}, overruns {s['overruns']}, wake-up p99 {s['wake_latency_us']['p99']:.0f} µs, "
      f"labels accepted {s['labels_accepted']}, rejected {s['labels_rejected']}, "
      f"event-to-label p50 {e['p50']} µs p99 {e['p99']} µs, safe stop cause {s['safe_stop_cause']}")
if s["safe_stop_cause"] in ("stale_sensor", "stale_drive", "heartbeat"):
    print("  (the simulator exits when the scenario is finished, before the controller is stopped:"
          " its sensors fall silent and the supervisor stops, as it must)")
PY
echo "== classification of this trial (teleassist report)"
"$bin/tools/teleassist/teleassist" report --correction "$out/trial" --assisted "$out/trial" \
  --timeline "$out/trial/hil_trial.csv" --out "$out/report"
echo
echo "report: $out/report/report.md ($out/report/report.json)"
echo "timeline plot: $out/report/timeline.png"
echo "the full evaluation (25 + 25 lock-step trials): see README, 'teleassist eval'"
