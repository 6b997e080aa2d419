#!/usr/bin/env bash
# The classifier on another host (docs/deploy.md "Remote classifier test"): two network
# namespaces created by this script, joined by a veth pair with one address per side and a
# Cyclone DDS profile per interface. teleassist-hil and teleassist-rt run in the controller
# namespace, teleassist-classifier in the other, with ipc.event_stream.transport: dds. Labels
# must flow over the veth (the event-to-label latency is reported); then the link is cut for 2 s
# and restored: the RT loop keeps its period, the assistance falls to none within the label
# timeout, labels resume after the link returns and nothing stops. Exit 0 when every check
# holds, 1 when one fails, 77 (CTest's skip) with the reason where namespaces cannot be made.
#
#   bash scripts/netns_test.sh [--programs FILE]
#
# --programs: the file CMake writes with the built programs' paths (build/default/test/
# programs.env); without it the `default` preset is configured and the programs are built.
# Results stay in build/netns/ (configuration, profiles, logs, rt.csv, summary.json).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"

programs=""
while (($#)); do
  case $1 in
    --programs) programs=$2; shift 2 ;;
    *) echo "netns_test.sh: unknown argument '$1' (expected --programs FILE)" >&2; exit 2 ;;
  esac
done
skip() { echo "SKIP: $*"; exit 77; }
fail() { echo "netns_test.sh: $*" >&2; exit 1; }

[[ $(id -u) -eq 0 ]] || skip "network namespaces need root (run as root or with sudo)"
command -v ip >/dev/null || skip "no ip(8) (bash scripts/setup.sh installs iproute2)"
command -v python3 >/dev/null || fail "python3 not found (bash scripts/setup.sh)"

# shellcheck source=scripts/lib/test_programs.sh
source scripts/lib/test_programs.sh
load_test_programs netns_test.sh "$programs" "teleassist-rt teleassist-hil teleassist-classifier" \
  TELEASSIST_RT TELEASSIST_HIL TELEASSIST_CLASSIFIER

# --- Namespaces, veth, addresses (all of them this run's own) ------------------------------
tag=$$
ns_rt=ta-rt-$tag
ns_cl=ta-cl-$tag
veth_rt=ta${tag}r
veth_cl=ta${tag}c
addr_rt=10.213.0.1
addr_cl=10.213.0.2
work=$root/build/netns
rm -rf "$work"
mkdir -p "$work"
pids=()
cleanup() {
  for pid in "${pids[@]}"; do kill -KILL "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do wait "$pid" 2>/dev/null || true; done
  ip netns del "$ns_rt" 2>/dev/null || true
  ip netns del "$ns_cl" 2>/dev/null || true
  rm -f "/dev/shm/ta-netns-$tag-0" "/dev/shm/ta-netns-$tag-1" "/dev/shm/ta-netns-$tag-events"
}
trap cleanup EXIT
ip netns add "$ns_rt" 2>"$work/netns.err" || skip "cannot create a network namespace: $(head -n1 "$work/netns.err")"
ip netns add "$ns_cl"
ip link add "$veth_rt" netns "$ns_rt" type veth peer name "$veth_cl" netns "$ns_cl" ||
  skip "cannot create a veth pair between namespaces"
ip -n "$ns_rt" addr add "$addr_rt/30" dev "$veth_rt"
ip -n "$ns_cl" addr add "$addr_cl/30" dev "$veth_cl"
for ns in "$ns_rt" "$ns_cl"; do ip -n "$ns" link set lo up; done
ip -n "$ns_rt" link set "$veth_rt" up
ip -n "$ns_cl" link set "$veth_cl" up

# One Cyclone profile per side: that interface only, no multicast, unicast discovery of both.
profile() {
  cat >"$work/$1.xml" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- netns_test.sh: DDS on $2 only (its own address and the peer's, no multicast). -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="$2"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>32</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="$addr_rt"/>
        <Peer address="$addr_cl"/>
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
EOF
}
profile dds-rt "$veth_rt"
profile dds-classifier "$veth_cl"

# The 1-DOF configuration with the event stream over DDS, as the remote-classifier process test
# sets it up: no operator station (deadman not required; scripted push), a damped rendered
# object so the push keeps the axis moving, 1 s label timeout, wide start-up windows. The
# overrun limit is the shipped one on a PREEMPT_RT kernel: the RT loop must keep its period.
# Without PREEMPT_RT a SCHED_FIFO thread stalls 10 ms now and then even on an idle machine, and
# a virtual machine whose host throttles it stalls for 100 ms (cyclictest max 100 ms on the CI
# VM at load 3). Every missed period of a stall counts (docs/safety.md), so there the limit is
# 1000 periods (1 s); the check that it is never reached stays, and the overruns are reported.
label_timeout_s=1.0
overrun_limit=10
[[ $(cat /sys/kernel/realtime 2>/dev/null || echo 0) == 1 ]] || overrun_limit=1000
config_for() {
  sed -e "s|shm:teleassist-can0|shm:ta-netns-$tag-0|" -e "s|shm:teleassist-can1|shm:ta-netns-$tag-1|" \
    -e 's|transport: shm|transport: dds|' \
    -e "s|name: /teleassist-events|name: /ta-netns-$tag-events|" \
    -e "s|profile: dds/cyclonedds-loopback.xml|profile: $work/$2.xml|" \
    -e "s|models: models/|models: $root/config/models/|" \
    -e 's|require_deadman: true|require_deadman: false|' \
    -e 's|damping_ns_per_m: 0.0|damping_ns_per_m: 70.0|' \
    -e "s|timeout_s: 0.5 |timeout_s: $label_timeout_s |" \
    -e "s|max_consecutive_overruns: 10$|max_consecutive_overruns: $overrun_limit|" \
    -e 's|stale_sensor_cycles: 10|stale_sensor_cycles: 500|' \
    -e 's|stale_drive_cycles: 10|stale_drive_cycles: 500|' \
    -e 's|stale_cycles: 5 |stale_cycles: 500 |' \
    -e 's|heartbeat_timeout_s: 0.25|heartbeat_timeout_s: 2.0|' \
    -e 's|sdo_timeout_s: 0.1|sdo_timeout_s: 2.0|' \
    -e 's|ack_timeout_s: 0.1|ack_timeout_s: 2.0|' \
    config/sliding_object_1dof.yaml >"$work/$1.yaml"
  if ! grep -q 'transport: dds' "$work/$1.yaml" ||
    ! grep -q "max_consecutive_overruns: $overrun_limit$" "$work/$1.yaml"; then
    fail "the configuration was not derived"
  fi
}
config_for rt dds-rt
config_for classifier dds-classifier

now() { date +%s.%N; }
# Started directly (not through a shell function), so $! is the program itself (ip netns exec
# execs it) and the signals below reach it.

rt_duration_s=16
cut_after_s=7
cut_s=2
started=$(date +%s)
ip netns exec "$ns_rt" "$TELEASSIST_HIL" --config "$work/rt.yaml" --duration 40 --push-amplitude 4 \
  --push-frequency 1 --push-delay 3 >"$work/hil.out" 2>"$work/hil.err" &
hil_pid=$!
pids+=("$hil_pid")
ip netns exec "$ns_cl" "$TELEASSIST_CLASSIFIER" --config "$work/classifier.yaml" \
  --models "$root/config/models/sliding_object_1dof.yaml" --duration 45 \
  --stats-json "$work/classifier.json" >"$work/classifier.out" 2>"$work/classifier.err" &
classifier_pid=$!
pids+=("$classifier_pid")
sleep 0.3
ip netns exec "$ns_rt" "$TELEASSIST_RT" --config "$work/rt.yaml" --rt-policy warn \
  --duration "$rt_duration_s" --stats-json "$work/rt.json" --record "$work/rt.csv" \
  >"$work/rt.out" 2>"$work/rt.err" &
rt_pid=$!
pids+=("$rt_pid")

sleep "$cut_after_s"
cut_start=$(now)
ip -n "$ns_rt" link set "$veth_rt" down
echo "netns_test.sh: link $veth_rt cut for ${cut_s} s"
sleep "$cut_s"
ip -n "$ns_rt" link set "$veth_rt" up
cut_end=$(now)

set +e
wait "$rt_pid"
rt_rc=$?
rt_exit=$(now)
set -e
hil_alive=0
kill -0 "$hil_pid" 2>/dev/null && hil_alive=1
classifier_alive=0
kill -0 "$classifier_pid" 2>/dev/null && classifier_alive=1
sleep 0.5  # the classifier answers the last events
kill -TERM "$classifier_pid" 2>/dev/null || true
set +e
wait "$classifier_pid"
classifier_rc=$?
set -e
kill -TERM "$hil_pid" 2>/dev/null || true
wait "$hil_pid" 2>/dev/null || true

python3 "$root/scripts/netns_test_check.py" --dir "$work" --rt-exit "$rt_rc" \
  --classifier-exit "$classifier_rc" --hil-alive "$hil_alive" \
  --classifier-alive "$classifier_alive" --cut-start "$cut_start" --cut-end "$cut_end" \
  --rt-exit-time "$rt_exit" --label-timeout "$label_timeout_s" \
  --total-seconds "$(($(date +%s) - started))"
