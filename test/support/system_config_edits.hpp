#pragma once
// The configuration edits shared by the tests that run teleassist-hil, teleassist-rt and
// teleassist-classifier together (system_process_test, remote_classifier_process_test), as
// (from, to) pairs for HilProcessFixture::prepare: fault windows wide enough for a loaded
// machine, a damped rendered object, and an event stream and DDS domain of this test only.
#include <string>
#include <utility>
#include <vector>

namespace teleassist::test {

inline std::vector<std::pair<std::string, std::string>> system_config_edits(
    const std::string& stream_name, int dds_domain) {
  return {{"stale_sensor_cycles: 10", "stale_sensor_cycles: 500"},
          {"stale_drive_cycles: 10", "stale_drive_cycles: 500"},
          {"max_consecutive_overruns: 10", "max_consecutive_overruns: 1000"},
          // The scripted force profile has no friction: damp the rendered object, so the push
          // moves the axis back and forth around the start for the whole test.
          {"damping_ns_per_m: 0.0", "damping_ns_per_m: 70.0"},
          {"name: /teleassist-events", "name: " + stream_name},
          {"domain_id: 0", "domain_id: " + std::to_string(dds_domain)}};
}

}  // namespace teleassist::test
