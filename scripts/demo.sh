#!/usr/bin/env bash
# The main job (README): on a fresh Debian machine, set up, build, and run one real-time HIL
# trial of the hard-drive exchange (DESIGN §3.1) with all three processes —
#   teleassist-hil         the simulated JR3s and CiA 402 drives on shm: CAN buses, the plant
#                          (two Panda arms, the rack, the drive) and the operator model, which
#                          publishes the operator's input and ground truth over DDS;
#   teleassist-classifier  the HMM classifier on the shm event stream, labels over DDS;
#   teleassist-rt          the 1 kHz controller (admittance, assistance, agreement criterion
#                          and correction, safety supervisor), recording every cycle —
# then stops the controller before the simulator (no safe stop), and prints the classification
# table of the trial beside the papers' and the paths of the report and the plots.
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

# The shipped limits stop the robot after 10 missed periods (10 ms) of the RT loop, the
# simulated sensors or the drives. A kernel without PREEMPT_RT stalls a SCHED_FIFO thread that
# long now and then even on an idle machine (measured on the 2-core development VM: 10+ missed
# periods in one of two 30 s demo runs, with the load average at 0.5), and the simulator is a
# soft real-time process. There the demo runs a copy of the shipped config whose three
# stall limits are 100 periods, and says so; on a PREEMPT_RT kernel it runs the shipped file
# as it is. The robot keeps the shipped limits (docs/safety.md).
if [[ $(cat /sys/kernel/realtime 2>/dev/null || echo 0) != 1 ]]; then
  demo_config="$out/hard_drive_non_rt.yaml"
  here=$(cd config && pwd)
  sed -e 's/^\(  stale_sensor_cycles:\) *10 /\1 100 /' \
    -e 's/^\(  stale_drive_cycles:\) *10 /\1 100 /' \
    -e 's/^\(  max_consecutive_overruns:\) *10 /\1 100 /' \
    -e 's/^\(  operator_input_lease_s:\) *0.1 /\1 0.5 /' \
    -e "s#^\(    models:\) models/#\1 $here/models/#" \
    -e "s#^\(    profile:\) dds/#\1 $here/dds/#" "$config" >"$demo_config"
  if [[ $(grep -cE '^  (stale_sensor_cycles|stale_drive_cycles|max_consecutive_overruns): 100 ' \
    "$demo_config") != 3 ]] || ! grep -qE '^  operator_input_lease_s: 0.5 ' "$demo_config"; then
    echo "demo.sh: could not derive the non-PREEMPT_RT config from $config" >&2
    exit 1
  fi
  echo "== this kernel is not PREEMPT_RT: stall limits 100 periods instead of 10, operator input lease 0.5 s ($demo_config)"
  config=$demo_config
fi

pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
}
trap cleanup EXIT

echo "== teleassist-hil: plant and operator of $config"
# No --until-finished: the simulated sensors and drives keep running after the scenario's last
# phase until the controller has been stopped, so the controller never sees them fall silent.
# The simulator stands in for the hardware, which never misses a period: where permitted it runs
# SCHED_FIFO 60, below the controller's 80 and above the classifier's 40, so that a busy machine
# (a build next to the demo) does not starve the simulated sensors into a stale-sensor stop.
hil_sched=()
if chrt -f 60 true 2>/dev/null; then hil_sched=(chrt -f 60); fi
"${hil_sched[@]}" "$bin/hil_mocks/teleassist-hil" --config "$config" --duration 180 --seed 1 --verbose \
  >"$out/hil.log" 2>&1 &
hil=$!
pids+=("$hil")
echo "== teleassist-classifier: $models"
"$bin/classifier_service/teleassist-classifier" --config "$config" --models "$models" \
  --stats-json "$out/classifier.json" >"$out/classifier.log" 2>&1 &
classifier=$!
pids+=("$classifier")
sleep 0.5
echo "== teleassist-rt: 1 kHz, recording to $out/trial/hil_trial.csv"
# --rt-policy warn: runs on a machine without RT limits too (the statistics say what failed).
"$bin/rt_core/teleassist-rt" --config "$config" --rt-policy warn \
  --record "$out/trial/hil_trial.csv" --stats-json "$out/rt.json" >"$out/rt.log" 2>&1 &
rt=$!
pids+=("$rt")

# Progress: the simulator's phase (its status line, once a second), the ground truth and the
# controller's current label from the last complete row of the recording being written.
progress() {
  local phase label
  phase=$(tail -n 1 "$out/hil.log" | grep -o 'phase [0-9]*/[0-9]* [^ ]*' || echo "phase -")
  label=$(tail -n 2 "$out/trial/hil_trial.csv.part" 2>/dev/null | head -n 1 | awk -F, -v hdr="$(
    sed -n 2p "$out/trial/hil_trial.csv.part" 2>/dev/null)" '
    BEGIN { n = split(hdr, h, ","); for (i = 1; i <= n; ++i) col[h[i]] = i }
    NF > 8 && ("ground_truth" in col) {
      printf "truth %s  label %s (%s)  assistance %s", $col["ground_truth"],
             $col["corrected_label"], $col["label_status"], $col["assistance"] }')
  printf '%3d s  %s  %s' $((SECONDS - start)) "$phase" "${label:-waiting for the controller}"
}
start=$SECONDS
finished=0
while kill -0 "$hil" 2>/dev/null && kill -0 "$rt" 2>/dev/null; do
  sleep 1
  if [[ -t 1 ]]; then printf '\r  %-110s' "$(progress)"; else echo "  $(progress)"; fi
  if tail -n 1 "$out/hil.log" | grep -q ' FINISHED'; then
    finished=1
    break
  fi
done
[[ -t 1 ]] && echo
# The scenario is over (or the simulator's --duration ran out): stop the controller first (it
# quick-stops and disables the drives while they still answer), then the classifier and the
# simulator.
kill -TERM "$rt" 2>/dev/null || true
wait "$rt" || { echo "teleassist-rt failed, see $out/rt.log" >&2; exit 1; }
kill -TERM "$classifier" "$hil" 2>/dev/null || true
wait "$classifier" || { echo "teleassist-classifier failed, see $out/classifier.log" >&2; exit 1; }
wait "$hil" || { echo "teleassist-hil failed, see $out/hil.log" >&2; exit 1; }
trap - EXIT
((finished)) || echo "warning: the scenario did not finish within the simulator's --duration" >&2

echo "== controller"
cat "$out/rt.log"
/usr/bin/python3 - "$out/rt.json" "$out/hil.log" <<'PY'
import json, re, sys
s = json.load(open(sys.argv[1]))
e = s["event_to_label_us"]
print(f"  cycles {s['cycles']}, overruns {s['overruns']}, wake-up p99 {s['wake_latency_us']['p99']:.0f} µs, "
      f"labels accepted {s['labels_accepted']}, rejected {s['labels_rejected']}, "
      f"event-to-label p50 {e['p50']} µs p99 {e['p99']} µs, safe stop cause {s['safe_stop_cause']}")
missed = re.search(r"(\d+) missed periods", open(sys.argv[2]).read())
if s["safe_stop_cause"] != "none" and missed and int(missed.group(1)) > 0:
    print(f"  (the simulator missed {missed.group(1)} of its 1 ms periods: the machine was too busy for"
          " the real-time trial, so the controller saw its sensors go stale; see hil.log)")
PY
echo "== classification of this trial (teleassist report)"
"$bin/tools/teleassist/teleassist" report --correction "$out/trial" --assisted "$out/trial" \
  --timeline "$out/trial/hil_trial.csv" --out "$out/report" >"$out/report.log"
echo
# The classification table of report.md: this trial's rates beside AGR Table 1.
awk '/^## Classification rate/ { on = 1 } on && /^## / && !/^## Classification rate/ { exit }
     on { print }' "$out/report/report.md"
echo "report: $out/report/report.md ($out/report/report.json)"
for plot in "$out"/report/*.png; do
  [[ -e $plot ]] && echo "plot: $plot"
done
echo "the full evaluation (25 + 25 lock-step trials): see README, 'teleassist eval'"
