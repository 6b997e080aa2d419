#pragma once
// `teleassist simulate` (DESIGN §10, docs/simulation.md, docs/cli.md).

#include <CLI/CLI.hpp>
#include <functional>

namespace teleassist::app {

// Registers `simulate` on `app`; the command's action is stored in `run` and returns the exit
// code.
void add_simulate_command(CLI::App& app, std::function<int()>& run);

}  // namespace teleassist::app
