#!/bin/sh
# Runs inside the PREEMPT_RT VM of scripts/kernel_test.sh as PID 1's script (busybox sh, from the
# initramfs). Loads the CAN and 9p modules, mounts the host's result directory on /out and runs
# the steps of docs/deploy.md "Kernel test"; every step leaves its raw output and exit code in
# /out, and the host script checks them and writes build/kernel/summary.json. Never exits early:
# a failed step is recorded and the next one still runs, then the VM powers off.
# shellcheck shell=sh
set -u
export PATH=/bin:/sbin:/usr/bin:/usr/sbin HOME=/tmp TMPDIR=/tmp
# shellcheck source=/dev/null
. /ta/guest.env  # TA_TRIAL_CONFIG, TA_MODELS, TA_TEST_FILTER, TA_CYCLICTEST_LOOPS, TA_TRIAL_TIMEOUT_S

mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev
mkdir -p /dev/shm /dev/pts /tmp /out
mount -t tmpfs -o mode=1777 shm /dev/shm
mount -t tmpfs tmp /tmp
while read -r module; do
  insmod "/lib/modules/$module" || echo "guest: insmod $module failed"
done </ta/modules.order
mount -t 9p -o trans=virtio,version=9p2000.L,msize=262144 out /out || {
  echo "guest: cannot mount the result share (9p); results are lost"
  poweroff -f
}

rc() { echo "$2" >"/out/$1.rc"; }
echo "guest: up at $(cut -d' ' -f1 /proc/uptime) s"

# 1. The kernel.
uname -r >/out/uname_r.txt
uname -v >/out/uname_v.txt
cat /sys/kernel/realtime >/out/realtime.txt 2>/dev/null || echo missing >/out/realtime.txt
nproc >/out/nproc.txt

# 2. Interfaces: loopback for DDS, vcan0/vcan1 for the trial and the tests, and vcantxq (a
# rate-limited vcan whose pfifo holds txqueuelen = 4 frames) for the ENOBUFS test.
# iproute2's ip and tc by path: busybox sh would run its own applets, which know neither
# txqueuelen nor qdiscs.
ip=/usr/bin/ip
tc=/usr/bin/tc
$ip link set lo up
for i in 0 1; do
  $ip link add dev "vcan$i" type vcan && $ip link set up "vcan$i"
done
$ip link add dev vcantxq type vcan && $ip link set vcantxq txqueuelen 4 &&
  $tc qdisc add dev vcantxq root handle 1: tbf rate 100kbit burst 1600 limit 100000 &&
  $tc qdisc add dev vcantxq parent 1:1 pfifo && $ip link set up vcantxq
rc interfaces $?
$ip -details link show >/out/interfaces.txt 2>&1
$tc qdisc show >>/out/interfaces.txt 2>&1

# 3. Every SocketCAN test of the drivers test binary.
echo "guest: SocketCAN tests"
/ta/bin/test_drivers --gtest_filter="$TA_TEST_FILTER" --gtest_output="json:/out/socketcan.json" \
  >/out/socketcan.txt 2>&1
rc socketcan $?

# 4. The HIL trial: simulated nodes on vcan0/vcan1, the controller with --rt-policy enforce, the
# classifier over shm, labels over DDS (loopback), can-utils candump recording vcan0.
echo "guest: HIL trial"
# candump above the nodes and the controller, with a large socket buffer: a starved candump
# loses frames in its socket (SO_RXQ_OVFL) and the capture would have gaps.
/usr/bin/chrt -f 85 candump -L -r 4194304 vcan0 >/out/candump-vcan0.log 2>/out/candump.err &
candump_pid=$!
/ta/bin/teleassist-classifier --config "$TA_TRIAL_CONFIG" --models "$TA_MODELS" \
  --stats-json /out/classifier.json >/out/classifier.out 2>/out/classifier.err &
classifier_pid=$!
/ta/bin/teleassist-rt --config "$TA_TRIAL_CONFIG" --rt-policy enforce --stats-json /out/rt.json \
  --record /out/rt.csv >/out/rt.out 2>/out/rt.err &
rt_pid=$!
# The simulated nodes stand in for hardware: SCHED_FIFO 70, below the RT loop (80) and above the
# classifier (40), or the emulated CPU starves their 1 kHz tick. The scenario plant, as
# --until-finished would use it, but the process keeps hosting the nodes after the end.
/usr/bin/chrt -f 70 /ta/bin/teleassist-hil --config "$TA_TRIAL_CONFIG" --seed 1 --verbose \
  --duration "$TA_TRIAL_TIMEOUT_S" >/out/hil.out 2>/out/hil.err &
hil_pid=$!
# The trial is over when the scenario's last phase and rest are (the status line says
# FINISHED). The controller is stopped first, while the nodes still answer, so its end is a
# clean quick stop and not a stale sensor; the nodes keep running until --duration, the
# watchdog, otherwise.
while kill -0 "$hil_pid" 2>/dev/null && ! grep -q FINISHED /out/hil.out; do sleep 0.5; done
kill -TERM "$rt_pid"
wait "$rt_pid"
rc rt $?
kill -TERM "$hil_pid" 2>/dev/null
wait "$hil_pid"
rc hil $?
sleep 1  # the classifier answers the last events
kill -TERM "$classifier_pid"
wait "$classifier_pid"
rc classifier $?
kill -INT "$candump_pid"
wait "$candump_pid"
/ta/bin/teleassist can decode --config "$TA_TRIAL_CONFIG" --log /out/candump-vcan0.log \
  >/out/decode.txt 2>/out/decode.err
rc decode $?

# 5. Wake-up latency of cyclictest on the same kernel (reported only: TCG timing is emulated).
echo "guest: cyclictest"
cyclictest -m -p 80 -t 2 -i 1000 -l "$TA_CYCLICTEST_LOOPS" -q >/out/cyclictest.txt 2>&1
rc cyclictest $?

echo "guest: done at $(cut -d' ' -f1 /proc/uptime) s"
echo "done" >/out/guest_done.txt
sync
umount /out
poweroff -f
