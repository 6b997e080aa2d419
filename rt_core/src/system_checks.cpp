// The host's readiness for the RT loop (system_checks.hpp): kernel, limits, capabilities.

#include "teleassist/rt_core/system_checks.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "teleassist/drivers/sysfs_file.hpp"

namespace teleassist::rt_core {

namespace fs = std::filesystem;

std::string_view to_string(CheckVerdict v) noexcept {
  switch (v) {
    case CheckVerdict::pass:
      return "ok";
    case CheckVerdict::warn:
      return "warn";
    case CheckVerdict::fail:
      return "FAIL";
  }
  return "?";
}

std::string describe_checks(const std::vector<SystemCheck>& checks) {
  std::string out;
  for (const auto& c : checks) {
    out += fmt::format("[{:^4}] {}: {}\n", to_string(c.verdict), c.name, c.detail);
    if (c.verdict != CheckVerdict::pass && !c.fix.empty()) out += "       fix: " + c.fix + "\n";
  }
  return out;
}

bool any_failed(const std::vector<SystemCheck>& checks) noexcept {
  return std::any_of(checks.begin(), checks.end(),
                     [](const SystemCheck& c) { return c.verdict == CheckVerdict::fail; });
}

namespace {

using drivers::read_first_line;

int parse_cpu(std::string_view text, std::string_view list) {
  int cpu = -1;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), cpu);
  if (ec != std::errc{} || end != text.data() + text.size() || cpu < 0) {
    throw std::invalid_argument(
        fmt::format("'{}': expected a CPU list such as 1,3-5, got '{}' in it", list, text));
  }
  return cpu;
}

std::string cpu_list_text(const std::vector<int>& cpus) {
  return fmt::format("{}", fmt::join(cpus, ","));
}

// The value of `key=` on the kernel command line; nullopt when absent.
std::optional<std::string> kernel_parameter(const std::string& cmdline, std::string_view key) {
  std::istringstream words(cmdline);
  std::string word;
  std::optional<std::string> value;
  while (words >> word) {
    if (word.size() > key.size() && word.compare(0, key.size(), key) == 0 &&
        word[key.size()] == '=') {
      value = word.substr(key.size() + 1);  // the last one counts, as in the kernel
    }
  }
  return value;
}

bool contains(const std::vector<int>& cpus, int cpu) {
  return std::find(cpus.begin(), cpus.end(), cpu) != cpus.end();
}

constexpr std::string_view kIsolationFix =
    "isolate the RT core on the kernel line, e.g. for CPU 3 of 4: isolcpus=managed_irq,domain,3 "
    "nohz_full=3 rcu_nocbs=3 irqaffinity=0-2 (GRUB_CMDLINE_LINUX in /etc/default/grub, then "
    "update-grub and reboot), disable irqbalance, and keep runtime.cpu_affinity: [3] "
    "(docs/deploy.md \"CPU isolation\")";

SystemCheck check_preempt_rt(const SystemFiles& files) {
  SystemCheck c{"kernel.preempt_rt", CheckVerdict::pass, "", ""};
  const auto realtime = read_first_line(files.kernel_realtime);
  if (realtime && *realtime == "1") {
    c.detail = fmt::format("PREEMPT_RT kernel ({} is 1)", files.kernel_realtime.string());
    return c;
  }
  c.verdict = CheckVerdict::fail;
  c.detail = realtime ? fmt::format("this kernel is not PREEMPT_RT ({} is '{}')",
                                    files.kernel_realtime.string(), *realtime)
                      : fmt::format("this kernel is not PREEMPT_RT ({} does not exist)",
                                    files.kernel_realtime.string());
  c.fix =
      "boot a PREEMPT_RT kernel: on Debian apt install linux-image-rt-amd64, select it in GRUB "
      "and reboot; uname -v then says PREEMPT_RT";
  return c;
}

SystemCheck check_isolation(const config::RuntimeParameters& runtime, const SystemFiles& files) {
  SystemCheck c{"kernel.isolation", CheckVerdict::pass, "", std::string(kIsolationFix)};
  if (runtime.cpu_affinity.empty()) {
    c.verdict = CheckVerdict::warn;
    c.detail =
        "runtime.cpu_affinity is empty: the RT thread is not pinned and shares its CPUs with "
        "every other thread";
    return c;
  }
  const auto cmdline = read_first_line(files.kernel_cmdline);
  if (!cmdline) {
    c.verdict = CheckVerdict::fail;
    c.detail = fmt::format("cannot read {}", files.kernel_cmdline.string());
    return c;
  }
  std::vector<int> isolated;
  std::vector<int> nohz_full;
  bool managed_irq = false;
  std::vector<std::string> problems;
  if (const auto isolcpus = kernel_parameter(*cmdline, "isolcpus")) {
    // isolcpus=[flag,...,]cpu-list; flags are nohz, domain, managed_irq.
    std::string cpus;
    std::istringstream items(*isolcpus);
    for (std::string item; std::getline(items, item, ',');) {
      if (!item.empty() && (item[0] < '0' || item[0] > '9')) {
        managed_irq = managed_irq || item == "managed_irq";
      } else {
        cpus += (cpus.empty() ? "" : ",") + item;
      }
    }
    isolated = parse_cpu_list(cpus);
  }
  if (const auto nohz = kernel_parameter(*cmdline, "nohz_full")) nohz_full = parse_cpu_list(*nohz);
  std::vector<int> not_isolated;
  std::vector<int> not_nohz;
  for (const int cpu : runtime.cpu_affinity) {
    if (!contains(isolated, cpu)) not_isolated.push_back(cpu);
    if (!contains(nohz_full, cpu)) not_nohz.push_back(cpu);
  }
  if (!not_isolated.empty()) {
    c.verdict = CheckVerdict::fail;
    problems.push_back(fmt::format("CPU {} of runtime.cpu_affinity not in isolcpus=",
                                   cpu_list_text(not_isolated)));
  } else if (!managed_irq) {
    c.verdict = CheckVerdict::fail;
    problems.emplace_back(
        "isolcpus= without managed_irq: the kernel still routes managed device interrupts "
        "(NVMe, network queues) to the RT core");
  }
  if (!not_nohz.empty()) {
    if (c.verdict == CheckVerdict::pass) c.verdict = CheckVerdict::warn;
    problems.push_back(
        fmt::format("CPU {} not in nohz_full= (the scheduler tick interrupts the "
                    "loop every few ms)",
                    cpu_list_text(not_nohz)));
  }
  if (problems.empty()) {
    c.detail = fmt::format("CPU {} isolated (isolcpus with managed_irq, nohz_full)",
                           cpu_list_text(runtime.cpu_affinity));
    c.fix.clear();
  } else {
    c.detail = fmt::format("{}", fmt::join(problems, "; "));
  }
  return c;
}

SystemCheck check_governor(const config::RuntimeParameters& runtime, const SystemFiles& files) {
  SystemCheck c{"kernel.governor", CheckVerdict::pass, "", ""};
  std::vector<int> cpus = runtime.cpu_affinity;
  if (cpus.empty()) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(files.cpu_dir, ec)) {
      const std::string name = e.path().filename().string();
      if (name.size() > 3 && name.compare(0, 3, "cpu") == 0 &&
          std::all_of(name.begin() + 3, name.end(),
                      [](char ch) { return ch >= '0' && ch <= '9'; })) {
        cpus.push_back(std::stoi(name.substr(3)));
      }
    }
    std::sort(cpus.begin(), cpus.end());
  }
  std::vector<std::string> slow;
  int scaled = 0;
  for (const int cpu : cpus) {
    const auto governor =
        read_first_line(files.cpu_dir / fmt::format("cpu{}", cpu) / "cpufreq" / "scaling_governor");
    if (!governor) continue;
    ++scaled;
    if (*governor != "performance") slow.push_back(fmt::format("CPU {} '{}'", cpu, *governor));
  }
  if (!slow.empty()) {
    c.verdict = CheckVerdict::fail;
    c.detail = fmt::format("cpufreq governor not performance: {}", fmt::join(slow, ", "));
    c.fix =
        "cpupower frequency-set -g performance (package linux-cpupower; a systemd unit at boot), "
        "or cpufreq.default_governor=performance on the kernel line; and in the BIOS: fixed "
        "frequency, no deep C-states";
  } else if (scaled == 0) {
    c.detail =
        "no cpufreq driver: the OS does not scale the frequency (the BIOS should fix it and "
        "disable deep C-states)";
  } else {
    c.detail = fmt::format("performance on {} CPU(s)", scaled);
  }
  return c;
}

bool has_capability(const ProcessLimits& l, int cap) {
  return ((l.effective_capabilities >> static_cast<unsigned>(cap)) & 1U) != 0;
}

}  // namespace

std::vector<int> parse_cpu_list(std::string_view list) {
  std::vector<int> cpus;
  std::size_t b = 0;
  while (b < list.size()) {
    std::size_t e = list.find(',', b);
    if (e == std::string_view::npos) e = list.size();
    const std::string_view item = list.substr(b, e - b);
    const std::size_t dash = item.find('-');
    if (dash == std::string_view::npos) {
      cpus.push_back(parse_cpu(item, list));
    } else {
      const int first = parse_cpu(item.substr(0, dash), list);
      const int last = parse_cpu(item.substr(dash + 1), list);
      if (last < first)
        throw std::invalid_argument(fmt::format("'{}': range {} is empty", list, item));
      for (int cpu = first; cpu <= last; ++cpu) cpus.push_back(cpu);
    }
    b = e + 1;
  }
  return cpus;
}

std::vector<SystemCheck> check_kernel(const config::RuntimeParameters& runtime,
                                      const SystemFiles& files) {
  std::vector<SystemCheck> checks{check_preempt_rt(files)};
  try {
    checks.push_back(check_isolation(runtime, files));
  } catch (const std::invalid_argument& e) {
    checks.push_back({"kernel.isolation", CheckVerdict::fail,
                      fmt::format("{}: {}", files.kernel_cmdline.string(), e.what()),
                      std::string(kIsolationFix)});
  }
  checks.push_back(check_governor(runtime, files));
  return checks;
}

ProcessLimits read_process_limits(const SystemFiles& files) {
  ProcessLimits l;
  rlimit r{};
  if (::getrlimit(RLIMIT_RTPRIO, &r) == 0) {
    l.rtprio_soft = r.rlim_cur == RLIM_INFINITY ? 99 : static_cast<std::uint64_t>(r.rlim_cur);
  }
  if (::getrlimit(RLIMIT_MEMLOCK, &r) == 0) {
    l.memlock_unlimited = r.rlim_cur == RLIM_INFINITY;
    l.memlock_soft_bytes = static_cast<std::uint64_t>(r.rlim_cur);
  }
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);) {
    if (line.rfind("CapEff:", 0) == 0) {
      l.effective_capabilities = std::stoull(line.substr(7), nullptr, 16);
    }
  }
  l.cpu_dma_latency_writable = ::access(files.cpu_dma_latency.c_str(), W_OK) == 0;
  return l;
}

std::vector<SystemCheck> check_limits(const config::RuntimeParameters& runtime,
                                      const ProcessLimits& limits) {
  std::vector<SystemCheck> checks;
  SystemCheck rtprio{"limits.rtprio", CheckVerdict::pass, "", ""};
  if (limits.rtprio_soft >= static_cast<std::uint64_t>(runtime.priority)) {
    rtprio.detail =
        fmt::format("RLIMIT_RTPRIO {} ≥ runtime.priority {}", limits.rtprio_soft, runtime.priority);
  } else if (has_capability(limits, kCapSysNice)) {
    rtprio.detail = fmt::format("CAP_SYS_NICE (RLIMIT_RTPRIO is {})", limits.rtprio_soft);
  } else {
    rtprio.verdict = CheckVerdict::fail;
    rtprio.detail = fmt::format(
        "RLIMIT_RTPRIO {} < runtime.priority {} and no CAP_SYS_NICE: SCHED_FIFO will fail",
        limits.rtprio_soft, runtime.priority);
    rtprio.fix = std::string(setup_step_fix("sched_fifo"));
  }
  checks.push_back(rtprio);

  SystemCheck memlock{"limits.memlock", CheckVerdict::pass, "", ""};
  if (!runtime.lock_memory) {
    memlock.verdict = CheckVerdict::warn;
    memlock.detail = "runtime.lock_memory is false: a page fault can stall the loop";
    memlock.fix = "runtime.lock_memory: true";
  } else if (limits.memlock_unlimited) {
    memlock.detail = "RLIMIT_MEMLOCK unlimited";
  } else if (has_capability(limits, kCapIpcLock)) {
    memlock.detail = "CAP_IPC_LOCK";
  } else {
    memlock.verdict = CheckVerdict::fail;
    memlock.detail = fmt::format(
        "RLIMIT_MEMLOCK {} KiB and no CAP_IPC_LOCK: mlockall(MCL_CURRENT | MCL_FUTURE) will fail",
        limits.memlock_soft_bytes / 1024);
    memlock.fix = std::string(setup_step_fix("mlockall"));
  }
  checks.push_back(memlock);

  SystemCheck dma{"limits.cpu_dma_latency", CheckVerdict::pass, "", ""};
  if (!runtime.cpu_dma_latency) {
    dma.verdict = CheckVerdict::warn;
    dma.detail = "runtime.cpu_dma_latency is false: deep C-states may add exit latency";
    dma.fix = "runtime.cpu_dma_latency: true";
  } else if (limits.cpu_dma_latency_writable) {
    dma.detail = "/dev/cpu_dma_latency writable";
  } else {
    dma.verdict = CheckVerdict::fail;
    dma.detail = "/dev/cpu_dma_latency is not writable for this user";
    dma.fix = std::string(setup_step_fix("cpu_dma_latency"));
  }
  checks.push_back(dma);
  return checks;
}

std::string_view setup_step_fix(std::string_view step) noexcept {
  if (step == "sched_fifo") {
    return "LimitRTPRIO=99 in the unit (the shipped teleassist-rt.service has it); for a shell, "
           "'teleassist - rtprio 99' in /etc/security/limits.d/teleassist.conf and log in again";
  }
  if (step == "mlockall") {
    return "LimitMEMLOCK=infinity in the unit (the shipped teleassist-rt.service has it); for a "
           "shell, 'teleassist - memlock unlimited' in /etc/security/limits.d/teleassist.conf";
  }
  if (step == "cpu_dma_latency") {
    return "let the service user write it: a udev rule KERNEL==\"cpu_dma_latency\", "
           "GROUP=\"teleassist\", MODE=\"0660\" in /etc/udev/rules.d/90-teleassist.rules, then "
           "udevadm trigger (docs/deploy.md)";
  }
  if (step == "cpu_affinity") {
    return "runtime.cpu_affinity must name CPUs that exist (nproc) and are isolated "
           "(docs/deploy.md \"CPU isolation\")";
  }
  if (step == "heap_prefault" || step == "rt_thread_heap_prefault" || step == "stack_prefault") {
    return "lower runtime.prefault_heap_mib / prefault_stack_kib, or free memory";
  }
  return {};
}

}  // namespace teleassist::rt_core
