#pragma once
// `teleassist report`: the evaluation report of recorded trials (DESIGN §3.6, §10;
// docs/cli.md, docs/evaluation.md).

#include <CLI/CLI.hpp>
#include <functional>

namespace teleassist::app {

// Registers `report` on `app`; the command's action is stored in `run` and returns the exit
// code.
void add_report_command(CLI::App& app, std::function<int()>& run);

}  // namespace teleassist::app
