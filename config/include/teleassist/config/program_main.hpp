#pragma once
// The command-line contract shared by every teleassist program [DESIGN §10]: `--help` exits 0,
// bad arguments exit 2 with CLI11's message, bad input (configuration errors, or
// std::invalid_argument from the program) exits 2 with a message naming the problem, any other
// failure exits 1. Header-only, for programs that link CLI11; never used on the RT path.

#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>
#include <stdexcept>
#include <string_view>

#include "teleassist/config/error.hpp"

namespace teleassist::config {

// Parses argv into `app`, then returns run()'s exit code, mapping exceptions as above.
template <class Run>
int run_program(std::string_view program, CLI::App& app, int argc, char** argv, Run&& run) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  }
  try {
    return run();
  } catch (const ConfigErrors& e) {
    std::cerr << e.what() << '\n';
    return 2;
  } catch (const ConfigError& e) {
    std::cerr << e.what() << '\n';
    return 2;
  } catch (const std::invalid_argument& e) {
    std::cerr << program << ": " << e.what() << '\n';
    return 2;
  } catch (const std::exception& e) {
    std::cerr << program << ": " << e.what() << '\n';
    return 1;
  }
}

}  // namespace teleassist::config
