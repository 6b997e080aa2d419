#pragma once
// SimulatedJr3: a JR3 force/torque sensor with the JR3 Mbed CAN firmware, as a CanNode on the
// far side of a (virtual) bus [DESIGN §5, §8]. It speaks the protocol of jr3_protocol.hpp:
//
// - power-up (construction) and reset(): after `boot_time_s` it sends BOOTUP; until a START it
//   answers "not initialised", afterwards "ready". RESET re-reads the sensor's calibration and
//   is answered by an ACK only (no BOOTUP), as the firmware's main.cpp does;
// - every command but SYNC is acknowledged; GET_FS_* with the 7-byte ACK carrying the full
//   scales as the firmware stores them (forces in N, moments in 0.1 N·m, uint16);
// - START_ASYNC streams FORCES + MOMENTS every `period` µs of simulation time (on_cycle's clock),
//   START_SYNC on SYNC; STOP ends streaming. Like the firmware, a SYNC is answered with one pair
//   whenever acquisition runs, in async mode too, and SYNCs that arrive within one firmware
//   loop (one on_cycle) are answered once (the firmware keeps a flag, not a count);
// - the measurement is the wrench set by the host (set_wrench) plus a sensor offset and seeded
//   Gaussian noise, through the firmware's first-order low-pass at the commanded cutoff (updated
//   once per on_cycle), minus the offset captured by ZERO_OFFS, quantised to int16 counts and
//   saturated at ±16384 counts (full scale). The uint16 frame counter counts the sensor's
//   frames (`sensor_frame_rate_hz`, 8 per 1 ms sample at the default), not the samples sent;
// - ZERO_OFFS: the ACK goes out first (it wins arbitration over FORCES/MOMENTS) and the pair
//   sampled before the new offset applied follows it, so the first pair after the ACK still
//   carries the old offset.
//
// Fault injection: silence, reboot mid-run, a frozen sensor (cable or sensor power lost: the
// firmware's frame read blocks, its async thread and SYNC answers go on with the last values and
// the same counter), malformed FORCES frames, mismatched frame counters, dropped MOMENTS,
// overload (saturation), suppressed ACKs.
//
// on_frame/on_cycle are noexcept and allocation-free, so a HIL runner can drive the node from its
// own RT loop.

#include <array>
#include <cstdint>
#include <random>

#include "teleassist/drivers/can_node.hpp"
#include "teleassist/drivers/jr3_protocol.hpp"

namespace teleassist::hil_mocks {

struct SimulatedJr3Parameters {
  int node_id = 1;  // 1–127
  // Full scales of the calibrated sensor; the firmware stores them as uint16 N and 0.1 N·m,
  // so each must round to 1–65535 units (forces ≤ 65535 N, moments ≤ 6553.5 N·m).
  std::array<double, 3> force_full_scale_n{200.0, 200.0, 400.0};
  std::array<double, 3> moment_full_scale_nm{20.0, 20.0, 20.0};
  // Offset of the unloaded sensor (what ZERO_OFFS removes).
  std::array<double, 3> force_offset_n{};
  std::array<double, 3> moment_offset_nm{};
  // Standard deviation of white Gaussian noise per channel, added before the low-pass.
  double force_noise_n = 0.05;
  double moment_noise_nm = 0.005;
  std::uint64_t seed = 1;
  double boot_time_s = 0.0;  // power-up/reset → BOOTUP, in simulation time; [0, 60]
  // Frames the JR3 DSP delivers per second: the frame counter advances by this rate × time.
  // (0, 1e6]
  double sensor_frame_rate_hz = 8000.0;
};

enum class SimulatedJr3Mode : std::uint8_t { booting, stopped, sync, async };

struct SimulatedJr3Counters {
  std::uint64_t commands = 0;            // valid commands received
  std::uint64_t malformed_commands = 0;  // frames for this node that failed decoding (no ACK)
  std::uint64_t ignored_while_booting = 0;
  std::uint64_t acks = 0;          // ACKs sent
  std::uint64_t acks_dropped = 0;  // ACKs suppressed by fault injection or a full queue
  std::uint64_t samples = 0;       // samples taken (FORCES/MOMENTS pairs due)
  std::uint64_t frames_sent = 0;
  std::uint64_t tx_failures = 0;  // send() did not return ok
  std::uint64_t bootups = 0;      // BOOTUP frames sent
  std::uint64_t saturated_samples = 0;
  std::uint64_t sync_answers = 0;  // pairs sent because of a SYNC (in either mode)
};

class SimulatedJr3 final : public drivers::CanNode {
 public:
  // Throws std::invalid_argument naming the field when a parameter is out of range.
  explicit SimulatedJr3(const SimulatedJr3Parameters& params);

  // Commands addressed to this node (any length: malformed ones are counted, not answered) and,
  // while acquisition runs (sync or async mode), the SYNC broadcast 0x080.
  [[nodiscard]] bool accepts(const drivers::CanFrame& frame) const noexcept override;
  void on_frame(const drivers::CanFrame& frame, std::int64_t now_ns) noexcept override;
  void on_cycle(std::int64_t now_ns, drivers::CanPort& tx) noexcept override;

  // The wrench the sensor is loaded with (sensor frame, N and N·m), set by the host each cycle.
  void set_wrench(const std::array<double, 3>& force_n,
                  const std::array<double, 3>& moment_nm) noexcept;

  // --- fault injection (RT-safe) ---
  // Silence: the node neither receives nor sends (a cut cable, a hung firmware); sampling goes
  // on, so the frame counter has advanced when it speaks again.
  void set_silent(bool silent) noexcept { silent_ = silent; }
  // Frozen sensor (cable or sensor power lost while running): the measurement and the frame
  // counter stop; the node keeps streaming the last pair with the same counter.
  void set_frozen(bool frozen) noexcept { frozen_ = frozen; }
  // Commands are executed but not acknowledged.
  void set_ack_suppressed(bool suppressed) noexcept { acks_suppressed_ = suppressed; }
  // Every channel driven beyond full scale: the output saturates at ±16384 counts.
  void set_overload(bool overload) noexcept { overload_ = overload; }
  // Reboot now (power glitch / watchdog): streaming, filter, zero offset and initialisation are
  // lost; a BOOTUP follows after boot_time_s.
  void reboot() noexcept;
  // The next n samples send a FORCES frame of 5 data bytes (the MOMENTS frame is intact).
  void inject_malformed_forces(int samples) noexcept { malformed_forces_ = clamp_count(samples); }
  // The next n samples send MOMENTS with a frame counter that differs from the FORCES one.
  void inject_counter_mismatch(int samples) noexcept { counter_mismatch_ = clamp_count(samples); }
  // The next n samples send FORCES only.
  void drop_moments(int samples) noexcept { dropped_moments_ = clamp_count(samples); }

  // --- observation ---
  [[nodiscard]] SimulatedJr3Mode mode() const noexcept { return mode_; }
  [[nodiscard]] bool initialised() const noexcept { return initialised_; }
  [[nodiscard]] std::uint16_t cutoff_centihz() const noexcept { return cutoff_centihz_; }
  [[nodiscard]] std::uint32_t period_us() const noexcept { return period_us_; }
  [[nodiscard]] std::uint16_t frame_counter() const noexcept { return counter_; }
  [[nodiscard]] const std::array<std::uint16_t, 3>& force_full_scales() const noexcept {
    return force_fs_;
  }
  [[nodiscard]] const std::array<std::uint16_t, 3>& moment_full_scales() const noexcept {
    return moment_fs_;
  }
  // The filtered measurement minus the zero offset, before quantisation (N, N·m).
  [[nodiscard]] const std::array<double, 6>& output() const noexcept { return output_; }
  [[nodiscard]] const SimulatedJr3Counters& counters() const noexcept { return counters_; }
  [[nodiscard]] std::uint8_t node_id() const noexcept { return node_id_; }

 private:
  static constexpr std::size_t kQueueCapacity = 16;
  static constexpr int kMaxCatchUpSamples = 8;

  static int clamp_count(int n) noexcept { return n < 0 ? 0 : n; }
  void queue_ack(bool with_full_scales, const std::array<std::uint16_t, 3>& fs) noexcept;
  void power_up_state() noexcept;
  void update_filter(std::int64_t now_ns) noexcept;
  void send(const drivers::CanFrame& frame, drivers::CanPort& tx) noexcept;
  void send_sample(drivers::CanPort& tx) noexcept;

  std::uint8_t node_id_;
  std::array<std::uint16_t, 3> force_fs_{};
  std::array<std::uint16_t, 3> moment_fs_{};
  std::array<double, 6> sensor_offset_{};
  std::array<double, 6> noise_stddev_{};
  std::int64_t boot_time_ns_;
  double sensor_frame_rate_hz_;

  std::mt19937_64 rng_;
  std::normal_distribution<double> unit_normal_{0.0, 1.0};

  std::array<double, 6> load_{};         // set_wrench
  std::array<double, 6> filtered_{};     // low-pass state (includes the sensor offset)
  std::array<double, 6> zero_offset_{};  // captured by ZERO_OFFS
  std::array<double, 6> output_{};
  bool filter_primed_ = false;
  bool zero_pending_ = false;   // ZERO_OFFS acknowledged; applies after the next pair
  double sensor_frames_ = 0.0;  // fractional sensor frames since power-up (counter source)
  std::int64_t last_cycle_ns_ = 0;
  bool clock_started_ = false;

  SimulatedJr3Mode mode_ = SimulatedJr3Mode::booting;
  bool boot_clock_armed_ = false;
  std::int64_t boot_done_ns_ = 0;
  bool initialised_ = false;
  std::uint16_t cutoff_centihz_ = 0;
  std::uint32_t period_us_ = 0;
  std::int64_t next_sample_ns_ = 0;
  bool sample_scheduled_ = false;  // async: next_sample_ns_ is set
  bool sync_received_ = false;     // the firmware's flag: a SYNC since the last loop
  std::uint16_t counter_ = 0;

  std::array<drivers::Jr3Message, kQueueCapacity> queue_{};
  std::size_t queue_head_ = 0;
  std::size_t queue_size_ = 0;

  bool silent_ = false;
  bool acks_suppressed_ = false;
  bool overload_ = false;
  bool frozen_ = false;
  int malformed_forces_ = 0;
  int counter_mismatch_ = 0;
  int dropped_moments_ = 0;

  SimulatedJr3Counters counters_;
};

}  // namespace teleassist::hil_mocks
