// `teleassist preflight --config C`: is this machine ready to run the configured robot? Checks
// the kernel, the limits and capabilities of this process, the CAN interfaces, shared memory,
// DDS and the deadman requirement, and prints each failure with its fix (docs/cli.md,
// docs/deploy.md "Commissioning checklist"). Exit 0: no failure (warnings allowed), 1: a check
// failed, 2: bad input.

#include <fmt/format.h>

#include <iostream>
#include <memory>
#include <string>

#include "commands.hpp"
#include "preflight_checks.hpp"
#include "teleassist/config/loader.hpp"
#include "teleassist/rt_core/system_checks.hpp"

namespace teleassist::app {

namespace {

int run_preflight(const std::string& config_file) {
  const auto config = config::load_configuration(config_file);
  std::vector<rt_core::SystemCheck> checks = rt_core::check_kernel(config.runtime);
  auto add = [&checks](std::vector<rt_core::SystemCheck> more) {
    checks.insert(checks.end(), more.begin(), more.end());
  };
  add(rt_core::check_limits(config.runtime, rt_core::read_process_limits()));
  add(check_can(config.can, ip_link_json));
  add(check_shm(config.ipc, "/dev/shm"));
  add(check_dds(config.ipc.dds));
  add(check_deadman(config.safety));

  std::cout << "teleassist preflight: " << config_file << '\n' << rt_core::describe_checks(checks);
  std::size_t failed = 0;
  std::size_t warned = 0;
  for (const auto& c : checks) {
    failed += c.verdict == rt_core::CheckVerdict::fail ? 1 : 0;
    warned += c.verdict == rt_core::CheckVerdict::warn ? 1 : 0;
  }
  std::cout << fmt::format("{} checks: {} failed, {} warnings — {}\n", checks.size(), failed,
                           warned, failed == 0 ? "GO" : "NO-GO");
  return failed == 0 ? 0 : 1;
}

}  // namespace

void add_preflight_command(CLI::App& app, std::function<int()>& run) {
  auto config_file = std::make_shared<std::string>();
  auto* preflight = app.add_subcommand(
      "preflight",
      "Check that this machine can run the configuration's robot: PREEMPT_RT kernel, CPU\n"
      "isolation, governor, RT limits and capabilities of this user, CAN interfaces (up,\n"
      "type, bitrate, error state), /dev/shm, DDS domain and profile, the deadman. Prints\n"
      "each failure with its fix; exit 1 when a check fails. Run it as the service user with\n"
      "the unit's limits (docs/deploy.md)");
  preflight->add_option("--config", *config_file, "configuration file (YAML)")->required();
  preflight->callback(
      [&run, config_file] { run = [config_file] { return run_preflight(*config_file); }; });
}

}  // namespace teleassist::app
