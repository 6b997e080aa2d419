// HeartbeatProducer (heartbeat_producer.hpp).

#include "teleassist/drivers/heartbeat_producer.hpp"

#include <stdexcept>
#include <string>

#include "teleassist/drivers/canopen.hpp"

namespace teleassist::drivers {

HeartbeatProducer::HeartbeatProducer(int node_id, std::int64_t producer_time_ns)
    : node_id_(node_id), producer_time_ns_(producer_time_ns) {
  if (node_id < 1 || node_id > 127) {
    throw std::invalid_argument("heartbeat producer: node ID " + std::to_string(node_id) +
                                " outside [1, 127]");
  }
  if (producer_time_ns <= 0) throw std::invalid_argument("heartbeat producer: time must be > 0");
}

void HeartbeatProducer::on_cycle(std::int64_t now_ns, CanPort& tx) noexcept {
  if (any_ && now_ns - last_ns_ < producer_time_ns_) return;
  // Due: the next one a producer time after this one (no catching up after a stall: one
  // heartbeat says as much as several).
  any_ = true;
  last_ns_ = now_ns;
  if (tx.send(canopen::encode_heartbeat(node_id_, canopen::NmtState::operational)) == CanIo::ok) {
    ++sent_;
  } else {
    ++failed_;
  }
}

}  // namespace teleassist::drivers
