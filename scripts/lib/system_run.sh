# shellcheck shell=bash
# Sourced by scripts/bench_system.sh and scripts/timing_report.sh: the three processes on shm
# (the 1-DOF configuration with the scripted operator push, like
# test/hil_mocks/system_process_test.cpp), with shm names and a DDS domain of this run only and
# the fault windows of test/support/system_config_edits.hpp: on a loaded machine without
# PREEMPT_RT one 100 ms stall would otherwise latch an `overruns` stop for the rest of the run,
# and a stopped controller emits no events to time.
#
#   write_system_config TAG DOMAIN OUT   -> OUT/system.yaml
#   run_system BUILD OUT SECONDS [teleassist-rt options...]
#                                        -> OUT/rt.json, OUT/classifier.json, OUT/*.log
write_system_config() {
  local tag=$1 domain=$2 out=$3 root
  root=$(pwd)
  sed -e "s#shm:teleassist-can0#shm:$tag-0#; s#shm:teleassist-can1#shm:$tag-1#" \
    -e "s#profile: dds/#profile: $root/config/dds/#; s#models: models/#models: $root/config/models/#" \
    -e "s#name: /teleassist-events#name: /$tag-events#; s#domain_id: 0#domain_id: $domain#" \
    -e "s#require_deadman: true#require_deadman: false#" \
    -e "s#stale_sensor_cycles: 10#stale_sensor_cycles: 500#; s#stale_drive_cycles: 10#stale_drive_cycles: 500#" \
    -e "s#max_consecutive_overruns: 10#max_consecutive_overruns: 1000#; s#heartbeat_timeout_s: 0.25#heartbeat_timeout_s: 1.0#g" \
    -e "s#damping_ns_per_m: 0.0#damping_ns_per_m: 70.0#; s#timeout_s: 0.5#timeout_s: 1.0#" \
    config/sliding_object_1dof.yaml >"$out/system.yaml"
}

run_system() {
  local build=$1 out=$2 secs=$3
  shift 3
  "$build/hil_mocks/teleassist-hil" --config "$out/system.yaml" --plant scripted \
    --duration $((secs + 15)) --push-amplitude 4 --push-frequency 1 --push-delay 3 \
    >"$out/hil.log" 2>&1 &
  local hil=$!
  "$build/classifier_service/teleassist-classifier" --config "$out/system.yaml" \
    --models config/models/sliding_object_1dof.yaml --duration $((secs + 12)) \
    --stats-json "$out/classifier.json" >"$out/classifier.log" 2>&1 &
  local cls=$!
  sleep 0.5
  local rc=0
  "$build/rt_core/teleassist-rt" --config "$out/system.yaml" --duration "$secs" "$@" \
    --stats-json "$out/rt.json" >"$out/rt.log" 2>&1 || rc=$?
  kill -TERM "$cls" "$hil" 2>/dev/null || true
  wait "$cls" "$hil" 2>/dev/null || true
  return "$rc"
}
