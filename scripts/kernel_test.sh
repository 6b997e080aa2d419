#!/usr/bin/env bash
# The PREEMPT_RT kernel test (docs/deploy.md "Kernel test"): boots Debian's PREEMPT_RT kernel in
# qemu from an initramfs with teleassist's programs and runs inside it the SocketCAN tests on
# vcan (0 skipped), a HIL trial with every bus on socketcan:vcanN (teleassist-rt --rt-policy
# enforce, classifier over shm, labels over DDS), a candump -L capture decoded by
# `teleassist can decode`, and cyclictest. Results come out over a 9p share into build/kernel/;
# the summary is build/kernel/summary.json. Exit 0 when every check holds, 1 when one fails,
# 77 (CTest's skip) with a one-line reason when qemu cannot run here.
#
#   bash scripts/kernel_test.sh [--programs FILE]
#
# --programs: the file CMake writes with the built programs' paths (build/default/test/
# programs.env); without it the `default` preset is configured and the programs are built.
# Environment: TELEASSIST_VM_ACCEL=tcg|kvm (default tcg: nested KVM hangs on some CI hosts),
# TELEASSIST_VM_TIMEOUT_S (default 900), TELEASSIST_KERNEL_PACKAGE (default linux-image-rt-amd64).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"

programs=""
while (($#)); do
  case $1 in
    --programs) programs=$2; shift 2 ;;
    *) echo "kernel_test.sh: unknown argument '$1' (expected --programs FILE)" >&2; exit 2 ;;
  esac
done

skip() { echo "SKIP: $*"; exit 77; }
fail() { echo "kernel_test.sh: $*" >&2; exit 1; }

command -v qemu-system-x86_64 >/dev/null || skip "qemu-system-x86_64 not installed (bash scripts/setup.sh)"
qemu-system-x86_64 -version >/dev/null 2>&1 || skip "qemu-system-x86_64 does not run here"
if [[ ! -x /bin/busybox ]] || ldd /bin/busybox >/dev/null 2>&1; then
  skip "no static /bin/busybox for the initramfs (bash scripts/setup.sh installs busybox-static)"
fi
for tool in cpio ip tc candump cyclictest python3 dpkg-deb depmod objcopy; do
  command -v "$tool" >/dev/null || fail "'$tool' not found (bash scripts/setup.sh installs it)"
done

started=$(date +%s)

# --- The programs -------------------------------------------------------------------------
# shellcheck source=scripts/lib/test_programs.sh
source scripts/lib/test_programs.sh
load_test_programs kernel_test.sh "$programs" \
  "test_drivers teleassist-rt teleassist-hil teleassist-classifier teleassist" \
  TELEASSIST_RT TELEASSIST_HIL TELEASSIST_CLASSIFIER TELEASSIST_CLI TELEASSIST_TEST_DRIVERS

# --- The kernel package (cached under build/kernel-cache, re-used by later runs) -----------
package=${TELEASSIST_KERNEL_PACKAGE:-linux-image-rt-amd64}
cache=$root/build/kernel-cache
mkdir -p "$cache"
depends() { apt-cache depends "$package" 2>/dev/null | awk '/Depends: linux-image-/ && !found {print $2; found = 1}' || true; }
versioned=$(depends)
if [[ -z $versioned && $(id -u) -eq 0 ]]; then
  apt-get update -qq >/dev/null 2>&1 || true  # a fresh container has no package lists
  versioned=$(depends)
fi
if [[ -z $versioned ]]; then
  # Offline: the newest kernel already in the cache.
  versioned=$(find "$cache" -mindepth 1 -maxdepth 1 -type d -name 'linux-image-*' -printf '%f\n' |
    sort -V | tail -n 1)
  [[ -n $versioned ]] || fail "apt-cache knows no '$package' and build/kernel-cache is empty"
fi
kdir=$cache/$versioned
if [[ ! -e $kdir/.unpacked ]]; then
  rm -rf "$kdir"
  mkdir -p "$kdir"
  echo "kernel_test.sh: downloading $versioned (cached in build/kernel-cache)"
  # (As root apt warns that it downloads unsandboxed: expected here, not shown.)
  (
    cd "$kdir"
    { apt-get download -q "$versioned" 2>&1 || true; } | { grep -v '^W: Download is performed unsandboxed' || true; }
  )
  deb=$(find "$kdir" -maxdepth 1 -name "${versioned}_*.deb" -print -quit)
  [[ -n $deb ]] || fail "apt-get download $versioned failed"
  dpkg-deb -x "$deb" "$kdir/root"
  rm -f "$deb"
  touch "$kdir/.unpacked"
fi
kver=${versioned#linux-image-}
vmlinuz=$kdir/root/boot/vmlinuz-$kver
moddir=$kdir/root/lib/modules/$kver
[[ -r $vmlinuz ]] || fail "$vmlinuz missing in the unpacked package"
[[ -r $moddir/modules.dep ]] || depmod -b "$kdir/root" "$kver"

# --- The initramfs -------------------------------------------------------------------------
work=$root/build/kernel
rm -rf "$work"
mkdir -p "$work/out"
chmod 0777 "$work/out"
ir=$work/initramfs
mkdir -p "$ir"/{bin,sbin,usr/bin,usr/sbin,proc,sys,dev,tmp,out,lib/modules,ta/bin}
cp /bin/busybox "$ir/bin/busybox"
for applet in $(/bin/busybox --list); do
  [[ -e $ir/bin/$applet ]] || ln -s busybox "$ir/bin/$applet"
done
rm -f "$ir/bin/ip" "$ir/bin/tc"  # iproute2's own: busybox's cannot add vcan links or a tbf

# Modules in load order: each after what modules.dep says it needs.
declare -A loaded=()
order=()
load() {
  local rel=$1
  [[ -n ${loaded[$rel]:-} ]] && return
  loaded[$rel]=1
  local deps
  deps=$(awk -v m="$rel:" '$1 == m { $1 = ""; print }' "$moddir/modules.dep")
  for d in $deps; do load "$d"; done
  order+=("$rel")
}
for m in kernel/drivers/virtio/virtio_pci.ko kernel/net/9p/9pnet_virtio.ko kernel/fs/9p/9p.ko \
  kernel/drivers/net/can/vcan.ko kernel/net/can/can-raw.ko kernel/net/sched/sch_tbf.ko; do
  for suffix in "" .xz .zst; do
    [[ -e $moddir/$m$suffix ]] && break
  done
  [[ -e $moddir/$m$suffix ]] || fail "module $m missing in $versioned"
  load "$m$suffix"  # modules.dep names the files as packaged (compressed or not)
done
: >"$ir/ta/modules.order"
for rel in "${order[@]}"; do
  base=$(basename "$rel")
  case $rel in  # busybox insmod loads plain .ko files only
    *.xz) base=${base%.xz}; xz -dc "$moddir/$rel" >"$ir/lib/modules/$base" ;;
    *.zst) base=${base%.zst}; zstd -q -dc "$moddir/$rel" >"$ir/lib/modules/$base" ;;
    *) cp "$moddir/$rel" "$ir/lib/modules/$base" ;;
  esac
  echo "$base" >>"$ir/ta/modules.order"
done

# Programs without debug information, and every shared library they load (ldd).
add_libs() {
  local lib
  for lib in $(ldd "$1" | awk '/=> \//{print $3} /^\t\/[^ ]+ \(/{print $1}'); do
    [[ -e $ir$lib ]] && continue
    mkdir -p "$ir$(dirname "$lib")"
    cp -L "$lib" "$ir$lib"
  done
}
declare -A guest_name=([$TELEASSIST_RT]=teleassist-rt [$TELEASSIST_HIL]=teleassist-hil
  [$TELEASSIST_CLASSIFIER]=teleassist-classifier [$TELEASSIST_CLI]=teleassist
  [$TELEASSIST_TEST_DRIVERS]=test_drivers)
for p in "${!guest_name[@]}"; do
  objcopy --strip-debug "$p" "$ir/ta/bin/${guest_name[$p]}"
  add_libs "$p"
done
for tool in ip tc chrt candump cyclictest; do
  path=$(command -v "$tool")
  cp -L "$path" "$ir/usr/bin/$tool"
  add_libs "$path"
done
# libgcc_s is dlopen()ed by glibc for thread cancellation (not in ldd's list).
gcc_s=$(ldconfig -p | awk '/libgcc_s.so.1 .*x86-64/ && !found {print $NF; found = 1}')
[[ -n $gcc_s ]] && { mkdir -p "$ir$(dirname "$gcc_s")"; cp -L "$gcc_s" "$ir$gcc_s"; }

# The trial's configuration: the shipped 1-DOF file with every bus on socketcan:vcanN and the
# RT set-up enforced; the other changes are for the emulated CPU (docs/deploy.md).
cp -r config "$ir/ta/config"
trial=$ir/ta/config/kernel_trial.yaml
sed -e 's|uri: shm:teleassist-can0|uri: socketcan:vcan0|' \
  -e 's|uri: shm:teleassist-can1|uri: socketcan:vcan1|' \
  -e 's|^  policy: warn|  policy: enforce|' \
  -e 's|start_delay_s: 1.0 |start_delay_s: 3.0 |' \
  -e 's|phases: 8 |phases: 4 |' \
  -e 's|stale_sensor_cycles: 10|stale_sensor_cycles: 200|' \
  -e 's|stale_drive_cycles: 10|stale_drive_cycles: 200|' \
  -e 's|stale_cycles: 5 |stale_cycles: 200 |' \
  -e 's|heartbeat_timeout_s: 0.25|heartbeat_timeout_s: 2.0|' \
  -e 's|sdo_timeout_s: 0.1|sdo_timeout_s: 2.0|' \
  -e 's|ack_timeout_s: 0.1|ack_timeout_s: 2.0|' \
  -e 's|max_consecutive_overruns: 10|max_consecutive_overruns: 1000|' \
  -e 's|operator_input_lease_s: 0.1 |operator_input_lease_s: 1.0 |' \
  -e 's|timeout_s: 0.5 |timeout_s: 1.0 |' \
  -e 's|damping_ns_per_m: 0.0$|damping_ns_per_m: 70.0|' \
  -e 's|max_force_n: 60.0|max_force_n: 20.0|' \
  config/sliding_object_1dof.yaml >"$trial"
grep -q 'uri: socketcan:vcan1' "$trial" && grep -q 'operator_input_lease_s: 1.0 ' "$trial" ||
  fail "the trial configuration was not derived"
cat >"$ir/ta/guest.env" <<EOF
TA_TRIAL_CONFIG=/ta/config/kernel_trial.yaml
TA_MODELS=/ta/config/models/sliding_object_1dof.yaml
TA_TEST_FILTER='SocketCan*'
TA_CYCLICTEST_LOOPS=5000
TA_TRIAL_TIMEOUT_S=240
EOF
cp scripts/kernel_test_guest.sh "$ir/ta/guest.sh"
printf '#!/bin/busybox sh\nexec /bin/sh /ta/guest.sh\n' >"$ir/init"
chmod +x "$ir/init" "$ir/ta/guest.sh"
(cd "$ir" && find . -print0 | cpio --null -o -H newc --quiet >"$work/initramfs.cpio")
echo "kernel_test.sh: initramfs $(du -m "$work/initramfs.cpio" | cut -f1) MiB, kernel $kver"

# --- Boot ----------------------------------------------------------------------------------
accel=${TELEASSIST_VM_ACCEL:-tcg}
timeout_s=${TELEASSIST_VM_TIMEOUT_S:-900}
if [[ $accel == kvm ]]; then
  accel_args=(-accel kvm -cpu host)
else
  accel_args=(-accel tcg -cpu max)
fi
echo "kernel_test.sh: booting ($accel, 2 vCPUs, 2 GiB); console in build/kernel/console.log"
boot_start=$(date +%s)
set +e
timeout --foreground -k 10 "$timeout_s" qemu-system-x86_64 "${accel_args[@]}" -smp 2 -m 2048 \
  -nographic -no-reboot -net none \
  -kernel "$vmlinuz" -initrd "$work/initramfs.cpio" \
  -append "console=ttyS0 quiet panic=-1 mitigations=off" \
  -virtfs "local,path=$work/out,mount_tag=out,security_model=none,id=out" \
  </dev/null >"$work/console.log" 2>&1
qemu_rc=$?
set -e
vm_s=$(($(date +%s) - boot_start))
[[ $qemu_rc -eq 124 ]] && echo "kernel_test.sh: the VM did not finish within ${timeout_s} s"

# --- Checks and summary --------------------------------------------------------------------
python3 "$root/scripts/kernel_test_summary.py" --out "$work/out" --summary "$work/summary.json" \
  --accel "$accel" --vm-seconds "$vm_s" --total-seconds "$(($(date +%s) - started))" \
  --qemu-exit "$qemu_rc"
