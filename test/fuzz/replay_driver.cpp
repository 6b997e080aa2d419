// Runs a libFuzzer target without libFuzzer (GCC builds, CI): every file of the corpus
// directories given on the command line, then `--mutations N` deterministic mutations of each
// (byte flips, insertions, deletions, truncations, splices of two inputs). A crash or abort
// fails the test; the input that caused it is written to ./fuzz-crash-input by a signal
// handler (writing it before every run made the replay I/O-bound).
#include <fcntl.h>
#include <unistd.h>

#include <csignal>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {
const std::string* g_current_input = nullptr;

// Async-signal-safe: open/write/close only, then the default action (core, non-zero exit).
extern "C" void write_crash_input(int signal_number) {
  if (g_current_input != nullptr) {
    const int fd = ::open("fuzz-crash-input", O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      const ssize_t written = ::write(fd, g_current_input->data(), g_current_input->size());
      static_cast<void>(written);
      ::close(fd);
    }
  }
  std::signal(signal_number, SIG_DFL);
  std::raise(signal_number);
}

void run(const std::string& input) {
  g_current_input = &input;
  LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(input.data()), input.size());
}

std::string mutate(const std::string& a, const std::string& b, std::mt19937_64& rng) {
  std::string s = a;
  const int edits = 1 + static_cast<int>(rng() % 4);
  for (int e = 0; e < edits; ++e) {
    const std::size_t pos = s.empty() ? 0 : rng() % s.size();
    switch (rng() % 6) {
      case 0:
        if (!s.empty()) s[pos] = static_cast<char>(rng() & 0xFF);
        break;
      case 1:
        s.insert(pos, 1, "0123456789-.e:[]{},# \n"[rng() % 22]);
        break;
      case 2:
        if (!s.empty()) s.erase(pos, 1 + rng() % 8);
        break;
      case 3:
        s.resize(pos);
        break;
      case 4:
        if (!b.empty()) s.insert(pos, b.substr(rng() % b.size(), 1 + rng() % 32));
        break;
      default:
        if (!s.empty()) s[pos] = static_cast<char>(s[pos] ^ (1 << (rng() % 8)));
        break;
    }
  }
  return s;
}
}  // namespace

int main(int argc, char** argv) {
  long mutations = 0;
  std::vector<std::string> inputs;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--mutations" && i + 1 < argc) {
      mutations = std::stol(argv[++i]);
      continue;
    }
    for (const auto& entry : std::filesystem::directory_iterator(arg)) {
      std::ifstream in(entry.path(), std::ios::binary);
      inputs.emplace_back(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
  }
  if (inputs.empty()) {
    std::cerr << "replay_driver: no corpus inputs\n";
    return 2;
  }
  for (const int signal_number : {SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL}) {
    std::signal(signal_number, write_crash_input);
  }
  std::mt19937_64 rng(12345);
  long runs = 0;
  for (const auto& input : inputs) {
    run(input);
    ++runs;
    for (long m = 0; m < mutations; ++m) {
      run(mutate(input, inputs[rng() % inputs.size()], rng));
      ++runs;
    }
  }
  std::remove("fuzz-crash-input");
  std::cout << "replayed " << runs << " inputs (" << inputs.size() << " corpus files)\n";
  return 0;
}
