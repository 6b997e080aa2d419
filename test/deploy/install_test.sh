#!/usr/bin/env bash
# deploy.install: `cmake --install BUILD --prefix TMP` puts the programs, configs, DDS profiles,
# models, docs and systemd units in place (docs/deploy.md), the units carry the RT limits and
# absolute paths into that prefix, the installed config loads from there, and
# `systemd-analyze verify` accepts the units when it is available.
# Usage: install_test.sh CMAKE BUILD_DIR HAS_RT(0|1)
set -euo pipefail
cmake_cmd=$1
build=$2
has_rt=$3

prefix=$(mktemp -d "${TMPDIR:-/tmp}/teleassist-install.XXXXXX")
trap 'rm -rf "$prefix"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

"$cmake_cmd" --install "$build" --prefix "$prefix" > "$prefix.log" 2>&1 || {
  cat "$prefix.log"; rm -f "$prefix.log"; echo "FAIL: cmake --install"; exit 1; }
rm -f "$prefix.log"

programs=(teleassist teleassist-classifier teleassist-hil)
units=(teleassist-classifier.service teleassist-hil.service)
if [[ $has_rt == 1 ]]; then
  programs+=(teleassist-rt)
  units+=(teleassist-rt.service)
fi
for p in "${programs[@]}"; do
  [[ -x $prefix/bin/$p ]] || fail "program bin/$p missing or not executable"
done
conf=$prefix/etc/teleassist
for f in hard_drive.yaml sliding_object_1dof.yaml dds/cyclonedds-loopback.xml \
         models/hard_drive.yaml models/sliding_object_1dof.yaml; do
  [[ -f $conf/$f ]] || fail "config etc/teleassist/$f missing"
done
[[ ! -e $conf/models/make_models.sh ]] || fail "generator script installed with the models"
for f in README.md deploy.md realtime.md safety.md hil.md can.md configuration.md; do
  [[ -f $prefix/share/doc/teleassist/$f ]] || fail "doc share/doc/teleassist/$f missing"
done
[[ -x $prefix/share/teleassist/plot_report.py ]] ||
  fail "share/teleassist/plot_report.py (report plots) missing or not executable"

# The shipped configs name their DDS profile and models relative to themselves: they must load
# from the installed tree.
for c in hard_drive.yaml sliding_object_1dof.yaml; do
  out=$("$prefix/bin/teleassist" check-config "$conf/$c" 2>&1) || fail "check-config $c: $out"
done

unitdir=$prefix/lib/systemd/system
expect() {  # expect UNIT LINE: UNIT has exactly this line
  grep -qxF -- "$2" "$unitdir/$1" || fail "$1: expected the line '$2'"
}
for u in "${units[@]}"; do
  [[ -f $unitdir/$u ]] || { fail "unit $u missing"; continue; }
  ! grep -q '@[A-Z_]*@' "$unitdir/$u" || fail "$u: unconfigured @VARIABLE@ left"
  exec_line=$(grep '^ExecStart=' "$unitdir/$u" || true)
  binary=${exec_line#ExecStart=}
  binary=${binary%% *}
  [[ $binary == "$prefix/bin/"* && -x $binary ]] || fail "$u: ExecStart '$binary' is not a program of the prefix"
  expect "$u" "User=teleassist"
  expect "$u" "Group=teleassist"
  if [[ $u == teleassist-hil.service ]]; then
    # Its own configuration and environment file, never the robot's.
    expect "$u" "Environment=TELEASSIST_HIL_CONFIG=$conf/hard_drive.yaml"
    expect "$u" "EnvironmentFile=-/etc/default/teleassist-hil"
    ! grep -q 'TELEASSIST_CONFIG=\|/etc/default/teleassist$' "$unitdir/$u" ||
      fail "$u: reads the robot's configuration or environment file"
  else
    expect "$u" "Environment=TELEASSIST_CONFIG=$conf/hard_drive.yaml"
  fi
  grep -q '^CPUAffinity=[0-9]' "$unitdir/$u" || fail "$u: no CPUAffinity="
done
if [[ $has_rt == 1 ]]; then
  u=teleassist-rt.service
  expect $u "Type=notify"
  expect $u "WatchdogSec=1s"
  expect $u "LimitRTPRIO=99"
  expect $u "LimitMEMLOCK=infinity"
  expect $u "Restart=no"
  # Issue 17: the process on the housekeeping CPUs, never the isolated core of the RT thread;
  # DDS on this host only.
  expect $u "CPUAffinity=0-2"
  expect $u "IPAddressAllow=localhost"
  expect $u "IPAddressDeny=any"
  expect $u "StateDirectory=teleassist"
  grep -q -- '--rt-policy enforce' "$unitdir/$u" || fail "$u: no --rt-policy enforce"
  grep -q -- '--stats-json /var/lib/teleassist/' "$unitdir/$u" || fail "$u: no --stats-json in the state directory"
fi
u=teleassist-classifier.service
expect $u "After=teleassist-rt.service"
expect $u "PartOf=teleassist-rt.service"
expect $u "LimitRTPRIO=40"
expect $u "Nice=5"
expect $u "IPAddressDeny=any"
grep -q -- "--models $conf/models/\|TELEASSIST_MODELS=$conf/models/" "$unitdir/$u" ||
  fail "$u: models not from the installed etc/teleassist/models"

# A robot PC installs every component but hil: no simulator, no HIL unit.
robot=$(mktemp -d "${TMPDIR:-/tmp}/teleassist-robot.XXXXXX")
for component in programs config systemd docs; do
  "$cmake_cmd" --install "$build" --prefix "$robot" --component $component > /dev/null 2>&1 ||
    fail "cmake --install --component $component"
done
[[ ! -e $robot/bin/teleassist-hil ]] || fail "teleassist-hil installed without the hil component"
[[ ! -e $robot/lib/systemd/system/teleassist-hil.service ]] ||
  fail "teleassist-hil.service installed without the hil component"
[[ -x $robot/bin/teleassist ]] || fail "component programs: bin/teleassist missing"
rm -rf "$robot"

if command -v systemd-analyze > /dev/null; then
  # Units of the prefix first, so their cross references resolve; the trailing ':' keeps the
  # system's own units (network.target, multi-user.target).
  unit_files=()
  for u in "${units[@]}"; do unit_files+=("$unitdir/$u"); done
  if ! out=$(SYSTEMD_UNIT_PATH="$unitdir:" systemd-analyze verify --man=no "${unit_files[@]}" 2>&1); then
    echo "$out"
    fail "systemd-analyze verify"
  elif grep -qF "$unitdir/" <<< "$out"; then
    # verify exits 0 on keys it ignores ("Unknown key", "Failed to parse"): those fail here.
    echo "$out"
    fail "systemd-analyze verify warns about the units"
  elif [[ -n $out ]]; then
    echo "systemd-analyze verify (not about the units): $out"
  fi
else
  echo "systemd-analyze not available: unit verification skipped"
fi

if ((failures > 0)); then
  echo "$failures check(s) failed"
  exit 1
fi
echo "deploy.install: ${#programs[@]} programs, ${#units[@]} units installed under a temporary prefix and checked"
