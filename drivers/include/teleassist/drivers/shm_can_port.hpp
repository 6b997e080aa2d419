#pragma once
// Userspace CAN bus in POSIX shared memory (`shm:NAME`) [DESIGN §5, §8]: the bus between the
// processes of a real-time HIL run (teleassist-hil ↔ teleassist-rt) without kernel CAN. Same
// semantics as VirtualCanBus — broadcast to every other endpoint, kernel filter semantics,
// bounded per-endpoint queues with drop counters, error frames and bus states, the bit-time
// budget — across processes.
//
// Design (docs/can.md): one segment per bus (/dev/shm/NAME, mode 0600) holding a versioned
// header, an endpoint table (PID, generation, heartbeat) and a broadcast ring: senders reserve a
// slot with one fetch_add on the bus sequence (bus order = arbitration order), write it under
// a per-slot sequence word (seqlock), and every receiver reads the ring at its own cursor,
// applying its filters. A receiver that falls behind by more than its RX queue length or the
// ring capacity skips the oldest frames and counts them (rx_dropped, rx_overruns). Nothing ever
// blocks or locks: a sender that dies half-way through a slot is detected by its PID (the
// writing marker, or its `reserving` flag before the marker, names its endpoint) and the slot
// is skipped; the crashed endpoint's table entry is reused by the next process that attaches.
//
// Time is CLOCK_MONOTONIC (shared by every process on the host) unless a test passes another
// CanClock, which then must be the time base of every endpoint of the bus.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "teleassist/drivers/can_clock.hpp"
#include "teleassist/drivers/can_filter.hpp"
#include "teleassist/drivers/can_port.hpp"
#include "teleassist/drivers/virtual_can_bus.hpp"

namespace teleassist::drivers {

namespace shm_can {
struct Header;
struct Slot;
}  // namespace shm_can

struct ShmCanOptions {
  CanBusOptions bus;               // checked against an existing segment
  CanEndpointOptions endpoint;     // this port
  std::size_t ring_frames = 4096;  // broadcast ring capacity (power of two) when creating
  // Skip a slot whose live writer has not finished it for this long (a process stopped in a
  // debugger or by SIGSTOP); a dead writer's slot is skipped at once.
  std::int64_t stall_timeout_ns = 1'000'000'000;
};

struct ShmCanEndpointInfo {
  std::size_t index = 0;
  int pid = 0;
  bool alive = false;
  std::int64_t heartbeat_ns = 0;  // last send/receive of that endpoint
};

class ShmCanPort final : public CanPort {
 public:
  static constexpr std::size_t kMaxEndpoints = 32;

  // Non-RT. Attaches to the bus NAME, creating the segment if it does not exist. Throws
  // std::runtime_error naming the URI: bad name, shm_open/mmap failure (with errno), a bad
  // header (naming the field, its value and the expected one), options that differ from the
  // segment's, or a full endpoint table.
  explicit ShmCanPort(std::string_view name, const ShmCanOptions& options = {},
                      CanClock& clock = monotonic_can_clock());
  ~ShmCanPort() override;
  ShmCanPort(const ShmCanPort&) = delete;
  ShmCanPort& operator=(const ShmCanPort&) = delete;
  ShmCanPort(ShmCanPort&&) = delete;
  ShmCanPort& operator=(ShmCanPort&&) = delete;

  CanIo send(const CanFrame& frame) noexcept override;
  CanIo receive(CanFrame& frame) noexcept override;
  [[nodiscard]] CanBusState state() const noexcept override;
  [[nodiscard]] CanPortCounters counters() const noexcept override { return counters_; }
  [[nodiscard]] bool fd_enabled() const noexcept override;
  [[nodiscard]] std::string_view uri() const noexcept override { return uri_; }
  bool set_filters(std::span<const CanFilter> filters,
                   std::uint32_t error_mask = kCanErrAllClasses) override;

  // RT-safe fault injection on the whole bus: every endpoint (this one included) receives it.
  void inject_error_frame(const CanFrame& frame) noexcept;
  // Sets the bus state for every endpoint and announces it (make_can_state_frame). bus_off
  // makes every send fail and discards frames that were still delayed.
  void set_bus_state(CanBusState state) noexcept;

  // Bus-wide statistics (all endpoints).
  [[nodiscard]] std::int64_t wire_time_ns() const noexcept;
  [[nodiscard]] std::uint64_t bus_tx_delayed() const noexcept;
  [[nodiscard]] std::size_t endpoint_index() const noexcept { return index_; }
  // Non-RT. The endpoint table, with liveness (the endpoint's lock) checked now.
  [[nodiscard]] std::vector<ShmCanEndpointInfo> endpoints() const;
  // Frames this endpoint abandoned because a newer lap of the ring had claimed their slot (the
  // sender stalled for a whole lap between reserving and writing; send() returned busy).
  [[nodiscard]] std::uint64_t tx_lapped() const noexcept { return tx_lapped_; }
  // SIGBUS faults absorbed because another process truncated the segment (ipc::guard_mapping);
  // > 0: this endpoint is cut off from the bus (its drives go stale, a safe stop follows).
  [[nodiscard]] std::uint64_t segment_faults() const noexcept;

  // Non-RT. Removes the segment name (attached processes keep their mapping). False if absent.
  static bool remove(std::string_view name);

 private:
  // False when the slot had been claimed by a newer lap (the frame is abandoned).
  bool publish(const CanFrame& frame, std::uint64_t meta, std::int64_t visible_ns,
               std::int64_t now) noexcept;
  bool writer_dead(std::uint64_t marker) const noexcept;
  bool live_reserver() const noexcept;
  bool endpoint_alive(std::size_t index) const noexcept;

  std::string uri_;
  std::string name_;
  ShmCanOptions options_;
  CanClock* clock_;
  int fd_ = -1;  // kept open: it holds this endpoint's liveness lock
  void* map_ = nullptr;
  std::size_t map_bytes_ = 0;
  int guard_slot_ = -1;  // ipc::guard_mapping
  std::uint64_t tx_lapped_ = 0;
  shm_can::Header* header_ = nullptr;
  shm_can::Slot* slots_ = nullptr;
  std::uint64_t mask_ = 0;
  std::size_t index_ = 0;
  std::uint64_t cursor_ = 0;
  std::int64_t stall_since_ns_ = -1;
  CanFilterSet filters_;
  std::vector<std::int64_t> own_delayed_;  // ring of visible times of own delayed frames
  std::size_t own_head_ = 0;
  std::size_t own_count_ = 0;
  CanBusState decoded_ = CanBusState::error_active;
  CanPortCounters counters_;
};

// Shared-memory layout (public for the header fuzz target and crash tests).
namespace shm_can {
inline constexpr std::uint64_t kMagic = 0x5355424E41434154ULL;  // "TACANBUS" little-endian
inline constexpr std::uint32_t kAbiVersion = 2;  // 2: endpoint generation in the writing mark
// Checks a mapped segment header; throws std::runtime_error "URI: bad shared-memory header:
// FIELD is X, expected Y". `size` is the segment size in bytes.
void validate_header(const void* segment, std::size_t size, std::string_view uri);
// Bytes of a segment with `ring_frames` slots.
[[nodiscard]] std::size_t segment_bytes(std::size_t ring_frames) noexcept;
}  // namespace shm_can

}  // namespace teleassist::drivers
