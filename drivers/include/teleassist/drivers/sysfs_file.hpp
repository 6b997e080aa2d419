#pragma once
// Reading the one-line files of /proc and /sys (the link checks here, the kernel checks of
// rt_core/system_checks.cpp). Non-RT.
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>

namespace teleassist::drivers {

// The first line of a small /proc or /sys file, without the newline; nullopt when unreadable.
[[nodiscard]] inline std::optional<std::string> read_first_line(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::string line;
  if (!in || !std::getline(in, line)) return std::nullopt;
  return line;
}

}  // namespace teleassist::drivers
