#pragma once
// A simulated CiA 402 servo drive on CANopen [DESIGN §8]: the node on the far side of the bus
// from a drivers::Cia402Drive. It implements
//  - NMT (initialising → boot-up message → pre-operational; start/stop/enter pre-op/reset node/
//    reset communication, addressed to its node or to all),
//  - an SDO server (expedited and segmented, upload and download) over an object dictionary
//    with types and access rights, answering with the CiA 301 abort codes,
//  - PDOs per the configured mapping, only in operational, synchronous types on SYNC
//    (RPDO data actuated at the next SYNC, TPDOs sampled at the SYNC),
//  - the CiA 402 state machine driven by the controlword (fault reset on the rising edge of
//    bit 7), the heartbeat producer (0x1017) and EMCY on faults,
//  - a second-order position servo following the CSP target 0x607A (natural frequency,
//    damping, velocity and position limits), reported in encoder counts (quantised).
// The host advances it with on_cycle(now_ns) (simulation time; dt = now − previous now).
// Fault injection: drive fault, heartbeat loss, silence, malformed frames; bus-off is the
// port's state (a bus-off port delivers nothing).
//
// RT-safe after construction (noexcept, fixed buffers), so it can run in the lock-step runner.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "teleassist/drivers/can_node.hpp"
#include "teleassist/drivers/canopen.hpp"
#include "teleassist/drivers/cia402.hpp"

namespace teleassist::hil_mocks {

struct SimulatedDriveParameters {
  int node_id = 1;
  double counts_per_unit = 1.0e5;      // encoder counts per rad or m (as the driver's config)
  double natural_frequency_hz = 30.0;  // closed position loop ω_n / 2π
  double damping_ratio = 1.0;          // ζ
  double max_velocity = 3.0;           // rad/s or m/s (|ẋ| clamp)
  double min_position = -1.0e3;        // software position limits (rad or m)
  double max_position = 1.0e3;
  double initial_position = 0.0;
  double quick_stop_deceleration = 50.0;  // rad/s² or m/s²
  double fault_reaction_s = 0.002;        // fault reaction active before fault
  // 0x1008 (segmented upload). Real drives often have names longer than a client's buffer
  // (up to kMaxDeviceNameBytes here), so the default is long.
  std::string device_name =
      "teleassist simulated CiA 402 drive, cyclic synchronous position servo, second-order "
      "position loop, firmware 1.0";
  // CSP (CiA 402 §6.4.2, statusword bit 12 "target position ignored/followed"): after entering
  // operation enabled the drive ignores the target for this many SYNCs and holds the position
  // it was enabled at, as real drives do while their position loop starts; then bit 12 is set
  // and the target is followed. [0, 1000]
  int follow_delay_syncs = 3;
  // Expedited upload responses without size indication (e = 1, s = 0, all 4 data bytes sent),
  // which CiA 301 §7.2.4.3.6 allows and many drives use. false: with size indication.
  bool expedited_size_indicated = false;
  // 0x1018 identity object (CiA 301 §7.5.2.20), as read by teleassist-rt's identity check.
  std::uint32_t vendor_id = 0x00000000;
  std::uint32_t product_code = 0x00000000;
  std::uint32_t revision_number = 0x00010000;
  std::uint32_t serial_number = 0x00000000;
  // 0x1016 sub-index 1 (CiA 301 §7.5.2.18) as saved in the drive: consumer of node
  // heartbeat_consumer_node's heartbeat with heartbeat_consumer_ms (0 = off, the factory
  // default), and 0x6007 (CiA 402 §6.2.1) the reaction when it is lost: 0 none, 1 fault,
  // 2 disable voltage, 3 quick stop.
  int heartbeat_consumer_node = 0;
  int heartbeat_consumer_ms = 0;
  int abort_connection_option = 3;
};

// Malformed frames the drive can be told to send once (fault injection).
enum class MalformedFrame : std::uint8_t {
  short_tpdo1,          // TPDO1 with 3 bytes
  bad_heartbeat_state,  // heartbeat with state 0x12
  short_emcy,           // EMCY with 4 bytes
  short_sdo_response,   // SDO response with 5 bytes
};

struct SimulatedDriveCounters {
  std::uint64_t sdo_requests = 0;
  std::uint64_t sdo_aborts = 0;
  std::uint64_t syncs = 0;
  std::uint64_t rpdos = 0;
  std::uint64_t tpdos = 0;
  std::uint64_t heartbeats = 0;
  std::uint64_t emcys = 0;
  std::uint64_t malformed_received = 0;
  std::uint64_t tx_dropped = 0;        // frames the port did not take (busy / bus-off)
  std::uint64_t heartbeat_losses = 0;  // consumer (0x1016) timeouts
};

class SimulatedDrive final : public drivers::CanNode {
 public:
  // Non-RT. Throws std::invalid_argument on parameters outside their ranges.
  explicit SimulatedDrive(const SimulatedDriveParameters& parameters);

  [[nodiscard]] bool accepts(const drivers::CanFrame& frame) const noexcept override;
  void on_frame(const drivers::CanFrame& frame, std::int64_t now_ns) noexcept override;
  void on_cycle(std::int64_t now_ns, drivers::CanPort& tx) noexcept override;

  // ---- fault injection ----
  // Drive fault: fault reaction active → fault, EMCY with `error_code` (error register with the
  // matching class bit). The fault stays until a fault reset (rising edge of controlword bit 7).
  // With `persistent`, the cause stays (e.g. over-temperature): fault resets are refused until
  // clear_fault_condition().
  void inject_fault(std::uint16_t error_code = 0x2310, bool persistent = false) noexcept;
  void clear_fault_condition() noexcept { fault_persistent_ = false; }
  void set_heartbeat_enabled(bool on) noexcept { heartbeat_enabled_ = on; }
  void set_silent(bool on) noexcept { silent_ = on; }  // sends nothing at all
  void inject_malformed(MalformedFrame kind) noexcept;
  // Following error (CiA 402 statusword bit 13 in CSP): set while operation is enabled, until
  // the drive leaves operation enabled (disable, quick stop, fault).
  void inject_following_error() noexcept;
  // A power cycle: everything back to defaults, boot-up message.
  void power_cycle() noexcept;

  // ---- inspection ----
  [[nodiscard]] drivers::canopen::NmtState nmt_state() const noexcept { return nmt_; }
  [[nodiscard]] drivers::cia402::State state() const noexcept { return state_; }
  [[nodiscard]] std::uint16_t statusword() const noexcept;
  [[nodiscard]] std::uint16_t controlword() const noexcept;
  [[nodiscard]] double position() const noexcept { return position_; }  // true (unquantised)
  [[nodiscard]] double velocity() const noexcept { return velocity_; }
  [[nodiscard]] std::int32_t position_counts() const noexcept;
  [[nodiscard]] std::int32_t target_counts() const noexcept;
  [[nodiscard]] std::int8_t mode_of_operation() const noexcept;
  [[nodiscard]] std::uint16_t heartbeat_ms() const noexcept;
  [[nodiscard]] drivers::canopen::PdoMapping pdo_mapping(bool transmit, int pdo) const noexcept;
  [[nodiscard]] std::uint32_t pdo_cob_id(bool transmit, int pdo) const noexcept;
  [[nodiscard]] std::uint8_t pdo_transmission_type(bool transmit, int pdo) const noexcept;
  [[nodiscard]] const SimulatedDriveCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] int node_id() const noexcept { return params_.node_id; }

  // Object dictionary access for tests (as the SDO server sees it). Returns the abort code
  // (0 = ok). RT-safe.
  std::uint32_t od_read(std::uint16_t index, std::uint8_t sub, std::span<std::uint8_t> out,
                        std::size_t& length) const noexcept;

 private:
  enum class Type : std::uint8_t { u8, i8, u16, u32, i32, visible_string };
  enum class Access : std::uint8_t { constant, ro, rw };
  struct Entry {
    std::uint16_t index = 0;
    std::uint8_t sub = 0;
    Type type = Type::u8;
    Access access = Access::ro;
    bool mappable = false;
    std::uint32_t value = 0;  // bit pattern (signed types two's complement)
    std::uint32_t reset_value = 0;
  };
  static constexpr std::size_t kMaxEntries = 128;
  // The dictionary's lookup table: open addressing with linear probing over 4 × kMaxEntries
  // slots (load ≤ 1/4), each 0 (empty) or the entry's position + 1. A lock-step trial reads the
  // dictionary a few hundred times per tick (PDO mappings, statusword, positions); the linear
  // search over all entries was a quarter of its time (docs/simulation.md "Speed").
  static constexpr std::size_t kLookupSlots = 4 * kMaxEntries;
  static_assert((kLookupSlots & (kLookupSlots - 1)) == 0 && kMaxEntries < 256);
  static constexpr std::size_t kTxQueue = 32;
  static constexpr std::size_t kMaxSdoData = 255;

 public:
  static constexpr std::size_t kMaxDeviceNameBytes = kMaxSdoData;

 private:
  void build_dictionary();
  void add(std::uint16_t index, std::uint8_t sub, Type type, Access access, std::uint32_t value,
           bool mappable = false);
  [[nodiscard]] static std::size_t lookup_slot(std::uint16_t index, std::uint8_t sub) noexcept;
  [[nodiscard]] Entry* find(std::uint16_t index, std::uint8_t sub) noexcept;
  [[nodiscard]] const Entry* find(std::uint16_t index, std::uint8_t sub) const noexcept;
  [[nodiscard]] bool index_exists(std::uint16_t index) const noexcept;
  [[nodiscard]] std::uint32_t get(std::uint16_t index, std::uint8_t sub) const noexcept;
  void set(std::uint16_t index, std::uint8_t sub, std::uint32_t value) noexcept;
  std::uint32_t od_write(std::uint16_t index, std::uint8_t sub, std::span<const std::uint8_t> data,
                         bool size_known) noexcept;
  std::uint32_t check_mapping(std::uint16_t map_index, int count) const noexcept;

  void boot() noexcept;  // initialising → boot-up → pre-operational
  void reset_communication() noexcept;
  void reset_application() noexcept;
  void send(const drivers::CanFrame& frame) noexcept;  // into the TX queue
  void on_nmt(const drivers::CanFrame& frame) noexcept;
  void on_sdo(const drivers::CanFrame& frame) noexcept;
  void on_sync() noexcept;
  void on_rpdo(int pdo, const drivers::CanFrame& frame) noexcept;
  void apply_rpdo(int pdo) noexcept;
  [[nodiscard]] drivers::CanFrame tpdo_frame(int pdo) const noexcept;
  void send_tpdo(int pdo) noexcept;
  void apply_controlword(std::uint16_t controlword) noexcept;
  void update_statusword() noexcept;
  [[nodiscard]] bool following_target() const noexcept;  // CSP and statusword bit 12 set
  void step_servo(double dt) noexcept;
  // 0x1016 sub 1: node (bits 16–23) and time in ms (bits 0–15).
  [[nodiscard]] int consumed_node() const noexcept;
  [[nodiscard]] std::int64_t consumer_time_ns() const noexcept;
  void check_heartbeat_consumer(std::int64_t now_ns) noexcept;
  void sdo_abort(std::uint16_t index, std::uint8_t sub, std::uint32_t code) noexcept;

  SimulatedDriveParameters params_;
  std::array<Entry, kMaxEntries> od_{};
  std::size_t od_size_ = 0;
  std::array<std::uint8_t, kLookupSlots> od_lookup_{};

  drivers::canopen::NmtState nmt_ = drivers::canopen::NmtState::boot_up;
  drivers::cia402::State state_ = drivers::cia402::State::not_ready_to_switch_on;
  bool booted_ = false;
  bool heartbeat_enabled_ = true;
  bool silent_ = false;
  std::int64_t last_now_ns_ = 0;
  bool has_now_ = false;
  std::int64_t next_heartbeat_ns_ = 0;
  // Heartbeat consumer (0x1016): armed by the first heartbeat of the consumed node.
  bool consumer_armed_ = false;
  std::int64_t consumer_last_ns_ = 0;
  std::int64_t fault_reaction_end_ns_ = 0;
  bool fault_pending_ = false;
  bool fault_persistent_ = false;
  std::uint16_t pending_fault_code_ = 0;
  std::uint16_t last_controlword_ = 0;
  int syncs_since_enabled_ = 0;  // CSP: SYNCs since entering operation enabled (bit 12 delay)
  bool following_error_ = false;

  // Servo
  double position_ = 0.0;
  double velocity_ = 0.0;
  double hold_position_ = 0.0;

  // PDOs: received data waiting for the SYNC, SYNC counters per PDO
  std::array<std::array<std::uint8_t, 8>, drivers::canopen::kPdoCount> rpdo_data_{};
  std::array<bool, drivers::canopen::kPdoCount> rpdo_pending_{};
  std::array<int, drivers::canopen::kPdoCount> tpdo_sync_count_{};
  // Event-driven TPDOs (types 254/255) are sent when their payload changes.
  std::array<drivers::CanFrame, drivers::canopen::kPdoCount> tpdo_last_{};
  std::array<bool, drivers::canopen::kPdoCount> tpdo_sent_once_{};

  // SDO server
  enum class SdoStep : std::uint8_t { idle, download, upload };
  SdoStep sdo_step_ = SdoStep::idle;
  std::uint16_t sdo_index_ = 0;
  std::uint8_t sdo_sub_ = 0;
  bool sdo_toggle_ = false;
  std::array<std::uint8_t, kMaxSdoData> sdo_buffer_{};
  std::size_t sdo_length_ = 0;
  std::size_t sdo_offset_ = 0;
  std::size_t sdo_expected_ = 0;

  std::array<drivers::CanFrame, kTxQueue> tx_{};
  std::size_t tx_count_ = 0;
  SimulatedDriveCounters counters_;
};

}  // namespace teleassist::hil_mocks
