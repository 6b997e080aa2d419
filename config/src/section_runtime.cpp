// The `runtime` section [DESIGN §4]: set-up of the RT thread and process (docs/realtime.md).

#include <fmt/format.h>

#include <string>
#include <vector>

#include "section.hpp"

namespace teleassist::config::detail {

void load_runtime(MapReader& m, Configuration& c, const LoadContext& /*context*/) {
  RuntimeParameters& r = c.runtime;
  m.get_enum("policy", r.policy, kRtPolicyNames);
  m.get("priority", r.priority, Range::closed(1, 99));
  if (auto node = m.optional("cpu_affinity")) {
    // Whether the CPUs exist is checked when the runtime starts: the file may be written for
    // another machine.
    auto cpus = node->as_ints(Length::between(0, kMaxCpuIndex + 1), Range::closed(0, kMaxCpuIndex));
    if (cpus && check_unique(*node, *cpus, "CPU")) r.cpu_affinity = std::move(*cpus);
  }
  m.get("lock_memory", r.lock_memory);
  m.get("tune_malloc", r.tune_malloc);
  m.get("prefault_stack_kib", r.prefault_stack_kib, Range::closed(0, 65536));
  m.get("prefault_heap_mib", r.prefault_heap_mib, Range::closed(0, 65536));
  m.get("cpu_dma_latency", r.cpu_dma_latency);
}

void write_runtime(const Configuration& c, YamlWriter& w) {
  const RuntimeParameters& r = c.runtime;
  w.value("policy", std::string(to_string(r.policy)), "enforce | warn (--rt-policy overrides)");
  w.value("priority", fmt::format("{}", r.priority), "SCHED_FIFO, [1, 99]");
  w.value("cpu_affinity", flow(r.cpu_affinity, [](int cpu) { return fmt::format("{}", cpu); }),
          "CPU indices, [] = not pinned");
  w.value("lock_memory", boolean(r.lock_memory), "mlockall");
  w.value("tune_malloc", boolean(r.tune_malloc), "no trim, no mmap");
  w.value("prefault_stack_kib", fmt::format("{}", r.prefault_stack_kib), "KiB, [0, 65536]");
  w.value("prefault_heap_mib", fmt::format("{}", r.prefault_heap_mib), "MiB, [0, 65536]");
  w.value("cpu_dma_latency", boolean(r.cpu_dma_latency), "hold /dev/cpu_dma_latency at 0");
}

}  // namespace teleassist::config::detail
