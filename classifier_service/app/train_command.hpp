#pragma once
// `teleassist train` (DESIGN §10, docs/cli.md, docs/training.md).

#include <CLI/CLI.hpp>
#include <functional>

namespace teleassist::app {

// Registers `train` on `app`; the command's action is stored in `run` and returns the exit code.
void add_train_command(CLI::App& app, std::function<int()>& run);

}  // namespace teleassist::app
