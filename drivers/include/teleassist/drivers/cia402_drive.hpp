#pragma once
// Cia402Drive: the CANopen master side of one CiA 402 drive (one joint) in cyclic synchronous
// position mode [DESIGN §5, docs/cia402.md]; SyncProducer: the SYNC of a bus, once per cycle.
//
// Lifecycle, all driven from on_cycle() (non-blocking, one step per cycle):
//   reset        NMT reset communication, wait for the boot-up heartbeat
//   configuring  SDO sequence in pre-operational: device type check, PDO mapping (RPDO1 =
//                controlword + target position, TPDO1 = statusword + position actual, TPDO2 =
//                velocity actual, synchronous), unused PDOs disabled, heartbeat producer time,
//                interpolation period, mode 8 (CSP); an SDO abort or timeout ends in `failed`
//                with the decoded abort text
//   operational  NMT start sent; every cycle one RPDO1 (controlword + target); TPDO1/TPDO2 are
//                read in the next cycle's receive
//   failed       configuration failed; restart() tries again
//
// Cycle contract (the owner's loop): CanNodeRouter::receive_all() → joint_state(), status(),
// set_target(), command() → CanNodeRouter::transmit_all() with a SyncProducer attached after
// every drive of the bus, so the bus sees RPDOs, then SYNC.
//
// Drop-not-replay: after a bus-off, heartbeat loss, reboot, fault, quick stop, hold or any
// state other than "operation enabled with enable requested, statusword bit 12 set" (in CSP
// bit 12 = 0 means the drive ignores the target, as it does for a few cycles after the enable),
// set_target() is refused and the stored target is forgotten. Live targets are accepted again only
// after one RPDO whose target is the actual position from a TPDO received after the disturbance.
//
// Everything except construction and describe_failure() is RT-safe: noexcept, no allocation.

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

#include "teleassist/config/can.hpp"
#include "teleassist/drivers/can_node.hpp"
#include "teleassist/drivers/canopen.hpp"
#include "teleassist/drivers/cia402.hpp"

namespace teleassist::drivers {

// What the owner wants the drive to do.
enum class Cia402Request : std::uint8_t {
  disable,      // disable voltage (switch on disabled); the initial request
  enable,       // walk the state machine up to operation enabled and follow set_target()
  quick_stop,   // controlword quick stop; the drive decelerates and stays in quick stop active
  hold,         // stay enabled, target frozen at the actual position when hold was commanded
  fault_reset,  // bit 7 low for one cycle, then high (rising edge); latched flags are cleared;
                // afterwards the request is `disable` (re-enabling is an explicit decision)
};
[[nodiscard]] std::string_view to_string(Cia402Request r) noexcept;

enum class DrivePhase : std::uint8_t { reset, configuring, operational, failed };
[[nodiscard]] std::string_view to_string(DrivePhase p) noexcept;

struct Cia402JointState {
  double position = 0.0;        // rad or m (0x6064 / counts_per_unit)
  double velocity = 0.0;        // rad/s or m/s (0x606C, counts/s, / counts_per_unit)
  int cycles_since_update = 0;  // cycles since the last TPDO1
  bool valid = false;           // at least one TPDO1 received since configuration
  bool stale = false;           // cycles_since_update ≥ stale_cycles
};

struct Cia402DriveCounters {
  std::uint64_t malformed = 0;   // frames of this node that do not decode
  std::uint64_t unexpected = 0;  // well-formed but not expected now (PDO before start, …)
  std::uint64_t tpdo1 = 0;
  std::uint64_t tpdo2 = 0;
  std::uint64_t rpdo_sent = 0;
  std::uint64_t tx_busy = 0;            // RPDO/NMT not sent: port busy
  std::uint64_t setpoints_dropped = 0;  // set_target() refused (drop-not-replay)
  std::uint64_t emcy = 0;
  std::uint64_t heartbeats = 0;
  std::uint64_t bus_off_cycles = 0;
  std::uint64_t reboots = 0;  // unexpected boot-up messages after configuration started
  std::uint64_t fault_reset_failures = 0;
};

struct Cia402DriveStatus {
  DrivePhase phase = DrivePhase::reset;
  canopen::NmtState nmt_state = canopen::NmtState::unknown;  // from the last heartbeat
  cia402::State state = cia402::State::unknown;              // from the last statusword
  std::uint16_t statusword = 0;
  std::uint16_t controlword = 0;  // last sent
  Cia402Request request = Cia402Request::disable;
  bool fault = false;            // the drive reports fault / fault reaction active (current), or a
                                 // following error (latched until a fault reset)
  bool emcy = false;             // latched: an EMCY with an error code ≠ 0 arrived
  bool heartbeat_lost = false;   // latched: no heartbeat for heartbeat_timeout_s
  bool not_operational = false;  // latched: heartbeat not operational after it was, or still
                                 // not nmt_start_timeout_s after the NMT start
  bool following_error = false;  // latched: CSP statusword bit 13 (CiA 402 §6.4.2)
  bool rebooted = false;         // latched: unexpected boot-up (the drive lost its configuration)
  bool bus_off = false;          // the port is bus-off (current)
  bool stale = false;            // no TPDO1 for stale_cycles cycles
  bool configuration_failed = false;
  bool live = false;  // set_target() accepted this cycle
  canopen::EmcyMessage last_emcy{};
  std::uint32_t last_sdo_abort = 0;
  std::uint16_t failed_index = 0;  // object of the failed configuration step
  std::uint8_t failed_sub_index = 0;
  std::string_view failure;  // static text: why configuration failed (empty if it did not)
  // A 0x1018 identity mismatch (failure "identity 0x1018 differs from the configuration"):
  // what the configuration expects and what the drive answered.
  std::uint32_t identity_expected = 0;
  std::uint32_t identity_read = 0;
  std::array<char, 48> device_name{};  // 0x1008 if the drive has one (NUL-terminated)
  int cycles_since_tpdo = 0;
  Cia402DriveCounters counters;

  // A condition the safety supervisor stops on (DESIGN §4).
  [[nodiscard]] bool needs_stop() const noexcept {
    return fault || emcy || heartbeat_lost || not_operational || following_error || rebooted ||
           bus_off || stale || configuration_failed;
  }
};

class Cia402Drive final : public CanNode {
 public:
  // Non-RT. `cycle_period_s` is written to 0x60C2 (interpolation time period); throws
  // std::invalid_argument when it is not an UNSIGNED8 mantissa · 10^exponent exactly.
  explicit Cia402Drive(const config::DriveParameters& parameters, double cycle_period_s = 0.001);

  [[nodiscard]] bool accepts(const CanFrame& frame) const noexcept override;
  void on_frame(const CanFrame& frame, std::int64_t now_ns) noexcept override;
  void on_cycle(std::int64_t now_ns, CanPort& tx) noexcept override;

  // Joint target in rad (revolute) or m (prismatic), sent in the next RPDO1 as
  // round(position · counts_per_unit). False (and dropped) unless status().live.
  bool set_target(double position) noexcept;
  void command(Cia402Request request) noexcept;
  // Start again from NMT reset communication (e.g. after a failed configuration).
  void restart() noexcept;

  [[nodiscard]] Cia402JointState joint_state() const noexcept;
  [[nodiscard]] const Cia402DriveStatus& status() const noexcept { return status_; }
  [[nodiscard]] int node_id() const noexcept { return node_; }
  [[nodiscard]] const config::DriveParameters& parameters() const noexcept { return params_; }
  // Non-RT: one line naming the node, the failed step and the abort text.
  [[nodiscard]] std::string describe_failure() const;

  // 0x60C2 for a period: sub 1 UNSIGNED8 mantissa, sub 2 INTEGER8 exponent (period =
  // mantissa · 10^exponent s, CiA 402 §6.7.4.3), the exponent closest to 0 that represents the
  // period exactly; false when none does (e.g. 333 µs).
  struct InterpolationPeriod {
    std::uint8_t mantissa = 0;
    std::int8_t exponent = 0;
  };
  [[nodiscard]] static bool interpolation_period(double period_s,
                                                 InterpolationPeriod& out) noexcept;

  // The PDO mapping this driver writes (for the frame decoder and the simulated drive).
  [[nodiscard]] static canopen::PdoMapping rpdo1_mapping() noexcept;
  [[nodiscard]] static canopen::PdoMapping tpdo1_mapping() noexcept;
  [[nodiscard]] static canopen::PdoMapping tpdo2_mapping() noexcept;

 private:
  struct ConfigStep {
    enum class Kind : std::uint8_t { write, check_profile, read_name, check_mode, check_identity };
    Kind kind = Kind::write;
    std::uint16_t index = 0;
    std::uint8_t sub = 0;
    std::uint8_t size = 0;
    std::uint32_t value = 0;
  };
  static constexpr std::size_t kMaxSteps = 48;

  void add_write(std::uint16_t index, std::uint8_t sub, std::uint32_t value, std::uint8_t size);
  void disturbance() noexcept;  // forget the target, require a fresh TPDO
  void fail(std::string_view why, std::uint16_t index, std::uint8_t sub) noexcept;
  void cycle_reset(std::int64_t now_ns, CanPort& tx) noexcept;
  void cycle_configuring(std::int64_t now_ns, CanPort& tx) noexcept;
  void cycle_operational(std::int64_t now_ns, CanPort& tx) noexcept;
  void start_step() noexcept;
  bool finish_step() noexcept;  // false: configuration failed
  std::uint16_t controlword_for_request() noexcept;
  [[nodiscard]] std::int32_t to_counts(double position) const noexcept;
  void on_tpdo1(const CanFrame& frame) noexcept;
  void on_tpdo2(const CanFrame& frame) noexcept;
  void on_heartbeat(const CanFrame& frame, std::int64_t now_ns) noexcept;
  void on_emcy(const CanFrame& frame) noexcept;
  [[nodiscard]] bool follows_target() const noexcept;  // statusword bit 12

  config::DriveParameters params_;
  int node_;
  double cycle_period_s_;
  std::int64_t heartbeat_timeout_ns_;
  std::int64_t boot_timeout_ns_;
  std::int64_t nmt_start_timeout_ns_;
  canopen::SdoClient sdo_;
  std::array<ConfigStep, kMaxSteps> steps_{};
  std::size_t step_count_ = 0;
  std::size_t step_ = 0;
  bool step_started_ = false;

  // reset phase
  bool reset_sent_ = false;
  bool boot_seen_ = false;
  std::int64_t reset_deadline_ns_ = 0;
  // operational phase
  bool start_pending_ = true;
  std::int64_t start_sent_ns_ = 0;
  bool seen_operational_ = false;  // a heartbeat said operational since the NMT start
  std::int64_t last_heartbeat_ns_ = 0;
  std::uint64_t tpdo_seq_ = 0;     // TPDO1s since construction
  std::uint64_t resync_mark_ = 0;  // tpdo_seq_ at the last disturbance
  bool resync_ = true;
  bool stale_seen_ = false;  // staleness as the last control step saw it
  std::int32_t actual_counts_ = 0;
  std::int32_t velocity_counts_ = 0;
  std::int32_t target_counts_ = 0;
  std::int32_t hold_counts_ = 0;
  int fault_reset_cycle_ = 0;
  bool valid_ = false;
  const CanPort* port_ = nullptr;  // the port of the last on_cycle, for its bus state
  Cia402DriveStatus status_;
};

// Sends one SYNC (0x080, no counter) per cycle on its port. Attach it to the bus's
// CanNodeRouter after every drive, so each cycle's RPDOs precede the SYNC. RT-safe.
class SyncProducer final : public CanNode {
 public:
  [[nodiscard]] bool accepts(const CanFrame& /*frame*/) const noexcept override { return false; }
  void on_frame(const CanFrame& /*frame*/, std::int64_t /*now_ns*/) noexcept override {}
  void on_cycle(std::int64_t now_ns, CanPort& tx) noexcept override;
  [[nodiscard]] std::uint64_t sent() const noexcept { return sent_; }
  [[nodiscard]] std::uint64_t failed() const noexcept { return failed_; }

 private:
  std::uint64_t sent_ = 0;
  std::uint64_t failed_ = 0;
};

}  // namespace teleassist::drivers
