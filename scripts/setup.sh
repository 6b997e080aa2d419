#!/usr/bin/env bash
# Installs every Debian package that teleassist's build, tests and benchmarks need.
# Idempotent: packages already present are left alone; safe to run any number of times.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev libyaml-cpp-dev libfmt-dev libcli11-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libghmm-dev
  rt-tests
  tmux                                                  # test/tools/console_tmux_test.sh
  can-utils
  cyclonedds-dev cyclonedds-tools
  iceoryx libiceoryx-posh-dev libiceoryx-binding-c-dev   # bench_ipc only; optional in CMake
  clang-format clang-tidy
  python3 python3-matplotlib
  graphviz                                              # scripts/render_docs.sh (docs pictures)
  # scripts/kernel_test.sh (the PREEMPT_RT VM; the kernel package itself is fetched with
  # apt-get download and cached under build/) and scripts/netns_test.sh:
  qemu-system-x86 busybox-static cpio kmod xz-utils zstd iproute2
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]} == 0)); then
  echo "setup.sh: all ${#packages[@]} packages already installed"
  exit 0
fi

sudo_cmd=()
if [[ $(id -u) -ne 0 ]]; then sudo_cmd=(sudo); fi
echo "setup.sh: installing ${missing[*]}"
"${sudo_cmd[@]}" apt-get update -qq
DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
