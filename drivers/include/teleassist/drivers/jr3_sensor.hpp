#pragma once
// Jr3Sensor: the host side of one JR3 force/torque sensor on the JR3 Mbed CAN firmware protocol
// [DESIGN §5], as a CanNode driven by the control cycle (docs/jr3.md).
//
// Start-up runs cycle by cycle, never blocking: ping (GET_STATE) → start (START_SYNC with the
// configured cutoff on a bus with a SYNC producer, else START_ASYNC with cutoff and period; the
// firmware answers every SYNC in either mode, docs/jr3.md) → query full scales (GET_FS_FORCES,
// GET_FS_MOMENTS) → settle (configured time) → zero (ZERO_OFFS) → running. One command is
// outstanding at a time (the ACK does not say which command it answers); each waits `ack_timeout_s`
// for its ACK and is sent again up to `ack_retries` times, then the driver latches `fault`. A
// BOOTUP at any time drops the wrench and reruns start-up; so does restart() (the way out of
// `fault`).
//
// While running, FORCES and MOMENTS are paired by their frame counter; a wrench is published
// only for a complete pair, scaled with the queried full scales. A pair is fresh only when its
// counter differs from the last one: the firmware repeats the last pair with the same counter
// when the sensor cable or power is lost (its frame read blocks). No fresh pair for
// `stale_cycles` on_cycle calls marks the data stale. The first kJr3PairsDroppedAfterZero
// pairs after a ZERO_OFFS ACK are dropped: the ACK wins arbitration over FORCES/MOMENTS and the
// firmware may have sampled before the new offset applied.
//
// RT contract: accepts(), on_frame(), on_cycle() and every request/accessor are noexcept and
// allocation-free (proven by the malloc-counting tests). Only the constructor may throw.

#include <array>
#include <cstdint>

#include "teleassist/config/can.hpp"
#include "teleassist/drivers/can_node.hpp"
#include "teleassist/drivers/jr3_protocol.hpp"

namespace teleassist::drivers {

// Retries per command after the first attempt before the driver gives up (not in the config:
// the firmware either answers within a few ms or is not there; see docs/jr3.md).
inline constexpr int kJr3DefaultAckRetries = 3;
// Pairs dropped after the ACK of ZERO_OFFS (a sample may predate the new offset; docs/jr3.md).
inline constexpr int kJr3PairsDroppedAfterZero = 2;

enum class Jr3SensorState : std::uint8_t {
  ping,                 // GET_STATE until the node answers
  start,                // START_SYNC (cutoff) or START_ASYNC (cutoff, period)
  query_force_scales,   // GET_FS_FORCES
  query_moment_scales,  // GET_FS_MOMENTS
  settle,               // waiting `settle_s` for the filter to settle before zeroing
  zero,                 // ZERO_OFFS
  running,              // streaming; set_filter()/zero() requests are served here
  fault,                // latched: a command got no valid ACK after all retries
};
[[nodiscard]] const char* to_string(Jr3SensorState state) noexcept;

// One measured wrench in the sensor frame, SI units.
struct Jr3Wrench {
  std::array<double, 3> force_n{};
  std::array<double, 3> moment_nm{};
  std::uint16_t counter = 0;      // firmware frame counter of the pair
  std::int64_t timestamp_ns = 0;  // receive time of the half that completed the pair
  bool saturated = false;         // some channel at |raw| ≥ 16384: at or beyond full scale
};

struct Jr3SensorCounters {
  std::uint64_t frames = 0;              // frames accepted (addressed to this node)
  std::uint64_t pairs = 0;               // complete FORCES + MOMENTS pairs
  std::uint64_t repeated_pairs = 0;      // pairs with the counter of the last one (not fresh)
  std::uint64_t dropped_after_zero = 0;  // pairs dropped just after a ZERO_OFFS ACK
  std::uint64_t unpaired = 0;            // halves dropped without their partner
  std::uint64_t saturated = 0;           // pairs with a saturated channel
  std::uint64_t early_data = 0;          // data halves before the full scales were known (ignored)
  std::uint64_t malformed = 0;           // frames for this node that failed decoding (ignored)
  std::uint64_t acks = 0;                // ACKs that completed a command
  std::uint64_t rejected_acks = 0;       // "not initialised", or no full scales where asked
  std::uint64_t unexpected_acks = 0;     // ACKs when none was awaited (e.g. late after a retry)
  std::uint64_t ack_timeouts = 0;
  std::uint64_t retries = 0;      // commands sent again
  std::uint64_t tx_failures = 0;  // send() did not return ok (treated like a lost frame)
  std::uint64_t bootups = 0;
  std::uint64_t startups = 0;      // start-up sequences begun (construction, BOOTUP, restart)
  std::uint64_t stale_events = 0;  // fresh → stale transitions while running
  std::uint64_t faults = 0;
};

struct Jr3SensorStatus {
  Jr3SensorState state = Jr3SensorState::ping;
  bool wrench_valid = false;  // running, a pair since running began, and not stale
  bool stale = false;         // running and no fresh pair for stale_cycles cycles
  std::uint32_t cycles_since_pair = 0;
  Jr3Wrench wrench;  // the last pair (zero after a BOOTUP until the next one)
  std::array<std::uint16_t, 3> force_full_scales{};   // N, as queried
  std::array<std::uint16_t, 3> moment_full_scales{};  // 0.1 N·m, as queried
  std::uint16_t cutoff_centihz = 0;                   // the cutoff sent (or to be sent)
  Jr3Opcode fault_command = Jr3Opcode::sync;          // in `fault`: the command that failed
  Jr3SensorCounters counters;
};

class Jr3Sensor final : public CanNode {
 public:
  // Non-RT. Throws std::invalid_argument naming the field when a parameter is out of range
  // (node_id 1–127, cutoff_hz (0, 655.35], sample_period_s whole µs in [1 µs, 1 s], ack_timeout_s
  // > 0, settle_s ≥ 0, stale_cycles ≥ 1, ack_retries 0–100).
  explicit Jr3Sensor(const config::Jr3Parameters& params, int ack_retries = kJr3DefaultAckRetries);

  // Frames from this node: ACK, FORCES, MOMENTS, BOOTUP + node ID (standard 11-bit IDs; remote
  // and FD frames with those IDs are accepted and counted as malformed).
  [[nodiscard]] bool accepts(const CanFrame& frame) const noexcept override;
  void on_frame(const CanFrame& frame, std::int64_t now_ns) noexcept override;
  void on_cycle(std::int64_t now_ns, CanPort& tx) noexcept override;

  // RT-safe requests, served by the next on_cycle calls.
  // New filter cutoff: carried by the next START_ASYNC if start-up has not sent it yet,
  // otherwise sent as SET_FILTER once running.
  // Returns false (and changes nothing) unless 0 < cutoff_hz ≤ 655.35.
  bool set_filter(double cutoff_hz) noexcept;
  // Re-zero the offsets (ZERO_OFFS) with the current load. Returns false unless running.
  bool zero() noexcept;
  // Rerun start-up from ping (the recovery from `fault`).
  void restart() noexcept;

  [[nodiscard]] const Jr3SensorStatus& status() const noexcept { return status_; }
  [[nodiscard]] const Jr3Wrench& wrench() const noexcept { return status_.wrench; }
  [[nodiscard]] bool wrench_valid() const noexcept { return status_.wrench_valid; }
  [[nodiscard]] Jr3SensorState state() const noexcept { return status_.state; }
  [[nodiscard]] std::uint8_t node_id() const noexcept { return node_id_; }

 private:
  struct Half {
    bool present = false;
    std::uint16_t counter = 0;
    std::array<std::int16_t, 3> raw{};
  };
  struct PendingCommand {
    bool active = false;
    bool rejected = false;  // an ACK came but did not satisfy the command
    Jr3Opcode opcode = Jr3Opcode::get_state;
    std::int64_t sent_ns = 0;
    int attempts = 0;
  };

  void begin_startup() noexcept;
  void handle_ack(const Jr3Message& ack, std::int64_t now_ns) noexcept;
  void handle_data(const Jr3Message& half, std::int64_t timestamp_ns) noexcept;
  void publish(const Half& forces, const Half& moments, std::int64_t timestamp_ns) noexcept;
  void send_command(Jr3Opcode opcode, std::int64_t now_ns, CanPort& tx, bool retry) noexcept;
  void update_staleness() noexcept;
  void enter_fault() noexcept;

  std::uint8_t node_id_;
  std::uint32_t period_us_;
  std::int64_t ack_timeout_ns_;
  std::int64_t settle_ns_;
  std::uint32_t stale_cycles_;
  int max_attempts_;

  Jr3SensorStatus status_;
  PendingCommand pending_;
  Half forces_;
  Half moments_;
  bool force_scales_known_ = false;
  bool moment_scales_known_ = false;
  bool pair_since_cycle_ = false;    // a pair arrived since the last on_cycle
  bool pair_since_running_ = false;  // a pair arrived since running began
  bool have_last_counter_ = false;   // last_counter_ holds the counter of a published pair
  std::uint16_t last_counter_ = 0;
  int drop_after_zero_ = 0;  // pairs still to drop after a ZERO_OFFS ACK
  bool sync_acquisition_ = false;
  std::int64_t settle_until_ns_ = 0;  // set when the ACK of GET_FS_MOMENTS arrives
  bool filter_requested_ = false;
  bool zero_requested_ = false;
  bool restart_requested_ = false;
};

}  // namespace teleassist::drivers
