#pragma once
// Real-time runtime set-up of teleassist-rt [DESIGN §4]: scheduling, CPU affinity, memory
// locking and prefaulting, CPU DMA latency. The period is 1 / scenario.sample_rate_hz. Plain
// data; ranges are checked by the `runtime` section of the loader (section_runtime.cpp) and
// listed in docs/configuration.md. What each step does: docs/realtime.md.

#include <string_view>
#include <vector>

#include "teleassist/config/enum_names.hpp"

namespace teleassist::config {

// enforce: refuse to start when a set-up step fails; warn: start and report what is missing.
// The command line (--rt-policy) overrides the file.
enum class RtPolicy { enforce, warn };
inline constexpr EnumName<RtPolicy> kRtPolicyNames[] = {
    {RtPolicy::enforce, "enforce"},
    {RtPolicy::warn, "warn"},
};

inline constexpr int kMaxCpuIndex = 4095;

struct RuntimeParameters {
  RtPolicy policy = RtPolicy::warn;
  int priority = 80;              // SCHED_FIFO priority of the RT thread; [1, 99]
  std::vector<int> cpu_affinity;  // CPUs the RT thread may run on; empty = not pinned; [0, 4095]
  bool lock_memory = true;        // mlockall(MCL_CURRENT | MCL_FUTURE)
  bool tune_malloc = true;        // mallopt: no trimming, no mmap (freed memory stays mapped)
  int prefault_stack_kib = 256;   // RT thread stack touched before the loop; [0, 65536]
  int prefault_heap_mib = 32;     // heap allocated, touched and freed at set-up; [0, 65536]
  bool cpu_dma_latency = true;    // hold /dev/cpu_dma_latency at 0 µs while running
  friend bool operator==(const RuntimeParameters&, const RuntimeParameters&) = default;
};

[[nodiscard]] constexpr std::string_view to_string(RtPolicy v) noexcept {
  return enum_name<RtPolicy>(kRtPolicyNames, v);
}

}  // namespace teleassist::config
