#pragma once
// The host's readiness for the RT loop, checked before it starts: the kernel (PREEMPT_RT, CPU
// isolation of runtime.cpu_affinity, the cpufreq governor) and the process's limits and
// capabilities (RLIMIT_RTPRIO/CAP_SYS_NICE, RLIMIT_MEMLOCK/CAP_IPC_LOCK, /dev/cpu_dma_latency).
// `teleassist-rt --rt-policy enforce` refuses to start on a failed kernel check; `teleassist
// preflight` prints every check with its fix (docs/deploy.md "Commissioning checklist").
// The /proc and /sys files are parameters, so the checks are tested on made-up files. Non-RT.

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "teleassist/config/runtime.hpp"

namespace teleassist::rt_core {

enum class CheckVerdict : std::uint8_t { pass, warn, fail };
[[nodiscard]] std::string_view to_string(CheckVerdict v) noexcept;  // "ok", "warn", "FAIL"

struct SystemCheck {
  std::string name;  // "kernel.preempt_rt", "limits.rtprio", ...
  CheckVerdict verdict = CheckVerdict::fail;
  std::string detail;  // what was found
  std::string fix;     // what to do (empty on pass)
};

// "[FAIL] kernel.preempt_rt: ...\n       fix: ...\n" for each check.
[[nodiscard]] std::string describe_checks(const std::vector<SystemCheck>& checks);
[[nodiscard]] bool any_failed(const std::vector<SystemCheck>& checks) noexcept;

// Where the kernel's state is read; the defaults are the live system's.
struct SystemFiles {
  std::filesystem::path kernel_realtime = "/sys/kernel/realtime";  // "1" on PREEMPT_RT
  std::filesystem::path kernel_cmdline = "/proc/cmdline";
  std::filesystem::path cpu_dir = "/sys/devices/system/cpu";  // cpuN/cpufreq/scaling_governor
  std::filesystem::path cpu_dma_latency = "/dev/cpu_dma_latency";
};

// The CPU list syntax of the kernel command line ("1,3-5"); throws std::invalid_argument.
[[nodiscard]] std::vector<int> parse_cpu_list(std::string_view list);

// kernel.preempt_rt, kernel.isolation (isolcpus= with managed_irq and nohz_full= covering
// runtime.cpu_affinity), kernel.governor (performance on the RT CPUs).
[[nodiscard]] std::vector<SystemCheck> check_kernel(const config::RuntimeParameters& runtime,
                                                    const SystemFiles& files = {});

// The process's limits and capabilities, as getrlimit() and /proc/self/status CapEff give them.
struct ProcessLimits {
  std::uint64_t rtprio_soft = 0;   // RLIMIT_RTPRIO
  bool memlock_unlimited = false;  // RLIMIT_MEMLOCK is RLIM_INFINITY
  std::uint64_t memlock_soft_bytes = 0;
  std::uint64_t effective_capabilities = 0;  // bit n = capability n (linux/capability.h)
  bool cpu_dma_latency_writable = false;
};
inline constexpr int kCapIpcLock = 14;  // linux/capability.h
inline constexpr int kCapSysNice = 23;
[[nodiscard]] ProcessLimits read_process_limits(const SystemFiles& files = {});

// limits.rtprio, limits.memlock, limits.cpu_dma_latency for the runtime section.
[[nodiscard]] std::vector<SystemCheck> check_limits(const config::RuntimeParameters& runtime,
                                                    const ProcessLimits& limits);

// The fix of a failed RT set-up step (RtSetupStep::step of rt_runtime.hpp); empty if none known.
[[nodiscard]] std::string_view setup_step_fix(std::string_view step) noexcept;

}  // namespace teleassist::rt_core
