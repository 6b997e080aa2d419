// `teleassist check-config CONFIG`: validate a configuration and print it with every default
// filled in (docs/cli.md).

#include "teleassist/config/check_config.hpp"

#include <iostream>
#include <memory>
#include <string>

#include "commands.hpp"

namespace teleassist::app {

void add_check_config_command(CLI::App& app, std::function<int()>& run) {
  auto config_file = std::make_shared<std::string>();
  auto* check = app.add_subcommand(
      "check-config", "Validate a configuration file and print it with every default filled in");
  check->add_option("CONFIG", *config_file, "configuration file (YAML)")->required();
  check->callback([&run, config_file] {
    run = [config_file] { return config::check_config_main(*config_file, std::cout, std::cerr); };
  });
}

}  // namespace teleassist::app
