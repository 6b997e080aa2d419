// DDS on loopback only (the shipped profile): type and topic names, round trips between two
// participants of one process and between two processes, QoS durability, malformed labels
// through the LabelGate.
#include "teleassist/ipc/dds.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <pthread.h>

#include <array>
#include <atomic>
#include <chrono>
#include <limits>
#include <stdexcept>
#include <string>
#include <thread>
#include <tuple>

#include "ipc_test_support.hpp"
#include "teleassist/ipc/label_gate.hpp"
#include "teleassist/ipc/mailbox.hpp"

namespace teleassist::ipc::dds {
namespace {

using namespace std::chrono_literals;
using ::testing::HasSubstr;

// A domain id per test process, so parallel test runs on this host do not meet.
std::uint32_t test_domain() {
  return 1 + static_cast<std::uint32_t>(getpid()) % 200;
}

TaskLabel label(std::uint64_t sequence) {
  TaskLabel l;
  l.classifier_instance = 42;
  l.sequence = sequence;
  l.source_event_sequence = 1000 + sequence;
  l.source_event_timestamp_ns = monotonic_now_ns();
  l.publish_timestamp_ns = l.source_event_timestamp_ns + 5;
  l.ranking = {3, 1, 0, 2};
  l.scores = {-1.5, -0.25, -4.0, -0.125};
  return l;
}

template <class Pred>
bool eventually(Pred pred, std::chrono::milliseconds timeout = 20s) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!pred()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(1ms);
  }
  return true;
}

TEST(IpcDds, TypeAndTopicNamesFollowTheRos2Convention) {
  EXPECT_EQ(type_name<TaskLabel>(), "teleassist_msgs::msg::dds_::TaskLabel_");
  EXPECT_EQ(type_name<ThresholdUpdate>(), "teleassist_msgs::msg::dds_::ThresholdUpdate_");
  EXPECT_EQ(type_name<RtStatus>(), "teleassist_msgs::msg::dds_::RtStatus_");
  EXPECT_EQ(type_name<OperatorInput>(), "teleassist_msgs::msg::dds_::OperatorInput_");
  EXPECT_EQ(topic_name<TaskLabel>(), "rt/teleassist/task_label");
  EXPECT_EQ(topic_name<ThresholdUpdate>(), "rt/teleassist/thresholds");
  EXPECT_EQ(topic_name<RtStatus>(), "rt/teleassist/status");
  EXPECT_EQ(topic_name<OperatorInput>(), "rt/teleassist/operator_input");
  EXPECT_EQ(type_name<RemoteFeatureEvent>(), "teleassist_msgs::msg::dds_::FeatureEvent_");
  EXPECT_EQ(type_name<RemoteSignalSample>(), "teleassist_msgs::msg::dds_::SignalSample_");
  EXPECT_EQ(topic_name<RemoteFeatureEvent>(), "rt/teleassist/feature_events");
  EXPECT_EQ(topic_name<RemoteSignalSample>(), "rt/teleassist/signal_samples");
}

// The QoS each topic's reader is created with (docs/ipc.md table), XCDR1 everywhere.
template <class Msg>
void expect_qos(const Participant& p, dds_reliability_kind_t reliability,
                dds_durability_kind_t durability, int32_t history_depth = 1) {
  SCOPED_TRACE(std::string(topic_name<Msg>()));
  Reader<Msg> reader(p);
  dds_qos_t* qos = dds_create_qos();
  ASSERT_EQ(dds_get_qos(reader.handle(), qos), DDS_RETCODE_OK);
  dds_reliability_kind_t r{};
  dds_duration_t blocking = 0;
  ASSERT_TRUE(dds_qget_reliability(qos, &r, &blocking));
  EXPECT_EQ(r, reliability);
  dds_durability_kind_t d{};
  ASSERT_TRUE(dds_qget_durability(qos, &d));
  EXPECT_EQ(d, durability);
  dds_history_kind_t h{};
  int32_t depth = 0;
  ASSERT_TRUE(dds_qget_history(qos, &h, &depth));
  EXPECT_EQ(h, DDS_HISTORY_KEEP_LAST);
  EXPECT_EQ(depth, history_depth);
  uint32_t n = 0;
  dds_data_representation_id_t* ids = nullptr;
  ASSERT_TRUE(dds_qget_data_representation(qos, &n, &ids));
  ASSERT_EQ(n, 1U);
  EXPECT_EQ(ids[0], DDS_DATA_REPRESENTATION_XCDR1);
  dds_free(ids);
  dds_delete_qos(qos);
}

TEST(IpcDds, EachTopicHasItsDocumentedQos) {
  Domain domain(test_domain(), default_profile());
  Participant p(domain);
  expect_qos<TaskLabel>(p, DDS_RELIABILITY_RELIABLE, DDS_DURABILITY_VOLATILE);
  expect_qos<ThresholdUpdate>(p, DDS_RELIABILITY_RELIABLE, DDS_DURABILITY_TRANSIENT_LOCAL);
  expect_qos<RtStatus>(p, DDS_RELIABILITY_BEST_EFFORT, DDS_DURABILITY_VOLATILE);
  expect_qos<OperatorInput>(p, DDS_RELIABILITY_RELIABLE, DDS_DURABILITY_TRANSIENT_LOCAL);
  // The event stream for a remote classifier (docs/ipc.md "Remote classifier").
  expect_qos<RemoteFeatureEvent>(p, DDS_RELIABILITY_RELIABLE, DDS_DURABILITY_VOLATILE, 4096);
  expect_qos<RemoteSignalSample>(p, DDS_RELIABILITY_BEST_EFFORT, DDS_DURABILITY_VOLATILE, 1024);
}

TEST(IpcDds, MissingOrBrokenProfileIsAClearError) {
  EXPECT_THAT([] { Domain d(test_domain(), "/nonexistent/profile.xml"); },
              ::testing::ThrowsMessage<DdsError>(
                  HasSubstr("/nonexistent/profile.xml: expected a readable XML file")));
  test::ShmName unique;  // only for a unique file name
  const std::string path = "/tmp" + unique.str() + ".xml";
  FILE* f = std::fopen(path.c_str(), "w");
  std::fputs("<CycloneDDS><Domain><General><NoSuchElement/></General></Domain></CycloneDDS>", f);
  std::fclose(f);
  EXPECT_THAT([&] { Domain d(test_domain(), path); },
              ::testing::ThrowsMessage<DdsError>(HasSubstr("from profile " + path)));
  std::remove(path.c_str());
}

TEST(IpcDds, LabelRoundTripBetweenTwoParticipantsIntoAMailbox) {
  Domain domain(test_domain(), default_profile());
  Participant classifier(domain);
  Participant rt(domain);
  TripleBuffer<TaskLabel> mailbox;
  Subscription<TaskLabel> subscription(rt, [&](const TaskLabel& l) { mailbox.write(l); });
  Writer<TaskLabel> writer(classifier);
  ASSERT_TRUE(writer.wait_for_readers(1, 20s));
  const TaskLabel sent = label(1);
  writer.write(sent);
  TaskLabel got;
  ASSERT_TRUE(eventually([&] { return mailbox.read(got) == MailboxRead::fresh; }));
  EXPECT_EQ(got.classifier_instance, sent.classifier_instance);
  EXPECT_EQ(got.sequence, sent.sequence);
  EXPECT_EQ(got.source_event_sequence, sent.source_event_sequence);
  EXPECT_EQ(got.source_event_timestamp_ns, sent.source_event_timestamp_ns);
  EXPECT_EQ(got.publish_timestamp_ns, sent.publish_timestamp_ns);
  EXPECT_EQ(got.ranking, sent.ranking);
  EXPECT_EQ(got.scores, sent.scores);
  EXPECT_EQ(subscription.received(), 1U);
}

// Only the configured console's OperatorInput reaches the controller's mailbox: a second
// publisher that put itself into the console's partition (another identity, or none) is
// rejected and counted, whatever it sends (docs/safety.md "Operator input lease").
// A console host, a simulator host and the controller, whose OperatorInput subscription is
// configured as a robot's (safety.console_writer: teleassist-console): what reached its sink
// (`delivered`, `foreign_delivered`: not console instance 7) and what it rejected.
struct ConsoleConfiguredController {
  ConsoleConfiguredController()
      : subscription(
            rt,
            [this](const OperatorInput& o) {
              delivered.fetch_add(1);
              if (o.console_instance != 7) foreign_delivered.fetch_add(1);
            },
            WriterFilter{std::string(kConsoleWriterIdentity), [this] { rejected.fetch_add(1); }}) {}
  Domain domain{test_domain(), default_profile()};
  Participant console_host{domain};
  Participant hil_host{domain};
  Participant rt{domain};
  std::atomic<std::uint64_t> delivered{0};
  std::atomic<std::uint64_t> rejected{0};
  std::atomic<std::uint64_t> foreign_delivered{0};
  Subscription<OperatorInput> subscription;
};

TEST(IpcDds, AWriterFilterPassesOnlyTheAcceptedWriter) {
  ConsoleConfiguredController c;
  // References, not a structured binding: the lambdas below capture them.
  Participant& console_host = c.console_host;
  Participant& hil_host = c.hil_host;
  std::atomic<std::uint64_t>& delivered = c.delivered;
  std::atomic<std::uint64_t>& rejected = c.rejected;
  std::atomic<std::uint64_t>& foreign_delivered = c.foreign_delivered;
  Subscription<OperatorInput>& subscription = c.subscription;
  Writer<OperatorInput> console(console_host, kConsoleWriterIdentity);
  Writer<OperatorInput> hil(hil_host, kHilWriterIdentity, kConsoleWriterIdentity);
  Writer<OperatorInput> anonymous(hil_host, "", kConsoleWriterIdentity);
  ASSERT_TRUE(console.wait_for_readers(1, 20s));
  ASSERT_TRUE(hil.wait_for_readers(1, 20s));
  ASSERT_TRUE(anonymous.wait_for_readers(1, 20s));
  // Keep-last 1 on a keyless topic: one sample at a time, each taken before the next.
  OperatorInput held;
  held.deadman_pressed = 1;
  held.console_instance = 99;
  held.sequence = 1;
  hil.write(held);
  ASSERT_TRUE(eventually([&] { return rejected.load() >= 1; }));
  held.sequence = 2;
  anonymous.write(held);
  ASSERT_TRUE(eventually([&] { return rejected.load() >= 2; }));
  OperatorInput mine;
  mine.console_instance = 7;
  mine.sequence = 1;
  console.write(mine);
  ASSERT_TRUE(eventually([&] { return delivered.load() >= 1; }))
      << "received " << subscription.received() << ", rejected " << rejected.load();
  held.sequence = 3;
  hil.write(held);
  ASSERT_TRUE(eventually([&] { return rejected.load() >= 3; }));
  EXPECT_EQ(foreign_delivered.load(), 0U);
  EXPECT_EQ(delivered.load(), 1U);
  EXPECT_EQ(rejected.load(), 3U);
  EXPECT_EQ(subscription.rejected(), rejected.load());
}

// The simulator cannot reach a robot-configured controller even on the robot's domain: an
// OperatorInput writer publishes in the DDS partition named after its identity, and the
// controller's reader subscribes only to the partition of safety.console_writer, so
// teleassist-hil's writer (deadman held) never matches it and not one of its samples is
// delivered to the reader, let alone to the sink (docs/safety.md "Operator input lease").
TEST(IpcDds, TheSimulatorsOperatorInputNeverReachesAConsoleConfiguredReader) {
  ConsoleConfiguredController c;
  Participant& console_host = c.console_host;
  Participant& hil_host = c.hil_host;
  std::atomic<std::uint64_t>& delivered = c.delivered;
  std::atomic<std::uint64_t>& rejected = c.rejected;
  Subscription<OperatorInput>& subscription = c.subscription;
  Writer<OperatorInput> hil(hil_host, kHilWriterIdentity);
  Writer<OperatorInput> console(console_host, kConsoleWriterIdentity);
  ASSERT_TRUE(console.wait_for_readers(1, 20s));
  // Discovery of the hil participant has had the time the console's took, and more.
  EXPECT_FALSE(hil.wait_for_readers(1, 2s)) << "the robot's reader matched teleassist-hil";
  OperatorInput held;
  held.deadman_pressed = 1;
  held.console_instance = 99;
  for (std::uint64_t k = 1; k <= 5; ++k) {
    held.sequence = k;
    hil.write(held);
  }
  // Keyless, keep-last 1: the console's sample would replace an undelivered hil sample in the
  // reader's history, so give the hil's samples their chance to be taken first.
  (void)eventually([&] { return subscription.received() > 0; }, 1s);
  OperatorInput mine;
  mine.console_instance = 7;
  mine.sequence = 1;
  console.write(mine);
  ASSERT_TRUE(eventually([&] { return delivered.load() >= 1; }));
  std::this_thread::sleep_for(200ms);  // anything of the hil's still in flight would arrive now
  EXPECT_EQ(subscription.matched_writers(), 1U);
  EXPECT_EQ(subscription.received(), 1U) << "samples reached the reader";
  EXPECT_EQ(rejected.load(), 0U) << "the hil's samples reached the reader (and were filtered)";
  EXPECT_EQ(delivered.load(), 1U);
}

// A subscription's callback that throws (in teleassist-rt: anything a sink might throw) is
// caught and counted on the subscription's own thread, which keeps delivering; an escaping
// exception would have ended the process (std::terminate) without a safe stop.
TEST(IpcDds, AThrowingSubscriptionCallbackIsCountedAndTheThreadCarriesOn) {
  Domain domain(test_domain(), default_profile());
  Participant classifier(domain);
  Participant rt(domain);
  std::atomic<std::uint64_t> delivered{0};
  Subscription<TaskLabel> subscription(rt, [&](const TaskLabel& l) {
    if (l.sequence == 1) throw std::runtime_error("sink failed (injected)");
    delivered.store(l.sequence);
  });
  Writer<TaskLabel> writer(classifier);
  ASSERT_TRUE(writer.wait_for_readers(1, 20s));
  writer.write(label(1));
  ASSERT_TRUE(eventually([&] { return subscription.faults().count() == 1; }));
  writer.write(label(2));
  ASSERT_TRUE(eventually([&] { return delivered.load() == 2; }));
  EXPECT_EQ(subscription.received(), 2U);
  EXPECT_NE(subscription.faults().first_message().find("injected"), std::string::npos);
}

// A forked classifier: publishes labels 1..count 2 ms apart once a reader matched, then stays
// until the reader has seen the last one (it disappears then), at most 30 s. The child forks
// before it touches DDS (Cyclone's threads do not survive fork()).
pid_t fork_label_writer(std::uint32_t domain_id, std::uint64_t count) {
  return test::fork_child([&] {
    Domain domain(domain_id, default_profile());
    Participant participant(domain);
    Writer<TaskLabel> writer(participant);
    if (!writer.wait_for_readers(1, 30s)) return 2;
    for (std::uint64_t i = 1; i <= count; ++i) {
      writer.write(label(i));
      std::this_thread::sleep_for(2ms);
    }
    const auto deadline = std::chrono::steady_clock::now() + 30s;
    while (writer.matched_readers() > 0 && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(5ms);
    }
    return 0;
  });
}

// Delivery::receive_thread (what teleassist-rt uses for labels, docs/timing.md): the sink runs
// on Cyclone's own receive thread (named "recv…"/"dq.…" by Cyclone), not on a thread of the
// Subscription; labels arrive in order, and a throwing sink is counted as on its own thread.
// Two processes (within one, Cyclone delivers on the writer's thread).
TEST(IpcDds, AReceiveThreadSubscriptionRunsTheSinkOnCyclonesThread) {
  constexpr std::uint64_t kLabels = 30;
  const std::uint32_t domain_id = test_domain();
  const pid_t child = fork_label_writer(domain_id, kLabels);
  {
    Domain domain(domain_id, default_profile());
    Participant participant(domain);
    std::atomic<std::uint64_t> last{0};
    std::atomic<bool> in_order{true};
    std::array<char, 16> thread_name{};
    Subscription<TaskLabel> subscription(
        participant,
        [&](const TaskLabel& l) {
          ::pthread_getname_np(::pthread_self(), thread_name.data(), thread_name.size());
          if (l.sequence <= last.load()) in_order.store(false);
          last.store(l.sequence);
          if (l.sequence % 10 == 3) throw std::runtime_error("sink failed (injected)");
        },
        Delivery::receive_thread);
    ASSERT_TRUE(eventually([&] { return last.load() == kLabels; }, 60s));
    EXPECT_TRUE(in_order.load());
    EXPECT_GE(subscription.faults().count(), 1U);
    const std::string name(thread_name.data());
    EXPECT_TRUE(name.rfind("recv", 0) == 0 || name.rfind("dq.", 0) == 0) << name;
  }
  EXPECT_EQ(test::wait_child(child), 0);
}

TEST(IpcDds, ThresholdsStatusAndOperatorInputRoundTrip) {
  Domain domain(test_domain(), default_profile());
  Participant a(domain);
  Participant b(domain);
  // Thresholds and operator input are transient-local: written before the reader exists, the
  // reader still gets the current value.
  Writer<ThresholdUpdate> thresholds_out(a);
  ThresholdUpdate t;
  t.sequence = 3;
  t.signal_count = 4;
  t.thresholds_per_signal = 3;
  t.thresholds[2] = {0.5, 1.5, 2.5};
  t.thresholds[3][14] = 9.0;
  t.has_hysteresis = 1;
  t.hysteresis = {0.1, 0.2, 0.003, 0.004};
  t.agreement_present = kAgreementTransportation | kAgreementCarrying;
  t.agreement_transportation_force_n = 23.25;
  t.agreement_positioning_force_n = 1.5;
  t.agreement_carrying_acceleration_m_per_s2 = {3.5, 4.0, 4.5};
  thresholds_out.write(t);
  Writer<OperatorInput> input_out(a);
  OperatorInput in;
  in.sequence = 8;
  in.deadman_pressed = 1;
  in.estop_pressed = 1;
  in.gripper_closed = 1;
  in.ground_truth_task = static_cast<std::uint8_t>(TaskId::carrying);
  in.recovery_requests = 12;
  input_out.write(in);

  Reader<ThresholdUpdate> thresholds_in(b);
  Reader<OperatorInput> input_in(b);
  ThresholdUpdate t_got;
  ASSERT_TRUE(eventually([&] { return thresholds_in.take({&t_got, 1}) == 1; }));
  EXPECT_EQ(t_got.sequence, 3U);
  EXPECT_EQ(t_got.signal_count, 4);
  EXPECT_EQ(t_got.thresholds_per_signal, 3);
  EXPECT_EQ(t_got.thresholds, t.thresholds);
  EXPECT_EQ(t_got.has_hysteresis, 1);
  EXPECT_EQ(t_got.hysteresis, t.hysteresis);
  EXPECT_EQ(t_got.agreement_present, kAgreementTransportation | kAgreementCarrying);
  EXPECT_EQ(t_got.agreement_transportation_force_n, 23.25);
  EXPECT_EQ(t_got.agreement_positioning_force_n, 1.5);
  EXPECT_EQ(t_got.agreement_carrying_acceleration_m_per_s2,
            t.agreement_carrying_acceleration_m_per_s2);
  OperatorInput in_got;
  ASSERT_TRUE(eventually([&] { return input_in.take({&in_got, 1}) == 1; }));
  EXPECT_EQ(in_got.sequence, 8U);
  EXPECT_EQ(in_got.deadman_pressed, 1);
  EXPECT_EQ(in_got.estop_pressed, 1);
  EXPECT_EQ(in_got.gripper_closed, 1);
  EXPECT_EQ(in_got.ground_truth_task, 3);
  EXPECT_EQ(in_got.recovery_requests, 12U);

  Reader<RtStatus> status_in(b);
  Writer<RtStatus> status_out(a);
  ASSERT_TRUE(status_out.wait_for_readers(1, 20s));
  RtStatus s;
  s.sequence = 1;
  s.cycles = 123456;
  s.overruns = 2;
  s.max_cycle_time_ns = 812345;
  s.labels_rejected = 4;
  s.active_task = 2;
  s.safe_stop_latched = 1;
  s.first_stop_cause = 1U << 11;
  s.stop_causes_at_latch = (1U << 11) | (1U << 12);
  s.stop_causes_seen = (1U << 11) | (1U << 12) | 1U;
  s.stop_cycle = 4242;
  s.stop_cause_index = 3;
  s.safety_state = 2;
  s.recovery_result = 3;
  s.recovery_blocking_causes = 1U << 12;
  s.recovery_cycle = 5000;
  s.drives_enabled = 13;
  s.drives_configured = 14;
  s.agreement_dc = 1.0;
  s.agreement_mode = 1;
  s.max_wakeup_latency_ns = 23456;
  s.operator_input_lease_valid = 1;
  s.operator_input_rejected = 77;
  s.console_instance = 0xC0FFEE;
  s.bus_count = 14;
  s.bus_state[13] = 2;  // error-passive
  s.bus_tx_errors[13] = 131;
  s.bus_rx_errors[13] = 9;
  s.bus_rx_errors[0] = 96;
  RtStatus s_got;
  // Best effort: repeat until one arrives.
  ASSERT_TRUE(eventually([&] {
    status_out.write(s);
    return status_in.wait_for_data(10ms) && status_in.take({&s_got, 1}) == 1;
  }));
  EXPECT_EQ(s_got.cycles, 123456U);
  EXPECT_EQ(s_got.overruns, 2U);
  EXPECT_EQ(s_got.max_cycle_time_ns, 812345);
  EXPECT_EQ(s_got.labels_rejected, 4U);
  EXPECT_EQ(s_got.active_task, 2);
  EXPECT_EQ(s_got.safe_stop_latched, 1);
  EXPECT_EQ(s_got.first_stop_cause, s.first_stop_cause);
  EXPECT_EQ(s_got.stop_causes_at_latch, s.stop_causes_at_latch);
  EXPECT_EQ(s_got.stop_causes_seen, s.stop_causes_seen);
  EXPECT_EQ(s_got.stop_cycle, 4242U);
  EXPECT_EQ(s_got.stop_cause_index, 3U);
  EXPECT_EQ(s_got.safety_state, 2);
  EXPECT_EQ(s_got.recovery_result, 3);
  EXPECT_EQ(s_got.recovery_blocking_causes, s.recovery_blocking_causes);
  EXPECT_EQ(s_got.recovery_cycle, 5000U);
  EXPECT_EQ(s_got.drives_enabled, 13);
  EXPECT_EQ(s_got.drives_configured, 14);
  EXPECT_EQ(s_got.agreement_dc, 1.0);
  EXPECT_EQ(s_got.agreement_mode, 1);
  EXPECT_EQ(s_got.max_wakeup_latency_ns, 23456);
  EXPECT_EQ(s_got.operator_input_lease_valid, 1);
  EXPECT_EQ(s_got.operator_input_rejected, 77U);
  EXPECT_EQ(s_got.console_instance, 0xC0FFEEU);
  EXPECT_EQ(s_got.bus_count, 14);
  EXPECT_EQ(s_got.bus_state, s.bus_state);
  EXPECT_EQ(s_got.bus_tx_errors, s.bus_tx_errors);
  EXPECT_EQ(s_got.bus_rx_errors, s.bus_rx_errors);
}

TEST(IpcDds, FeatureEventsAndSignalSamplesRoundTripWithTheirEpoch) {
  Domain domain(test_domain(), default_profile());
  Participant rt(domain);
  Participant classifier(domain);
  Reader<RemoteFeatureEvent> events_in(classifier);
  Reader<RemoteSignalSample> samples_in(classifier);
  Writer<RemoteFeatureEvent> events_out(rt);
  Writer<RemoteSignalSample> samples_out(rt);
  ASSERT_TRUE(events_out.wait_for_readers(1, 20s));
  ASSERT_TRUE(samples_out.wait_for_readers(1, 20s));

  RemoteFeatureEvent e;
  e.epoch = 0xFEDCBA9876543210ULL;
  e.event.sequence = 77;
  e.event.timestamp_ns = -5;  // any RT-clock value crosses unchanged
  e.event.symbol = 0xABCD;
  e.event.active_assistance = static_cast<std::uint8_t>(AssistanceId::positioning);
  e.event.signal_count = 3;
  e.event.signal_values = {1.5, -2.25, 1e-9, 4.0};
  events_out.write(e);
  RemoteFeatureEvent e_got;
  ASSERT_TRUE(eventually([&] { return events_in.take({&e_got, 1}) == 1; }));
  EXPECT_EQ(e_got.epoch, e.epoch);
  EXPECT_EQ(e_got.event.sequence, 77U);
  EXPECT_EQ(e_got.event.timestamp_ns, -5);
  EXPECT_EQ(e_got.event.symbol, 0xABCDU);
  EXPECT_EQ(e_got.event.active_assistance, 2);
  EXPECT_EQ(e_got.event.signal_count, 3);
  EXPECT_EQ(e_got.event.signal_values, e.event.signal_values);

  RemoteSignalSample s;
  s.epoch = 9;
  s.sample.sequence = 123456789;
  s.sample.timestamp_ns = 42'000'000'001;
  s.sample.signal_values = {0.125, 3.0, -7.5, 2e6};
  s.sample.signal_count = 4;
  s.sample.active_assistance = static_cast<std::uint8_t>(AssistanceId::carrying);
  s.sample.current_label = kNoLabel;
  RemoteSignalSample s_got;
  // Best effort: repeat until one arrives.
  ASSERT_TRUE(eventually([&] {
    samples_out.write(s);
    return samples_in.wait_for_data(10ms) && samples_in.take({&s_got, 1}) == 1;
  }));
  EXPECT_EQ(s_got.epoch, 9U);
  EXPECT_EQ(s_got.sample.sequence, 123456789U);
  EXPECT_EQ(s_got.sample.timestamp_ns, 42'000'000'001);
  EXPECT_EQ(s_got.sample.signal_values, s.sample.signal_values);
  EXPECT_EQ(s_got.sample.signal_count, 4);
  EXPECT_EQ(s_got.sample.active_assistance, 3);
  EXPECT_EQ(s_got.sample.current_label, kNoLabel);
}

// Malformed and out-of-range labels cross DDS unchanged and are stopped by the gate.
TEST(IpcDds, MalformedLabelsAreStoppedByTheLabelGate) {
  Domain domain(test_domain(), default_profile());
  Participant classifier(domain);
  Participant rt(domain);
  Writer<TaskLabel> writer(classifier);
  Reader<TaskLabel> reader(rt);
  ASSERT_TRUE(writer.wait_for_readers(1, 20s));
  LabelGate gate({.timeout_ns = 500'000'000, .future_tolerance_ns = 1'000'000});

  std::vector<std::pair<TaskLabel, LabelVerdict>> cases;
  cases.emplace_back(label(1), LabelVerdict::accepted);
  auto bad_id = label(2);
  bad_id.ranking = {0, 1, 2, 200};
  cases.emplace_back(bad_id, LabelVerdict::bad_task_id);
  auto repeated = label(3);
  repeated.ranking = {1, 1, 1, 1};
  cases.emplace_back(repeated, LabelVerdict::not_a_permutation);
  auto nan = label(4);
  nan.scores[1] = std::numeric_limits<double>::quiet_NaN();
  cases.emplace_back(nan, LabelVerdict::non_finite_score);
  auto stale = label(5);
  stale.source_event_timestamp_ns -= 2'000'000'000;
  cases.emplace_back(stale, LabelVerdict::stale);
  cases.emplace_back(label(1), LabelVerdict::not_newer);
  auto zero = label(6);
  zero.classifier_instance = 0;
  cases.emplace_back(zero, LabelVerdict::bad_instance);
  cases.emplace_back(label(7), LabelVerdict::accepted);

  for (const auto& [sent, expected] : cases) {
    SCOPED_TRACE(std::string(to_string(expected)));
    writer.write(sent);  // lock-step: keep-last 1 must not overwrite an untaken sample
    TaskLabel got;
    ASSERT_TRUE(eventually([&] { return reader.take({&got, 1}) == 1; }));
    // The RT side sent the event each label answers (Controller::publish records it).
    gate.note_event_sent(sent.source_event_sequence, sent.source_event_timestamp_ns);
    EXPECT_EQ(gate.offer(got, monotonic_now_ns()), expected);
  }
  EXPECT_EQ(gate.accepted(), 2U);
  EXPECT_EQ(gate.rejected_total(), 6U);
  ASSERT_NE(gate.valid_label(monotonic_now_ns()), nullptr);
  EXPECT_EQ(gate.valid_label(monotonic_now_ns())->sequence, 7U);
}

// Two processes: a forked classifier publishes labels, this process receives them. The child
// forks before it touches DDS (Cyclone's threads do not survive fork()).
TEST(IpcDds, LabelsBetweenTwoProcesses) {
  constexpr std::uint64_t kLabels = 20;
  const std::uint32_t domain_id = test_domain();
  const pid_t child = fork_label_writer(domain_id, kLabels);
  {
    Domain domain(domain_id, default_profile());
    Participant participant(domain);
    TripleBuffer<TaskLabel> mailbox;
    Subscription<TaskLabel> subscription(participant,
                                         [&](const TaskLabel& l) { mailbox.write(l); });
    LabelGate gate({.timeout_ns = 5'000'000'000, .future_tolerance_ns = 1'000'000});
    TaskLabel got;
    std::uint64_t last = 0;
    ASSERT_TRUE(eventually(
        [&] {
          if (mailbox.read(got) == MailboxRead::fresh) {
            gate.note_event_sent(got.source_event_sequence, got.source_event_timestamp_ns);
            EXPECT_EQ(gate.offer(got, monotonic_now_ns()), LabelVerdict::accepted);
            last = got.sequence;
          }
          return last == kLabels;
        },
        60s));
    EXPECT_EQ(gate.rejected_total(), 0U);
    EXPECT_GE(subscription.received(), 1U);
  }
  EXPECT_EQ(test::wait_child(child), 0);
}

}  // namespace
}  // namespace teleassist::ipc::dds
