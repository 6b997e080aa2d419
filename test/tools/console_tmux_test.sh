#!/usr/bin/env bash
# `teleassist console` driven by tmux against a HIL run (issue 17): teleassist-hil (simulated
# drives and JR3s on shm: buses of this run, the scripted plant, which publishes no operator
# input) and teleassist-rt with safety.require_deadman, on a DDS domain of this run. The
# console is the only operator-input publisher. Through `tmux send-keys` and `capture-pane`:
#   1. at start the controller is stopped with first cause deadman (nobody held it);
#   2. r, then SPACE held (a key every 50 ms, as auto-repeat sends it): recovered, running,
#      the drives enabled;
#   3. e (E-stop) while running: a latched stop whose first cause is estop;
#   4. r and SPACE with the E-stop still pressed: the recovery is refused, naming estop;
#   5. u (release), r, SPACE: recovered again;
#   6. SPACE let go: a deadman stop;
#   7. q: the console ends.
# Exit 0 when every step holds, 1 when one fails, 77 (CTest's skip) without tmux.
#
#   bash test/tools/console_tmux_test.sh [build/default/test/programs.env]
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
cd "$root"
# The built programs' paths (build/default/test/programs.env); empty: build them (test_programs.sh).
programs=${1:-}
command -v tmux >/dev/null || { echo "SKIP: no tmux (bash scripts/setup.sh installs it)"; exit 77; }
# shellcheck source=scripts/lib/test_programs.sh
source scripts/lib/test_programs.sh
load_test_programs console_tmux_test.sh "$programs" "teleassist teleassist-rt teleassist-hil" \
  TELEASSIST_RT TELEASSIST_HIL TELEASSIST_CLI

tag=ta-console-$$
work=$(mktemp -d "${TMPDIR:-/tmp}/$tag.XXXXXX")
socket=$tag            # a tmux server of this run only
session=console
pids=()
hold_pid=""
cleanup() {
  [[ -n $hold_pid ]] && kill "$hold_pid" 2>/dev/null
  tmux -L "$socket" kill-server 2>/dev/null || true
  for pid in "${pids[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do wait "$pid" 2>/dev/null || true; done
  rm -f "/dev/shm/$tag-0" "/dev/shm/$tag-1" "/dev/shm/$tag-events"
  if [[ ${keep:-0} == 1 ]]; then echo "logs kept in $work"; else rm -rf "$work"; fi
}
trap cleanup EXIT
fail() {
  echo "console_tmux_test.sh: FAIL: $*" >&2
  echo "--- console screen:" >&2
  tmux -L "$socket" capture-pane -p -t "$session" >&2 2>/dev/null || true
  for f in rt.err hil.err; do echo "--- $f:" >&2; tail -n 20 "$work/$f" >&2 || true; done
  keep=1
  exit 1
}

# The shipped 1-DOF configuration on this run's buses, event stream and DDS domain, with the
# start-up and stall windows of the other process tests (a shared, loaded machine), accepting
# the console's operator input with a lease of 0.5 s (a console stalled by the load for more
# than 100 ms must not be what stops the robot here).
domain=$((150 + $$ % 80))
config=$work/console.yaml
sed -e "s#shm:teleassist-can0#shm:$tag-0#; s#shm:teleassist-can1#shm:$tag-1#" \
  -e "s#name: /teleassist-events#name: /$tag-events#" \
  -e "s#domain_id: 0 #domain_id: $domain #" \
  -e "s#profile: dds/#profile: $root/config/dds/#; s#models: models/#models: $root/config/models/#" \
  -e 's#heartbeat_timeout_s: 0.25#heartbeat_timeout_s: 5.0#; s#stale_cycles: 5 #stale_cycles: 1000 #' \
  -e 's#ack_timeout_s: 0.1#ack_timeout_s: 2.0#; s#sdo_timeout_s: 0.1#sdo_timeout_s: 2.0#' \
  -e 's#stale_sensor_cycles: 10$#stale_sensor_cycles: 5000#; s#stale_drive_cycles: 10$#stale_drive_cycles: 5000#' \
  -e 's#max_consecutive_overruns: 10$#max_consecutive_overruns: 5000#' \
  -e 's#console_writer: teleassist-hil#console_writer: teleassist-console#' \
  -e 's#operator_input_lease_s: 0.1 #operator_input_lease_s: 0.5 #' \
  config/sliding_object_1dof.yaml >"$config"
grep -q "domain_id: $domain " "$config" && grep -q 'require_deadman: true' "$config" &&
  grep -q 'stale_sensor_cycles: 5000' "$config" && grep -q 'max_consecutive_overruns: 5000' "$config" &&
  grep -q 'console_writer: teleassist-console' "$config" &&
  grep -q 'operator_input_lease_s: 0.5 ' "$config" ||
  fail "could not derive the test configuration from config/sliding_object_1dof.yaml"

# The simulator stands in for hardware that never misses a period: SCHED_FIFO 60 where allowed
# (below the controller's 80), as scripts/demo.sh runs it, so a loaded machine does not starve
# the simulated sensors into a stale-sensor stop in the middle of a step.
hil_sched=()
if chrt -f 60 true 2>/dev/null; then hil_sched=(chrt -f 60); fi
"${hil_sched[@]}" "$TELEASSIST_HIL" --config "$config" --duration 150 --push-amplitude 0 \
  >"$work/hil.out" 2>"$work/hil.err" &
pids+=($!)
"$TELEASSIST_RT" --config "$config" --rt-policy warn --duration 140 \
  --stats-json "$work/rt.json" >"$work/rt.out" 2>"$work/rt.err" &
rt=$!
pids+=("$rt")

# The console in a detached tmux session of its own server. The repeat window is wider than
# the default 200 ms: on a loaded machine the send-keys loop below can stall for longer.
tmux -L "$socket" new-session -d -s "$session" -x 120 -y 40 \
  "$TELEASSIST_CLI console --config $config --deadman-repeat-window-ms 600; sleep 0.5"

screen() { tmux -L "$socket" capture-pane -p -t "$session" 2>/dev/null; }
# wait_for PATTERN SECONDS WHAT: until a line of the screen matches the extended regex.
wait_for() {
  local deadline=$((SECONDS + $2))
  while ((SECONDS < deadline)); do
    screen | grep -qE -- "$1" && return 0
    kill -0 "$rt" 2>/dev/null || fail "teleassist-rt ended while waiting for: $3"
    sleep 0.2
  done
  fail "$3 (no line matching '$1' within $2 s)"
}
keys() { tmux -L "$socket" send-keys -t "$session" "$@"; }
# SPACE held: a key every 50 ms until release_deadman, as a keyboard's auto-repeat sends it.
hold_deadman() {
  (while true; do keys Space; sleep 0.05; done) &
  hold_pid=$!
}
release_deadman() {
  [[ -n $hold_pid ]] && kill "$hold_pid" 2>/dev/null
  wait "$hold_pid" 2>/dev/null || true
  hold_pid=""
}

echo "1. the start-up stop: nobody holds the deadman"
wait_for '^Controller: +live' 60 "the console shows the controller's status"
wait_for '^First cause: +deadman' 60 "the start-up stop names the deadman"
wait_for '^State: +STOPPED' 30 "the controller is stopped"

echo "2. r, then SPACE held: recovered"
keys r
wait_for 'one ARMED' 5 "the console shows the armed recovery"
hold_deadman
wait_for '^State: +RUNNING' 30 "the recovery with the deadman held"
wait_for 'DEADMAN HELD' 5 "the console shows the held deadman"
wait_for '^Recovery: +accepted' 10 "the recovery's result"
wait_for '^Drives: +2/2 enabled' 30 "both drives enabled"

echo "3. e: an E-stop stop"
release_deadman
keys e
wait_for '^First cause: +estop' 10 "the E-stop stop's first cause"
wait_for 'E-STOP PRESSED' 5 "the console's E-stop"
wait_for '^State: +(STOPPING|STOPPED)' 10 "the stop is latched"

echo "4. r and SPACE with the E-stop pressed: refused"
keys r
hold_deadman
wait_for '^Recovery: +REFUSED .*still present: [a-z_|]*estop' 20 "the refusal names the E-stop"
screen | grep -qE '^State: +(STOPPING|STOPPED)' || fail "a refused recovery left the stop"
release_deadman

echo "5. u, r, SPACE: recovered"
keys u
wait_for 'E-STOP released' 5 "the console released its E-stop"
keys r
hold_deadman
wait_for '^State: +RUNNING' 30 "the second recovery"

echo "6. SPACE let go: a deadman stop"
release_deadman
wait_for '^First cause: +deadman' 10 "the deadman stop"
wait_for 'DEADMAN released' 5 "the console's deadman"

echo "7. q: the console ends"
keys q
for _ in $(seq 1 50); do
  tmux -L "$socket" has-session -t "$session" 2>/dev/null || break
  sleep 0.1
done
tmux -L "$socket" has-session -t "$session" 2>/dev/null && fail "the console did not end on q"
echo "console_tmux_test.sh: all steps passed"
