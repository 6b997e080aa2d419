// HeartbeatProducer (heartbeat_producer.hpp): the controller's CiA 301 heartbeat, 0x700 + node
// ID with NMT state operational, once per producer time, sent from the cycle without blocking.
#include "teleassist/drivers/heartbeat_producer.hpp"

#include <gtest/gtest.h>

#include <stdexcept>

#include "loopback_can_port.hpp"
#include "teleassist/drivers/canopen.hpp"

namespace teleassist::drivers {
namespace {

namespace co = canopen;
constexpr std::int64_t kMs = 1'000'000;

TEST(HeartbeatProducer, OneOperationalHeartbeatPerProducerTime) {
  test::LoopbackCanPort a("test:a");
  test::LoopbackCanPort b("test:b");
  test::LoopbackCanPort::connect(a, b);
  HeartbeatProducer heartbeat(127, 50 * kMs);
  EXPECT_FALSE(heartbeat.accepts(co::encode_heartbeat(127, co::NmtState::operational)));
  // 1 kHz cycles for 120 ms: at 0, 50 and 100 ms.
  for (std::int64_t t = 0; t <= 120; ++t) heartbeat.on_cycle(1'000 * kMs + t * kMs, a);
  ASSERT_EQ(a.sent.size(), 3U);
  for (const auto& frame : a.sent) {
    EXPECT_EQ(frame.id, 0x700U + 127U);  // CiA 301 §7.2.8.3.2.1
    const auto message = co::decode_heartbeat(frame);
    EXPECT_EQ(message.error, co::Malformed::none);
    EXPECT_EQ(message.node, 127);
    EXPECT_EQ(message.state, co::NmtState::operational);
  }
  EXPECT_EQ(heartbeat.sent(), 3U);
}

TEST(HeartbeatProducer, AFailedSendIsCountedAndTheNextDueOneGoesOut) {
  test::LoopbackCanPort a("test:a");
  test::LoopbackCanPort b("test:b");
  test::LoopbackCanPort::connect(a, b);
  HeartbeatProducer heartbeat(100, 10 * kMs);
  a.set_state(CanBusState::bus_off);
  heartbeat.on_cycle(0, a);
  EXPECT_EQ(heartbeat.failed(), 1U);
  a.set_state(CanBusState::error_active);
  heartbeat.on_cycle(5 * kMs, a);  // not due yet
  heartbeat.on_cycle(10 * kMs, a);
  EXPECT_EQ(heartbeat.sent(), 1U);
  EXPECT_THROW(HeartbeatProducer(0, kMs), std::invalid_argument);
  EXPECT_THROW(HeartbeatProducer(128, kMs), std::invalid_argument);
  EXPECT_THROW(HeartbeatProducer(1, 0), std::invalid_argument);
}

}  // namespace
}  // namespace teleassist::drivers
