// Options from the `ipc` configuration section.
#include "teleassist/ipc/from_config.hpp"

#include <gtest/gtest.h>

namespace teleassist::ipc {
namespace {

TEST(IpcFromConfig, EventStreamAndLabelGateOptions) {
  config::EventStreamParameters p;
  p.name = "/x";
  p.event_capacity = 256;
  p.sample_capacity = 1024;
  p.access = config::ShmAccess::group;
  p.group = "video";
  const EventStreamOptions o = event_stream_options(p);
  EXPECT_EQ(o.name, "/x");
  EXPECT_EQ(o.geometry.event_capacity, 256U);
  EXPECT_EQ(o.geometry.sample_capacity, 1024U);
  EXPECT_EQ(o.access, SegmentAccess::group);
  EXPECT_EQ(o.group, "video");
  EXPECT_EQ(event_stream_options(config::EventStreamParameters{}).access, SegmentAccess::owner);
  EXPECT_EQ(label_gate_options(config::LabelParameters{0.25}).timeout_ns, 250'000'000);
}

}  // namespace
}  // namespace teleassist::ipc
