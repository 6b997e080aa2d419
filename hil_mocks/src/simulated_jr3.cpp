// SimulatedJr3: the JR3 Mbed CAN firmware as a simulated CAN node [DESIGN §5, §8].
#include "teleassist/hil_mocks/simulated_jr3.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace teleassist::hil_mocks {

using drivers::CanFrame;
using drivers::CanIo;
using drivers::CanPort;
using drivers::Jr3AckState;
using drivers::Jr3Decoded;
using drivers::Jr3Message;
using drivers::Jr3Opcode;

namespace {

constexpr double kNsPerS = 1e9;

[[noreturn]] void bad_parameter(const std::string& field, const std::string& expected,
                                double value) {
  throw std::invalid_argument("simulated jr3: " + field + ": expected " + expected + ", got " +
                              std::to_string(value));
}

std::uint16_t full_scale_units(double value, double units_per_si, const std::string& field) {
  const double u = std::round(value * units_per_si);
  if (!(u >= 1.0 && u <= 65535.0)) {
    bad_parameter(field, "a full scale that rounds to 1–65535 firmware units", value);
  }
  return static_cast<std::uint16_t>(u);
}

// Firmware counts of a value (DESIGN §5 scaling inverted), saturated at full scale.
std::int16_t quantise(double value, double counts_per_full_scale, std::uint16_t fs) noexcept {
  double counts = std::round(value * counts_per_full_scale / static_cast<double>(fs));
  constexpr double kLimit = drivers::kJr3SaturationCounts;
  if (!(counts > -kLimit)) counts = -kLimit;  // also NaN: a broken reading reads as saturated
  if (counts > kLimit) counts = kLimit;
  return static_cast<std::int16_t>(counts);
}

}  // namespace

SimulatedJr3::SimulatedJr3(const SimulatedJr3Parameters& p) : rng_(p.seed) {
  if (p.node_id < drivers::kJr3MinNodeId || p.node_id > drivers::kJr3MaxNodeId) {
    bad_parameter("node_id", "1–127", p.node_id);
  }
  node_id_ = static_cast<std::uint8_t>(p.node_id);
  for (std::size_t i = 0; i < 3; ++i) {
    force_fs_[i] = full_scale_units(p.force_full_scale_n[i], 1.0, "force_full_scale_n");
    moment_fs_[i] = full_scale_units(p.moment_full_scale_nm[i], 10.0, "moment_full_scale_nm");
    if (!std::isfinite(p.force_offset_n[i])) {
      bad_parameter("force_offset_n", "finite", p.force_offset_n[i]);
    }
    if (!std::isfinite(p.moment_offset_nm[i])) {
      bad_parameter("moment_offset_nm", "finite", p.moment_offset_nm[i]);
    }
    sensor_offset_[i] = p.force_offset_n[i];
    sensor_offset_[i + 3] = p.moment_offset_nm[i];
    noise_stddev_[i] = p.force_noise_n;
    noise_stddev_[i + 3] = p.moment_noise_nm;
  }
  if (!(p.force_noise_n >= 0.0 && std::isfinite(p.force_noise_n))) {
    bad_parameter("force_noise_n", "a finite standard deviation ≥ 0", p.force_noise_n);
  }
  if (!(p.moment_noise_nm >= 0.0 && std::isfinite(p.moment_noise_nm))) {
    bad_parameter("moment_noise_nm", "a finite standard deviation ≥ 0", p.moment_noise_nm);
  }
  if (!(p.boot_time_s >= 0.0 && p.boot_time_s <= 60.0)) {
    bad_parameter("boot_time_s", "a time in [0, 60] s", p.boot_time_s);
  }
  boot_time_ns_ = static_cast<std::int64_t>(std::llround(p.boot_time_s * kNsPerS));
  if (!(p.sensor_frame_rate_hz > 0.0 && p.sensor_frame_rate_hz <= 1e6)) {
    bad_parameter("sensor_frame_rate_hz", "a rate in (0, 1e6] Hz", p.sensor_frame_rate_hz);
  }
  sensor_frame_rate_hz_ = p.sensor_frame_rate_hz;
  reboot();
}

bool SimulatedJr3::accepts(const CanFrame& frame) const noexcept {
  if (frame.extended() || frame.error()) return false;
  const std::uint32_t id = frame.identifier();
  if (id == static_cast<std::uint32_t>(Jr3Opcode::sync)) {
    return mode_ == SimulatedJr3Mode::sync || mode_ == SimulatedJr3Mode::async;
  }
  if ((id & drivers::kJr3NodeIdMask) != node_id_) return false;
  Jr3Opcode op{};
  return drivers::jr3_opcode_from_base(id & drivers::kJr3OpcodeMask, op) &&
         !drivers::jr3_is_node_output(op) && op != Jr3Opcode::sync;
}

void SimulatedJr3::reboot() noexcept {
  mode_ = SimulatedJr3Mode::booting;
  boot_clock_armed_ = false;
  initialised_ = false;
  sample_scheduled_ = false;
  sync_received_ = false;
  zero_pending_ = false;
  queue_head_ = 0;
  queue_size_ = 0;
}

void SimulatedJr3::power_up_state() noexcept {
  mode_ = SimulatedJr3Mode::stopped;
  initialised_ = false;
  cutoff_centihz_ = 0;
  period_us_ = 0;
  sample_scheduled_ = false;
  sync_received_ = false;
  counter_ = 0;
  sensor_frames_ = 0.0;
  zero_pending_ = false;
  zero_offset_ = {};
  filter_primed_ = false;
}

void SimulatedJr3::set_wrench(const std::array<double, 3>& force_n,
                              const std::array<double, 3>& moment_nm) noexcept {
  for (std::size_t i = 0; i < 3; ++i) {
    load_[i] = force_n[i];
    load_[i + 3] = moment_nm[i];
  }
}

void SimulatedJr3::queue_ack(bool with_full_scales,
                             const std::array<std::uint16_t, 3>& fs) noexcept {
  if (acks_suppressed_ || queue_size_ == kQueueCapacity) {
    ++counters_.acks_dropped;
    return;
  }
  const Jr3AckState state = initialised_ ? Jr3AckState::ready : Jr3AckState::not_initialised;
  queue_[(queue_head_ + queue_size_) % kQueueCapacity] =
      with_full_scales ? drivers::jr3_ack_full_scales(node_id_, state, fs)
                       : drivers::jr3_ack(node_id_, state);
  ++queue_size_;
}

void SimulatedJr3::on_frame(const CanFrame& frame, std::int64_t now_ns) noexcept {
  if (silent_) return;
  if (mode_ == SimulatedJr3Mode::booting) {
    ++counters_.ignored_while_booting;
    return;
  }
  const Jr3Decoded d = drivers::decode_jr3(frame);
  if (!d.ok()) {
    ++counters_.malformed_commands;
    return;
  }
  const Jr3Message& m = d.message;
  if (m.opcode == Jr3Opcode::sync) {
    // main.cpp: the CAN ISR sets a flag; the loop sends one pair when acquisition runs.
    if (mode_ == SimulatedJr3Mode::sync || mode_ == SimulatedJr3Mode::async) {
      sync_received_ = true;
    }
    return;
  }
  ++counters_.commands;
  switch (m.opcode) {
    case Jr3Opcode::start_sync:
      cutoff_centihz_ = m.cutoff_centihz;
      initialised_ = true;
      mode_ = SimulatedJr3Mode::sync;
      sample_scheduled_ = false;
      break;
    case Jr3Opcode::start_async:
      cutoff_centihz_ = m.cutoff_centihz;
      period_us_ = m.period_us;
      initialised_ = true;
      mode_ = SimulatedJr3Mode::async;
      next_sample_ns_ = now_ns + static_cast<std::int64_t>(period_us_) * 1000;
      sample_scheduled_ = true;
      break;
    case Jr3Opcode::stop:
      mode_ = SimulatedJr3Mode::stopped;
      sample_scheduled_ = false;
      sync_received_ = false;
      break;
    case Jr3Opcode::zero_offsets:
      // The firmware sets a flag that its sensor thread applies at the next sensor frame; the
      // ACK is sent at once, and the pair read before the offset applied follows it.
      zero_pending_ = true;
      break;
    case Jr3Opcode::set_filter:
      cutoff_centihz_ = m.cutoff_centihz;
      break;
    case Jr3Opcode::reset:
      // main.cpp: re-reads the calibration (blocking) and answers with an ACK; no BOOTUP, and
      // streaming, filter and offsets stay as they were.
      break;
    default:  // GET_STATE, GET_FS_*: answered below
      break;
  }
  if (m.opcode == Jr3Opcode::get_fs_forces) {
    queue_ack(true, force_fs_);
  } else if (m.opcode == Jr3Opcode::get_fs_moments) {
    queue_ack(true, moment_fs_);
  } else {
    queue_ack(false, {});
  }
}

void SimulatedJr3::update_filter(std::int64_t now_ns) noexcept {
  const double dt_s = static_cast<double>(now_ns - last_cycle_ns_) / kNsPerS;
  last_cycle_ns_ = now_ns;
  // A frozen sensor delivers no frames: the firmware's shared reading and counter stay.
  if (frozen_) return;
  sensor_frames_ += dt_s * sensor_frame_rate_hz_;
  if (sensor_frames_ >= 65536.0) sensor_frames_ -= 65536.0 * std::floor(sensor_frames_ / 65536.0);
  counter_ = static_cast<std::uint16_t>(sensor_frames_);
  const double cutoff_hz = drivers::jr3_cutoff_hz(cutoff_centihz_);
  // First-order IIR low-pass (exponential moving average) as in the firmware; cutoff 0 = off.
  const double alpha =
      !filter_primed_ || cutoff_centihz_ == 0
          ? 1.0
          : (dt_s > 0.0 ? 1.0 - std::exp(-2.0 * std::numbers::pi * cutoff_hz * dt_s) : 0.0);
  for (std::size_t i = 0; i < 6; ++i) {
    const double x = load_[i] + sensor_offset_[i] + noise_stddev_[i] * unit_normal_(rng_);
    filtered_[i] += alpha * (x - filtered_[i]);
    output_[i] = filtered_[i] - zero_offset_[i];
  }
  filter_primed_ = true;
}

void SimulatedJr3::send(const CanFrame& frame, CanPort& tx) noexcept {
  if (tx.send(frame) == CanIo::ok) {
    ++counters_.frames_sent;
  } else {
    ++counters_.tx_failures;
  }
}

void SimulatedJr3::send_sample(CanPort& tx) noexcept {
  ++counters_.samples;
  const std::uint16_t counter = counter_;
  std::array<std::int16_t, 3> f{};
  std::array<std::int16_t, 3> m{};
  bool saturated = false;
  for (std::size_t i = 0; i < 3; ++i) {
    double fv = output_[i];
    double mv = output_[i + 3];
    if (overload_) {  // twice the full scale, in the direction of the load
      fv += (fv < 0.0 ? -2.0 : 2.0) * drivers::jr3_force_full_scale_n(force_fs_[i]);
      mv += (mv < 0.0 ? -2.0 : 2.0) * drivers::jr3_moment_full_scale_nm(moment_fs_[i]);
    }
    f[i] = quantise(fv, drivers::kJr3ForceCountsPerFullScale, force_fs_[i]);
    m[i] = quantise(mv, drivers::kJr3MomentCountsPerFullScale, moment_fs_[i]);
    saturated = saturated || f[i] == drivers::kJr3SaturationCounts ||
                f[i] == -drivers::kJr3SaturationCounts || m[i] == drivers::kJr3SaturationCounts ||
                m[i] == -drivers::kJr3SaturationCounts;
  }
  if (saturated) ++counters_.saturated_samples;
  if (silent_) return;

  CanFrame forces = drivers::encode_jr3(drivers::jr3_forces(node_id_, f, counter));
  if (malformed_forces_ > 0) {
    --malformed_forces_;
    forces.length = 5;
  }
  send(forces, tx);

  if (dropped_moments_ > 0) {
    --dropped_moments_;
    return;
  }
  std::uint16_t moment_counter = counter;
  if (counter_mismatch_ > 0) {
    --counter_mismatch_;
    moment_counter = static_cast<std::uint16_t>(counter + 0x8000U);
  }
  send(drivers::encode_jr3(drivers::jr3_moments(node_id_, m, moment_counter)), tx);
}

void SimulatedJr3::on_cycle(std::int64_t now_ns, CanPort& tx) noexcept {
  if (!clock_started_) {
    clock_started_ = true;
    last_cycle_ns_ = now_ns;
  }
  if (mode_ == SimulatedJr3Mode::booting) {
    last_cycle_ns_ = now_ns;
    if (!boot_clock_armed_) {
      boot_clock_armed_ = true;
      boot_done_ns_ = now_ns + boot_time_ns_;
    }
    if (now_ns < boot_done_ns_) return;
    power_up_state();
    if (!silent_) {
      ++counters_.bootups;
      send(drivers::encode_jr3(drivers::jr3_command(Jr3Opcode::bootup, node_id_)), tx);
    }
    return;
  }

  update_filter(now_ns);
  while (queue_size_ > 0) {
    const Jr3Message& ack = queue_[queue_head_];
    queue_head_ = (queue_head_ + 1) % kQueueCapacity;
    --queue_size_;
    if (silent_) continue;
    ++counters_.acks;
    send(drivers::encode_jr3(ack), tx);
  }
  const bool zero_acknowledged = zero_pending_;
  bool sampled = false;
  if (sync_received_) {  // main.cpp answers a SYNC whenever acquisition runs, async too
    sync_received_ = false;
    if (mode_ == SimulatedJr3Mode::sync || mode_ == SimulatedJr3Mode::async) {
      ++counters_.sync_answers;
      send_sample(tx);
      sampled = true;
    }
  }
  if (mode_ == SimulatedJr3Mode::async && sample_scheduled_) {
    const std::int64_t period_ns = static_cast<std::int64_t>(period_us_) * 1000;
    int sent = 0;
    while (now_ns >= next_sample_ns_ && sent < kMaxCatchUpSamples) {
      send_sample(tx);
      sampled = true;
      next_sample_ns_ += period_ns;
      ++sent;
    }
    // Far behind (a long simulation step): resynchronise instead of bursting.
    if (now_ns >= next_sample_ns_) next_sample_ns_ = now_ns + period_ns;
  }
  // The offset of a ZERO_OFFS acknowledged this loop applies after the pair read before it.
  if (zero_acknowledged && (sampled || mode_ == SimulatedJr3Mode::stopped) && !frozen_) {
    zero_pending_ = false;
    zero_offset_ = filtered_;
    for (std::size_t i = 0; i < 6; ++i) output_[i] = filtered_[i] - zero_offset_[i];
  }
}

}  // namespace teleassist::hil_mocks
