// Jr3Sensor: start-up state machine, ACK timeouts and retries, force/moment pairing, staleness
// [DESIGN §5, docs/jr3.md].
#include "teleassist/drivers/jr3_sensor.hpp"

#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace teleassist::drivers {
namespace {

constexpr double kNsPerS = 1e9;
constexpr int kMaxAckRetries = 100;

[[noreturn]] void bad_parameter(const std::string& field, const std::string& expected,
                                double value) {
  throw std::invalid_argument("jr3 node: " + field + ": expected " + expected + ", got " +
                              std::to_string(value));
}

std::int64_t to_ns(double seconds) {
  return static_cast<std::int64_t>(std::llround(seconds * kNsPerS));
}

bool saturated(const std::array<std::int16_t, 3>& raw) noexcept {
  for (const std::int16_t v : raw) {
    if (std::abs(static_cast<int>(v)) >= kJr3SaturationCounts) return true;
  }
  return false;
}

}  // namespace

const char* to_string(Jr3SensorState state) noexcept {
  switch (state) {
    case Jr3SensorState::ping:
      return "ping";
    case Jr3SensorState::start:
      return "start";
    case Jr3SensorState::query_force_scales:
      return "query_force_scales";
    case Jr3SensorState::query_moment_scales:
      return "query_moment_scales";
    case Jr3SensorState::settle:
      return "settle";
    case Jr3SensorState::zero:
      return "zero";
    case Jr3SensorState::running:
      return "running";
    case Jr3SensorState::fault:
      return "fault";
  }
  return "?";
}

Jr3Sensor::Jr3Sensor(const config::Jr3Parameters& p, int ack_retries) {
  if (p.node_id < kJr3MinNodeId || p.node_id > kJr3MaxNodeId) {
    bad_parameter("node_id", "1–127", p.node_id);
  }
  if (!(p.cutoff_hz > 0.0 && p.cutoff_hz <= 655.35)) {
    bad_parameter("cutoff_hz", "a cutoff in (0, 655.35] Hz", p.cutoff_hz);
  }
  const double period_us = std::round(p.sample_period_s * 1e6);
  if (!(period_us >= 1.0 && period_us <= 1e6)) {
    bad_parameter("sample_period_s", "a period in [1e-6, 1] s", p.sample_period_s);
  }
  if (!(p.ack_timeout_s > 0.0 && p.ack_timeout_s <= 60.0)) {
    bad_parameter("ack_timeout_s", "a timeout in (0, 60] s", p.ack_timeout_s);
  }
  if (!(p.settle_s >= 0.0 && p.settle_s <= 600.0)) {
    bad_parameter("settle_s", "a time in [0, 600] s", p.settle_s);
  }
  if (p.stale_cycles < 1) bad_parameter("stale_cycles", "at least 1", p.stale_cycles);
  if (ack_retries < 0 || ack_retries > kMaxAckRetries) {
    bad_parameter("ack_retries", "0–100", ack_retries);
  }
  node_id_ = static_cast<std::uint8_t>(p.node_id);
  period_us_ = static_cast<std::uint32_t>(period_us);
  ack_timeout_ns_ = to_ns(p.ack_timeout_s);
  settle_ns_ = to_ns(p.settle_s);
  stale_cycles_ = static_cast<std::uint32_t>(p.stale_cycles);
  max_attempts_ = 1 + ack_retries;
  sync_acquisition_ = p.acquisition == config::Jr3Acquisition::sync;
  status_.cutoff_centihz = jr3_cutoff_centihz(p.cutoff_hz);
  begin_startup();
}

bool Jr3Sensor::accepts(const CanFrame& frame) const noexcept {
  if (frame.extended() || frame.error()) return false;
  const std::uint32_t id = frame.identifier();
  if ((id & kJr3NodeIdMask) != node_id_) return false;
  Jr3Opcode op{};
  return jr3_opcode_from_base(id & kJr3OpcodeMask, op) && jr3_is_node_output(op);
}

void Jr3Sensor::on_frame(const CanFrame& frame, std::int64_t now_ns) noexcept {
  ++status_.counters.frames;
  const Jr3Decoded d = decode_jr3(frame);
  if (!d.ok()) {
    ++status_.counters.malformed;
    return;
  }
  switch (d.message.opcode) {
    case Jr3Opcode::bootup:
      ++status_.counters.bootups;
      begin_startup();
      break;
    case Jr3Opcode::ack:
      handle_ack(d.message, now_ns);
      break;
    case Jr3Opcode::forces:
    case Jr3Opcode::moments:
      handle_data(d.message, frame.timestamp_ns != 0 ? frame.timestamp_ns : now_ns);
      break;
    default:  // commands are never accepted (accepts() filters them)
      break;
  }
}

void Jr3Sensor::begin_startup() noexcept {
  ++status_.counters.startups;
  status_.state = Jr3SensorState::ping;
  status_.wrench = {};
  status_.wrench_valid = false;
  status_.stale = false;
  status_.cycles_since_pair = 0;
  status_.force_full_scales = {};
  status_.moment_full_scales = {};
  status_.fault_command = Jr3Opcode::sync;
  pending_ = {};
  forces_ = {};
  moments_ = {};
  force_scales_known_ = false;
  moment_scales_known_ = false;
  pair_since_cycle_ = false;
  pair_since_running_ = false;
  have_last_counter_ = false;
  drop_after_zero_ = 0;
  filter_requested_ = false;  // the next START carries the current cutoff
  zero_requested_ = false;    // start-up zeroes
  restart_requested_ = false;
}

void Jr3Sensor::handle_ack(const Jr3Message& ack, std::int64_t now_ns) noexcept {
  if (!pending_.active || pending_.rejected) {
    ++status_.counters.unexpected_acks;
    return;
  }
  const bool ready = ack.state == Jr3AckState::ready;
  bool accepted = false;
  switch (pending_.opcode) {
    case Jr3Opcode::get_state:  // a ping: any answer proves the node is there
      accepted = true;
      status_.state = Jr3SensorState::start;
      break;
    case Jr3Opcode::start_sync:
    case Jr3Opcode::start_async:
      accepted = ready;
      if (accepted) status_.state = Jr3SensorState::query_force_scales;
      break;
    case Jr3Opcode::get_fs_forces:
      accepted = ready && ack.has_full_scales;
      if (accepted) {
        status_.force_full_scales = ack.full_scales;
        force_scales_known_ = true;
        status_.state = Jr3SensorState::query_moment_scales;
      }
      break;
    case Jr3Opcode::get_fs_moments:
      accepted = ready && ack.has_full_scales;
      if (accepted) {
        status_.moment_full_scales = ack.full_scales;
        moment_scales_known_ = true;
        status_.state = Jr3SensorState::settle;
        settle_until_ns_ = now_ns + settle_ns_;
      }
      break;
    case Jr3Opcode::zero_offsets:
      accepted = ready;
      // The pairs right behind this ACK may have been sampled with the old offset.
      if (accepted) drop_after_zero_ = kJr3PairsDroppedAfterZero;
      if (accepted && status_.state == Jr3SensorState::zero) {
        status_.state = Jr3SensorState::running;
        status_.cycles_since_pair = 0;
        status_.stale = false;
        pair_since_running_ = false;
      }
      break;
    default:  // SET_FILTER, or ZERO_OFFS requested at run time
      accepted = ready;
      break;
  }
  if (accepted) {
    ++status_.counters.acks;
    pending_.active = false;
  } else {
    ++status_.counters.rejected_acks;
    pending_.rejected = true;  // on_cycle resends (or gives up) without waiting for the timeout
  }
}

void Jr3Sensor::handle_data(const Jr3Message& m, std::int64_t timestamp_ns) noexcept {
  if (!force_scales_known_ || !moment_scales_known_) {
    ++status_.counters.early_data;
    return;
  }
  const bool is_force = m.opcode == Jr3Opcode::forces;
  Half& same = is_force ? forces_ : moments_;
  Half& other = is_force ? moments_ : forces_;
  if (other.present && other.counter == m.counter) {
    Half incoming{true, m.counter, m.values};
    publish(is_force ? incoming : other, is_force ? other : incoming, timestamp_ns);
    other = {};
    same = {};
    return;
  }
  // The counter increments per sample, so a waiting half with another counter never gets its
  // partner, and a second half of the same kind replaces the first.
  if (same.present) ++status_.counters.unpaired;
  if (other.present) {
    ++status_.counters.unpaired;
    other = {};
  }
  same = {true, m.counter, m.values};
}

void Jr3Sensor::publish(const Half& f, const Half& m, std::int64_t timestamp_ns) noexcept {
  if (drop_after_zero_ > 0) {
    --drop_after_zero_;
    ++status_.counters.dropped_after_zero;
    return;
  }
  // The same counter again: the firmware repeats its last pair when the sensor's frame read
  // blocks (cable or sensor power lost). Not a measurement; staleness counts on.
  if (have_last_counter_ && f.counter == last_counter_) {
    ++status_.counters.repeated_pairs;
    return;
  }
  have_last_counter_ = true;
  last_counter_ = f.counter;
  Jr3Wrench& w = status_.wrench;
  for (std::size_t i = 0; i < 3; ++i) {
    w.force_n[i] = jr3_force_n(f.raw[i], status_.force_full_scales[i]);
    w.moment_nm[i] = jr3_moment_nm(m.raw[i], status_.moment_full_scales[i]);
  }
  w.counter = f.counter;
  w.timestamp_ns = timestamp_ns;
  w.saturated = saturated(f.raw) || saturated(m.raw);
  ++status_.counters.pairs;
  if (w.saturated) ++status_.counters.saturated;
  pair_since_cycle_ = true;
  if (status_.state == Jr3SensorState::running) {
    pair_since_running_ = true;
    status_.cycles_since_pair = 0;
    status_.stale = false;
    status_.wrench_valid = true;
  }
}

void Jr3Sensor::send_command(Jr3Opcode opcode, std::int64_t now_ns, CanPort& tx,
                             bool retry) noexcept {
  Jr3Message m = jr3_command(opcode, node_id_);
  if (opcode == Jr3Opcode::start_sync) {
    m = jr3_start_sync(node_id_, status_.cutoff_centihz);
    filter_requested_ = false;  // this START carries the latest cutoff
  } else if (opcode == Jr3Opcode::start_async) {
    m = jr3_start_async(node_id_, status_.cutoff_centihz, period_us_);
    filter_requested_ = false;
  } else if (opcode == Jr3Opcode::set_filter) {
    m = jr3_set_filter(node_id_, status_.cutoff_centihz);
  }
  // A frame the port refuses is as lost as one that never gets an ACK: the timeout and the
  // retries handle both, so a bus-off during start-up ends in `fault`, not in a silent wait.
  if (tx.send(encode_jr3(m)) != CanIo::ok) ++status_.counters.tx_failures;
  if (retry) {
    ++status_.counters.retries;
    ++pending_.attempts;
  } else {
    pending_.attempts = 1;
  }
  pending_.active = true;
  pending_.rejected = false;
  pending_.opcode = opcode;
  pending_.sent_ns = now_ns;
}

void Jr3Sensor::enter_fault() noexcept {
  ++status_.counters.faults;
  status_.fault_command = pending_.opcode;
  status_.state = Jr3SensorState::fault;
  status_.wrench_valid = false;
  pending_ = {};
}

void Jr3Sensor::update_staleness() noexcept {
  if (pair_since_cycle_) {
    status_.cycles_since_pair = 0;
  } else if (status_.cycles_since_pair < UINT32_MAX) {
    ++status_.cycles_since_pair;
  }
  pair_since_cycle_ = false;
  const bool stale = status_.cycles_since_pair >= stale_cycles_;
  if (stale && !status_.stale) ++status_.counters.stale_events;
  status_.stale = stale;
  status_.wrench_valid = pair_since_running_ && !stale;
}

void Jr3Sensor::on_cycle(std::int64_t now_ns, CanPort& tx) noexcept {
  if (restart_requested_) begin_startup();
  if (status_.state == Jr3SensorState::running) {
    update_staleness();
  } else {
    pair_since_cycle_ = false;
  }
  if (status_.state == Jr3SensorState::fault) return;

  if (pending_.active) {
    if (!pending_.rejected && now_ns - pending_.sent_ns < ack_timeout_ns_) return;
    if (!pending_.rejected) ++status_.counters.ack_timeouts;
    if (pending_.attempts >= max_attempts_) {
      enter_fault();
      return;
    }
    send_command(pending_.opcode, now_ns, tx, true);
    return;
  }

  switch (status_.state) {
    case Jr3SensorState::ping:
      send_command(Jr3Opcode::get_state, now_ns, tx, false);
      break;
    case Jr3SensorState::start:
      send_command(sync_acquisition_ ? Jr3Opcode::start_sync : Jr3Opcode::start_async, now_ns, tx,
                   false);
      break;
    case Jr3SensorState::query_force_scales:
      send_command(Jr3Opcode::get_fs_forces, now_ns, tx, false);
      break;
    case Jr3SensorState::query_moment_scales:
      send_command(Jr3Opcode::get_fs_moments, now_ns, tx, false);
      break;
    case Jr3SensorState::settle:
      if (now_ns >= settle_until_ns_) {
        status_.state = Jr3SensorState::zero;
        send_command(Jr3Opcode::zero_offsets, now_ns, tx, false);
      }
      break;
    case Jr3SensorState::zero:  // ZERO_OFFS goes out as settle ends; this is its safety net
      send_command(Jr3Opcode::zero_offsets, now_ns, tx, false);
      break;
    case Jr3SensorState::running:
      if (filter_requested_) {
        filter_requested_ = false;
        send_command(Jr3Opcode::set_filter, now_ns, tx, false);
      } else if (zero_requested_) {
        zero_requested_ = false;
        send_command(Jr3Opcode::zero_offsets, now_ns, tx, false);
      }
      break;
    case Jr3SensorState::fault:
      break;
  }
}

bool Jr3Sensor::set_filter(double cutoff_hz) noexcept {
  if (!(cutoff_hz > 0.0 && cutoff_hz <= 655.35)) return false;
  status_.cutoff_centihz = jr3_cutoff_centihz(cutoff_hz);
  // Served in running; a START_ASYNC sent after this call carries it instead.
  filter_requested_ = true;
  return true;
}

bool Jr3Sensor::zero() noexcept {
  if (status_.state != Jr3SensorState::running) return false;
  zero_requested_ = true;
  return true;
}

void Jr3Sensor::restart() noexcept {
  restart_requested_ = true;
}

}  // namespace teleassist::drivers
