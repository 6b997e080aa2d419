// The host checks of an RT start (rt_core/system_checks.hpp) on made-up /proc and /sys files
// and limits: each check passes on a commissioned robot PC and fails, naming the fix, on the
// defects a commissioning would find (issue 17: a non-RT kernel, a pinned but not isolated core,
// isolcpus without managed_irq, the powersave governor, missing limits).
#include "teleassist/rt_core/system_checks.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

namespace teleassist::rt_core {
namespace {

namespace fs = std::filesystem;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

class SystemChecks : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() /
            ("teleassist_system_checks_" +
             std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(root_);
    fs::create_directories(root_);
    files_.kernel_realtime = root_ / "realtime";
    files_.kernel_cmdline = root_ / "cmdline";
    files_.cpu_dir = root_ / "cpu";
    files_.cpu_dma_latency = root_ / "cpu_dma_latency";
    // A commissioned robot PC: PREEMPT_RT, CPU 3 of 4 isolated, performance governor.
    write(files_.kernel_realtime, "1\n");
    write(files_.kernel_cmdline,
          "BOOT_IMAGE=/vmlinuz-6.1.0-rt root=/dev/sda1 ro isolcpus=managed_irq,domain,3 "
          "nohz_full=3 rcu_nocbs=3 irqaffinity=0-2 quiet\n");
    for (int cpu = 0; cpu < 4; ++cpu) governor(cpu, "performance");
    runtime_.cpu_affinity = {3};
  }
  void TearDown() override { fs::remove_all(root_); }

  static void write(const fs::path& p, const std::string& text) {
    fs::create_directories(p.parent_path());
    std::ofstream(p) << text;
  }
  void governor(int cpu, const std::string& name) {
    write(files_.cpu_dir / ("cpu" + std::to_string(cpu)) / "cpufreq" / "scaling_governor",
          name + "\n");
  }
  const SystemCheck& kernel_check(const std::string& name) {
    checks_ = check_kernel(runtime_, files_);
    for (const auto& c : checks_) {
      if (c.name == name) return c;
    }
    throw std::logic_error("no check " + name);
  }

  fs::path root_;
  SystemFiles files_;
  config::RuntimeParameters runtime_;
  std::vector<SystemCheck> checks_;
};

TEST_F(SystemChecks, ACommissionedRobotPcPassesTheKernelChecks) {
  const auto checks = check_kernel(runtime_, files_);
  ASSERT_EQ(checks.size(), 3U);
  for (const auto& c : checks)
    EXPECT_EQ(c.verdict, CheckVerdict::pass) << c.name << ": " << c.detail;
  EXPECT_FALSE(any_failed(checks));
}

TEST_F(SystemChecks, ANonRtKernelFailsAndSaysHowToGetOne) {
  fs::remove(files_.kernel_realtime);
  const SystemCheck& c = kernel_check("kernel.preempt_rt");
  EXPECT_EQ(c.verdict, CheckVerdict::fail);
  EXPECT_THAT(c.detail, HasSubstr("not PREEMPT_RT"));
  EXPECT_THAT(c.fix, HasSubstr("linux-image-rt-amd64"));
  EXPECT_TRUE(any_failed(checks_));
  EXPECT_THAT(describe_checks(checks_), HasSubstr("[FAIL] kernel.preempt_rt: this kernel is not "
                                                  "PREEMPT_RT"));
  write(files_.kernel_realtime, "0\n");
  EXPECT_EQ(kernel_check("kernel.preempt_rt").verdict, CheckVerdict::fail);
}

TEST_F(SystemChecks, APinnedCoreThatIsNotIsolatedFails) {
  write(files_.kernel_cmdline, "root=/dev/sda1 ro quiet\n");
  const SystemCheck& c = kernel_check("kernel.isolation");
  EXPECT_EQ(c.verdict, CheckVerdict::fail);
  EXPECT_THAT(c.detail, HasSubstr("CPU 3 of runtime.cpu_affinity not in isolcpus="));
  EXPECT_THAT(c.fix, HasSubstr("isolcpus=managed_irq,domain,3"));
  EXPECT_THAT(c.fix, HasSubstr("irqbalance"));
}

TEST_F(SystemChecks, IsolcpusWithoutManagedIrqFails) {
  write(files_.kernel_cmdline, "isolcpus=3 nohz_full=3\n");
  const SystemCheck& c = kernel_check("kernel.isolation");
  EXPECT_EQ(c.verdict, CheckVerdict::fail);
  EXPECT_THAT(c.detail, HasSubstr("without managed_irq"));
}

TEST_F(SystemChecks, MissingNohzFullIsAWarning) {
  write(files_.kernel_cmdline, "isolcpus=managed_irq,domain,2-3\n");
  const SystemCheck& c = kernel_check("kernel.isolation");
  EXPECT_EQ(c.verdict, CheckVerdict::warn);
  EXPECT_THAT(c.detail, HasSubstr("CPU 3 not in nohz_full="));
}

TEST_F(SystemChecks, AnUnpinnedRtThreadIsAWarning) {
  runtime_.cpu_affinity.clear();
  EXPECT_EQ(kernel_check("kernel.isolation").verdict, CheckVerdict::warn);
}

TEST_F(SystemChecks, AMalformedCpuListOnTheKernelLineFailsNamingTheFile) {
  write(files_.kernel_cmdline, "isolcpus=managed_irq,3-x\n");
  const SystemCheck& c = kernel_check("kernel.isolation");
  EXPECT_EQ(c.verdict, CheckVerdict::fail);
  EXPECT_THAT(c.detail, HasSubstr("cmdline: '3-x'"));
}

TEST_F(SystemChecks, APowersaveGovernorOnTheRtCpuFails) {
  governor(3, "powersave");
  const SystemCheck& c = kernel_check("kernel.governor");
  EXPECT_EQ(c.verdict, CheckVerdict::fail);
  EXPECT_THAT(c.detail, HasSubstr("CPU 3 'powersave'"));
  EXPECT_THAT(c.fix, HasSubstr("cpupower frequency-set -g performance"));
  // Unpinned: every CPU counts.
  governor(3, "performance");
  governor(1, "schedutil");
  runtime_.cpu_affinity.clear();
  EXPECT_THAT(kernel_check("kernel.governor").detail, HasSubstr("CPU 1 'schedutil'"));
}

TEST_F(SystemChecks, NoCpufreqDriverPasses) {
  fs::remove_all(files_.cpu_dir);
  const SystemCheck& c = kernel_check("kernel.governor");
  EXPECT_EQ(c.verdict, CheckVerdict::pass);
  EXPECT_THAT(c.detail, HasSubstr("no cpufreq driver"));
}

TEST(SystemCheckCpuList, TheKernelSyntax) {
  EXPECT_THAT(parse_cpu_list("3"), ElementsAre(3));
  EXPECT_THAT(parse_cpu_list("1,3-5"), ElementsAre(1, 3, 4, 5));
  EXPECT_THROW((void)parse_cpu_list("5-3"), std::invalid_argument);
  EXPECT_THROW((void)parse_cpu_list("a"), std::invalid_argument);
  EXPECT_THROW((void)parse_cpu_list("1,,2"), std::invalid_argument);
}

ProcessLimits service_limits() {
  ProcessLimits l;
  l.rtprio_soft = 99;
  l.memlock_unlimited = true;
  l.cpu_dma_latency_writable = true;
  return l;
}

TEST(SystemCheckLimits, TheShippedUnitsLimitsPass) {
  const auto checks = check_limits(config::RuntimeParameters{}, service_limits());
  ASSERT_EQ(checks.size(), 3U);
  for (const auto& c : checks) EXPECT_EQ(c.verdict, CheckVerdict::pass) << c.name;
}

TEST(SystemCheckLimits, ALoginShellsLimitsFailWithTheUnitSettingsAsTheFix) {
  ProcessLimits l;  // rtprio 0, memlock 8 MiB, no capabilities, no access
  l.memlock_soft_bytes = 8U << 20U;
  const auto checks = check_limits(config::RuntimeParameters{}, l);
  ASSERT_EQ(checks.size(), 3U);
  EXPECT_EQ(checks[0].verdict, CheckVerdict::fail);
  EXPECT_THAT(checks[0].detail, HasSubstr("RLIMIT_RTPRIO 0 < runtime.priority 80"));
  EXPECT_THAT(checks[0].fix, HasSubstr("LimitRTPRIO=99"));
  EXPECT_EQ(checks[1].verdict, CheckVerdict::fail);
  EXPECT_THAT(checks[1].detail, HasSubstr("RLIMIT_MEMLOCK 8192 KiB"));
  EXPECT_THAT(checks[1].fix, HasSubstr("LimitMEMLOCK=infinity"));
  EXPECT_EQ(checks[2].verdict, CheckVerdict::fail);
  EXPECT_THAT(checks[2].fix, HasSubstr("KERNEL==\"cpu_dma_latency\""));
}

TEST(SystemCheckLimits, CapabilitiesStandInForTheLimits) {
  ProcessLimits l;
  l.effective_capabilities = (1ULL << kCapSysNice) | (1ULL << kCapIpcLock);
  const auto checks = check_limits(config::RuntimeParameters{}, l);
  EXPECT_EQ(checks[0].verdict, CheckVerdict::pass);
  EXPECT_THAT(checks[0].detail, HasSubstr("CAP_SYS_NICE"));
  EXPECT_EQ(checks[1].verdict, CheckVerdict::pass);
}

TEST(SystemCheckLimits, SwitchedOffStepsAreWarnings) {
  config::RuntimeParameters r;
  r.lock_memory = false;
  r.cpu_dma_latency = false;
  const auto checks = check_limits(r, ProcessLimits{});
  EXPECT_EQ(checks[1].verdict, CheckVerdict::warn);
  EXPECT_EQ(checks[2].verdict, CheckVerdict::warn);
}

TEST(SystemCheckLimits, EveryPrivilegedSetupStepHasAFix) {
  for (const auto* step : {"sched_fifo", "mlockall", "cpu_dma_latency", "cpu_affinity"}) {
    EXPECT_FALSE(setup_step_fix(step).empty()) << step;
  }
  EXPECT_TRUE(setup_step_fix("no_such_step").empty());
}

}  // namespace
}  // namespace teleassist::rt_core
