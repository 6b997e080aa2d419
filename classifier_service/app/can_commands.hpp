#pragma once
// `teleassist can …` subcommands (DESIGN §10, formats in docs/cli.md).

#include <CLI/CLI.hpp>
#include <functional>

namespace teleassist::app {

// Registers `can decode` on `app`; the chosen command's action is stored in `run` and returns
// the process exit code.
void add_can_commands(CLI::App& app, std::function<int()>& run);

}  // namespace teleassist::app
