// The `ipc` section (DESIGN §6): shipped values, relative profile path, round trip, every
// validation error naming file, key path and expectation.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "config_test_support.hpp"
#include "teleassist/config/loader.hpp"

namespace teleassist::config {
namespace {

using test::load_errors;
using test::shipped_config;
using test::TempDir;
using ::testing::HasSubstr;

TEST(ConfigIpc, ShippedConfigsUseTheLoopbackProfileAndDefaults) {
  for (const char* name : {"hard_drive.yaml", "sliding_object_1dof.yaml"}) {
    SCOPED_TRACE(name);
    const Configuration c = load_configuration(shipped_config(name));
    EXPECT_EQ(c.ipc.dds.profile,
              (shipped_config("dds") / "cyclonedds-loopback.xml").lexically_normal());
    EXPECT_EQ(c.ipc.event_stream, EventStreamParameters{});
    // A label is valid while the classifier republishes it (docs/ipc.md "Label validity").
    EXPECT_EQ(c.ipc.labels.timeout_s, 0.5);
    EXPECT_EQ(c.ipc.labels.republish_period_s, 0.1);
    EXPECT_EQ(c.ipc.classifier.priority, 40);
    EXPECT_TRUE(c.ipc.classifier.cpu_affinity.empty());
  }
}

TEST(ConfigIpc, AllKeysLoadAndRoundTrip) {
  TempDir dir;
  dir.write("profile.xml", "<CycloneDDS/>");
  const auto file = dir.write("ipc.yaml",
                              "scenario: {name: hard_drive}\n"
                              "ipc:\n"
                              "  event_stream: {transport: dds, name: /ta-ev, event_capacity: 64, "
                              "sample_capacity: 1024, access: group, group: video}\n"
                              "  dds: {domain_id: 17, profile: profile.xml, status_rate_hz: 2.5}\n"
                              "  labels: {timeout_s: 0.25, republish_period_s: 0.05}\n"
                              "  classifier: {priority: 30, cpu_affinity: [1, 3]}\n");
  const Configuration c = load_configuration(file);
  EXPECT_EQ(c.ipc.event_stream.transport, EventStreamTransport::dds);
  EXPECT_EQ(c.ipc.event_stream.name, "/ta-ev");
  EXPECT_EQ(c.ipc.event_stream.event_capacity, 64);
  EXPECT_EQ(c.ipc.event_stream.sample_capacity, 1024);
  EXPECT_EQ(c.ipc.event_stream.access, ShmAccess::group);
  EXPECT_EQ(c.ipc.event_stream.group, "video");
  EXPECT_EQ(c.ipc.dds.domain_id, 17);
  EXPECT_EQ(c.ipc.dds.profile, dir.path() / "profile.xml");
  EXPECT_EQ(c.ipc.dds.status_rate_hz, 2.5);
  EXPECT_EQ(c.ipc.labels.timeout_s, 0.25);
  EXPECT_EQ(c.ipc.labels.republish_period_s, 0.05);
  EXPECT_EQ(c.ipc.classifier.priority, 30);
  EXPECT_EQ(c.ipc.classifier.cpu_affinity, (std::vector<int>{1, 3}));
  const std::string text = to_yaml(c);
  EXPECT_EQ(load_configuration_from_string(text, dir.path() / "again.yaml"), c);
}

struct BadIpc {
  const char* yaml;      // the ipc section's body
  const char* expected;  // "<key path>: expected ..." part of the message
};

class ConfigIpcErrors : public ::testing::TestWithParam<BadIpc> {};

TEST_P(ConfigIpcErrors, NameTheFileKeyAndExpectation) {
  TempDir dir;
  const auto file =
      dir.write("bad.yaml", std::string("scenario: {name: hard_drive}\nipc:\n") + GetParam().yaml);
  const ConfigErrors errors = load_errors(file);
  ASSERT_EQ(errors.size(), 1U) << errors.what();
  const std::string message = errors.errors()[0].what();
  EXPECT_THAT(message, ::testing::StartsWith(file.string() + ":"));
  EXPECT_THAT(message, HasSubstr(GetParam().expected));
}

INSTANTIATE_TEST_SUITE_P(
    Every, ConfigIpcErrors,
    ::testing::Values(
        BadIpc{"  event_stream: {transport: udp}\n",
               "ipc.event_stream.transport: expected shm or dds, got 'udp'"},
        BadIpc{"  event_stream: {name: no-slash}\n",
               "ipc.event_stream.name: expected a POSIX shm name: '/' followed by 1-254 "
               "characters without '/', got 'no-slash'"},
        BadIpc{"  event_stream: {name: /a/b}\n", "ipc.event_stream.name: expected a POSIX shm"},
        BadIpc{"  event_stream: {event_capacity: 1000}\n",
               "ipc.event_stream.event_capacity: expected a power of two in [2, 16777216] (ring "
               "indices are masked), got 1000"},
        BadIpc{"  event_stream: {sample_capacity: 0}\n",
               "ipc.event_stream.sample_capacity: expected an integer in [2, 16777216], got 0"},
        BadIpc{"  event_stream: {access: world}\n",
               "ipc.event_stream.access: expected owner or group, got 'world'"},
        BadIpc{"  event_stream: {access: group}\n",
               "ipc.event_stream.access: expected a group name in 'group' when access is group"},
        BadIpc{"  event_stream: {group: video}\n",
               "ipc.event_stream.group: expected no group unless access is group (the segment "
               "is owner-only, mode 0600), got 'video'"},
        BadIpc{"  dds: {domain_id: 233}\n",
               "ipc.dds.domain_id: expected an integer in [0, 232], got 233"},
        BadIpc{"  dds: {profile: missing.xml}\n",
               "ipc.dds.profile: expected an existing Cyclone DDS XML file (relative to the "
               "config file), got '"},
        BadIpc{"  dds: {status_rate_hz: 0}\n",
               "ipc.dds.status_rate_hz: expected a number in (0, 1000], got 0"},
        BadIpc{"  labels: {timeout_s: 61}\n",
               "ipc.labels.timeout_s: expected a number in (0, 60], got 61"},
        BadIpc{"  labels: {republish_period_s: 0}\n",
               "ipc.labels.republish_period_s: expected a number in (0, 60], got 0"},
        BadIpc{"  labels: {timeout_s: 0.5, republish_period_s: 0.5}\n",
               "ipc.labels.republish_period_s: expected republish_period_s (0.5 s) below "
               "timeout_s (0.5 s), so a live classifier's label never lapses"},
        BadIpc{"  labels: {timeout_s: 0.05}\n",
               "ipc.labels.timeout_s: expected republish_period_s (0.1 s) below timeout_s "
               "(0.05 s)"},
        BadIpc{"  classifier: {priority: 0}\n",
               "ipc.classifier.priority: expected an integer in [1, 99], got 0"},
        BadIpc{"  classifier: {cpu_affinity: [1, 1]}\n",
               "ipc.classifier.cpu_affinity[1]: expected each CPU at most once"},
        BadIpc{"  classifier: {cpu_affinity: [1024]}\n",
               "ipc.classifier.cpu_affinity[0]: expected an integer in [0, 1023], got 1024"},
        BadIpc{"  labels: {timeout: 1}\n", "ipc.labels.timeout: expected one of the keys"}));

}  // namespace
}  // namespace teleassist::config
