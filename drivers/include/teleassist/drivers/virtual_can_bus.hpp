#pragma once
// In-process userspace CAN bus (`mem:NAME`) [DESIGN §5, §8]: what the lock-step simulation and
// unit tests run on. Every endpoint (a VirtualCanPort) receives every frame the others send —
// not its own unless CanEndpointOptions::receive_own (the kernel's CAN_RAW_RECV_OWN_MSGS) —
// through its CanFilterSet into a bounded RX queue (a full queue drops the new frame and counts
// it, like a full socket buffer). A bit-time budget (can_bit_timing.hpp) delays what does not
// fit into a budget period; an endpoint with tx_queue_frames frames still delayed gets `busy`.
// Faults: inject_error_frame(), inject_frame(), set_state() (bus-off: sends fail with bus_off,
// frames still waiting on the wire are discarded, like a controller's TX queue on bus-off).
//
// Time comes from a CanClock: the real CLOCK_MONOTONIC or a ManualCanClock (simulation).
// Threading: a bus and its ports are used from one thread (the lock-step loop); the
// multi-process, multi-thread bus is ShmCanPort. Ports are RT-safe: no allocation after
// open_port(), no locks, no system calls (with a ManualCanClock).

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "teleassist/drivers/can_clock.hpp"
#include "teleassist/drivers/can_filter.hpp"
#include "teleassist/drivers/can_frame.hpp"
#include "teleassist/drivers/can_port.hpp"

namespace teleassist::drivers {

struct CanBusOptions {
  std::int64_t bitrate_bps = 1'000'000;       // nominal bit rate
  std::int64_t data_bitrate_bps = 0;          // CAN FD data phase; 0 = classic CAN only
  std::int64_t budget_period_ns = 1'000'000;  // bit-time budget period; 0 = no budget
  std::size_t rx_queue_frames = 256;          // per endpoint
  std::size_t tx_queue_frames = 64;           // per endpoint: delayed frames before send() is busy
};

struct CanEndpointOptions {
  bool receive_own = false;  // also receive the frames this endpoint sent
};

class VirtualCanPort;

class VirtualCanBus {
 public:
  static constexpr std::size_t kMaxEndpoints = 32;

  // Non-RT. Throws std::invalid_argument for a bad option (bitrate ≤ 0, zero queue length).
  explicit VirtualCanBus(std::string name, CanBusOptions options = {},
                         CanClock& clock = monotonic_can_clock());
  ~VirtualCanBus();
  VirtualCanBus(const VirtualCanBus&) = delete;
  VirtualCanBus& operator=(const VirtualCanBus&) = delete;
  VirtualCanBus(VirtualCanBus&&) = delete;
  VirtualCanBus& operator=(VirtualCanBus&&) = delete;

  // Non-RT. A new endpoint; the bus must outlive it. Throws std::length_error beyond
  // kMaxEndpoints.
  [[nodiscard]] std::unique_ptr<VirtualCanPort> open_port(CanEndpointOptions options = {});
  // Non-RT. Like open_port(), and the port keeps the bus alive (what `mem:` URIs use).
  [[nodiscard]] static std::unique_ptr<VirtualCanPort> open_shared_port(
      const std::shared_ptr<VirtualCanBus>& bus, CanEndpointOptions options = {});

  // RT-safe fault injection. An error frame goes to every endpoint subscribed to its class.
  void inject_error_frame(const CanFrame& frame) noexcept;
  // A frame from a node that is not an endpoint (noise, malformed frames), under the budget.
  // Returns busy when the bus backlog is full.
  CanIo inject_frame(const CanFrame& frame) noexcept;
  // Sets the bus state and announces it with make_can_state_frame(). bus_off discards the
  // delayed frames; any other state lets sends through again.
  void set_state(CanBusState state) noexcept;
  [[nodiscard]] CanBusState state() const noexcept { return state_; }

  // RT-safe. Delivers delayed frames whose period has begun (every send/receive does this).
  void poll() noexcept;

  [[nodiscard]] const std::string& name() const noexcept { return name_; }
  [[nodiscard]] const CanBusOptions& options() const noexcept { return options_; }
  [[nodiscard]] CanClock& clock() const noexcept { return *clock_; }
  // Wire time booked so far (sum of can_wire_time_ns of every frame put on the bus).
  [[nodiscard]] std::int64_t wire_time_ns() const noexcept { return wire_time_ns_; }
  // Fraction of wire time used in the last `periods` complete budget periods (≤ 64).
  [[nodiscard]] double load(std::size_t periods = 10) const noexcept;
  [[nodiscard]] std::uint64_t tx_frames() const noexcept { return tx_frames_; }
  [[nodiscard]] std::uint64_t tx_delayed() const noexcept { return tx_delayed_; }
  // Frames on the wire time line not yet delivered.
  [[nodiscard]] std::size_t backlog() const noexcept { return pending_count_; }

 private:
  friend class VirtualCanPort;
  struct Pending {
    CanFrame frame;
    std::int64_t visible_ns = 0;
    VirtualCanPort* sender = nullptr;
  };
  static constexpr std::size_t kLoadHistory = 64;

  void detach(VirtualCanPort* port) noexcept;
  CanIo transmit(const CanFrame& frame, VirtualCanPort* sender) noexcept;
  void deliver(const CanFrame& frame, const VirtualCanPort* sender, std::int64_t t) noexcept;
  void book_load(std::int64_t start_ns, std::int64_t wire_ns) noexcept;

  std::string name_;
  CanBusOptions options_;
  CanClock* clock_;
  CanBusState state_ = CanBusState::error_active;
  std::vector<VirtualCanPort*> ports_;  // capacity kMaxEndpoints, reserved
  std::vector<Pending> pending_;        // ring of delayed frames, wire order
  std::size_t pending_head_ = 0;
  std::size_t pending_count_ = 0;
  std::int64_t position_ns_ = 0;  // end of the last placed frame on the wire time line
  std::int64_t wire_time_ns_ = 0;
  std::uint64_t tx_frames_ = 0;
  std::uint64_t tx_delayed_ = 0;
  std::array<std::int64_t, kLoadHistory> load_period_{};   // period index of each entry
  std::array<std::int64_t, kLoadHistory> load_wire_ns_{};  // wire time booked in it
};

class VirtualCanPort final : public CanPort {
 public:
  ~VirtualCanPort() override;
  VirtualCanPort(const VirtualCanPort&) = delete;
  VirtualCanPort& operator=(const VirtualCanPort&) = delete;
  VirtualCanPort(VirtualCanPort&&) = delete;
  VirtualCanPort& operator=(VirtualCanPort&&) = delete;

  CanIo send(const CanFrame& frame) noexcept override;
  CanIo receive(CanFrame& frame) noexcept override;
  [[nodiscard]] CanBusState state() const noexcept override;
  [[nodiscard]] CanPortCounters counters() const noexcept override { return counters_; }
  [[nodiscard]] bool fd_enabled() const noexcept override;
  [[nodiscard]] std::string_view uri() const noexcept override { return uri_; }
  bool set_filters(std::span<const CanFilter> filters,
                   std::uint32_t error_mask = kCanErrAllClasses) override;

  // Frames waiting in this endpoint's RX queue (error frames included).
  [[nodiscard]] std::size_t rx_pending() const noexcept { return rx_count_; }
  [[nodiscard]] VirtualCanBus& bus() const noexcept { return *bus_; }

 private:
  friend class VirtualCanBus;
  VirtualCanPort(VirtualCanBus& bus, CanEndpointOptions options);
  void push(const CanFrame& frame, std::int64_t t) noexcept;

  VirtualCanBus* bus_;
  std::shared_ptr<VirtualCanBus> owner_;  // set by open_shared_port; destroyed after detach
  CanEndpointOptions options_;
  std::string uri_;
  CanFilterSet filters_;
  std::vector<CanFrame> rx_;  // ring, capacity rx_queue_frames
  std::size_t rx_head_ = 0;
  std::size_t rx_count_ = 0;
  std::size_t tx_delayed_pending_ = 0;  // own frames delayed and not yet delivered
  CanBusState decoded_ = CanBusState::error_active;
  CanPortCounters counters_;
};

// Process-wide registry behind `mem:NAME` URIs (non-RT, thread-safe). The registry holds weak
// references: a bus lives as long as someone holds the shared_ptr (every port opened through
// open_can_port holds one).
// Returns the bus called `name`, creating it with `options` and `clock` if there is none.
[[nodiscard]] std::shared_ptr<VirtualCanBus> virtual_can_bus(
    std::string_view name, const CanBusOptions& options = {},
    CanClock& clock = monotonic_can_clock());

}  // namespace teleassist::drivers
