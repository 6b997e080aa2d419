#pragma once
// `teleassist eval`: lock-step trials (classical, correction, unassisted) and their evaluation
// report (DESIGN §3.6, §10; docs/cli.md, docs/evaluation.md).

#include <CLI/CLI.hpp>
#include <functional>

namespace teleassist::app {

// Registers `eval` on `app`; the command's action is stored in `run` and returns the exit code.
void add_eval_command(CLI::App& app, std::function<int()>& run);

}  // namespace teleassist::app
