// Fuzz target: the candump log reader either reports a CandumpError with a line number or
// returns records that survive a write/read round trip unchanged.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <string>

#include "teleassist/drivers/candump.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace teleassist::drivers;
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::istringstream in(text);
  CandumpReader reader(in, "fuzz.log");
  CandumpRecord r;
  try {
    while (reader.next(r)) {
      const std::size_t max = r.frame.fd() ? kCanMaxFdData : kCanMaxClassicData;
      if (r.frame.length > max || r.interface.empty() || r.interface.size() > 15) std::abort();
      const std::string line = to_candump_line(r.frame, r.timestamp_ns, r.interface);
      CandumpRecord again;
      std::string why;
      if (!parse_candump_line(line, again, why)) std::abort();
      if (again.frame.id != r.frame.id || again.frame.length != r.frame.length ||
          again.frame.flags != r.frame.flags || again.timestamp_ns != r.timestamp_ns ||
          again.interface != r.interface ||
          std::memcmp(again.frame.data.data(), r.frame.data.data(), r.frame.length) != 0) {
        std::abort();
      }
    }
  } catch (const CandumpError& e) {
    if (e.line() == 0 || e.line() > reader.line()) std::abort();
  }
  return 0;
}
