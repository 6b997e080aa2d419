// Fuzz target: validating a shared-memory CAN bus header never reads past the segment and
// either accepts a consistent header or throws std::runtime_error naming a field.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "teleassist/drivers/shm_can_layout.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace teleassist::drivers;
  // The input overlays the start of a segment; the declared size is the input size, plus a
  // ring-sized tail so that large declared capacities can be accepted too.
  const std::size_t header = sizeof(shm_can::Header);
  const std::size_t segment = size < header ? size : shm_can::segment_bytes(64);
  std::vector<std::uint64_t> storage((segment + 7) / 8 + 1, 0);
  std::memcpy(storage.data(), data, size < segment ? size : segment);
  try {
    shm_can::validate_header(storage.data(), segment, "shm:fuzz");
    const auto* h = reinterpret_cast<const shm_can::Header*>(storage.data());
    if (h->abi_version != shm_can::kAbiVersion || h->capacity > 64 ||
        (h->capacity & (h->capacity - 1)) != 0 || h->bitrate_bps <= 0) {
      std::abort();
    }
  } catch (const std::runtime_error& e) {
    if (std::strstr(e.what(), "shm:fuzz: bad shared-memory header: ") == nullptr) std::abort();
  }
  return 0;
}
