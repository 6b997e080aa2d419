// Cyclone DDS wrappers [DESIGN §6]; QoS choices in dds.hpp and docs/ipc.md.

#include "teleassist/ipc/dds.hpp"

#include <algorithm>
#include <array>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "FeatureEvent.h"
#include "OperatorInput.h"
#include "RtStatus.h"
#include "SignalSample.h"
#include "TaskLabel.h"
#include "ThresholdUpdate.h"

namespace teleassist::ipc::dds {

namespace {

std::string dds_text(dds_return_t rc) {
  return std::string(dds_strretcode(rc));
}

dds_entity_t check(dds_entity_t entity, std::string_view what) {
  if (entity < 0) {
    throw DdsError("DDS: " + std::string(what) + " failed: " + dds_text(entity));
  }
  return entity;
}

// Per message type: the generated C type, its descriptor, the conversions and the QoS.
template <class Msg>
struct Binding;

enum class Reliability { reliable, best_effort };
enum class Durability { volatile_, transient_local };

struct QosChoice {
  Reliability reliability;
  Durability durability;
  std::int32_t history_depth = 1;  // keep-last depth, on writer and reader
};

template <>
struct Binding<TaskLabel> {
  using Sample = teleassist_msgs_msg_dds__TaskLabel_;
  static constexpr const dds_topic_descriptor_t* descriptor =
      &teleassist_msgs_msg_dds__TaskLabel__desc;
  static constexpr std::string_view topic = kTaskLabelTopic;
  // Only the newest label matters (the RT side keeps the latest); reliable so the last label of
  // a burst is repaired if a packet is lost, keep-last 1 so a writer never blocks on history.
  static constexpr QosChoice qos{Reliability::reliable, Durability::volatile_};
  static void to_dds(const TaskLabel& m, Sample& s) {
    s.classifier_instance = m.classifier_instance;
    s.sequence_number = m.sequence;
    s.source_epoch = m.source_epoch;
    s.source_event_sequence_number = m.source_event_sequence;
    s.source_event_timestamp_ns = m.source_event_timestamp_ns;
    s.publish_timestamp_ns = m.publish_timestamp_ns;
    std::copy(m.ranking.begin(), m.ranking.end(), s.ranking);
    s.source_kind = m.source_kind;
    std::copy(m.scores.begin(), m.scores.end(), s.scores);
  }
  static void from_dds(const Sample& s, TaskLabel& m) {
    m = TaskLabel{};
    m.classifier_instance = s.classifier_instance;
    m.sequence = s.sequence_number;
    m.source_epoch = s.source_epoch;
    m.source_event_sequence = s.source_event_sequence_number;
    m.source_event_timestamp_ns = s.source_event_timestamp_ns;
    m.publish_timestamp_ns = s.publish_timestamp_ns;
    std::copy(std::begin(s.ranking), std::end(s.ranking), m.ranking.begin());
    m.source_kind = s.source_kind;
    std::copy(std::begin(s.scores), std::end(s.scores), m.scores.begin());
  }
};

template <>
struct Binding<ThresholdUpdate> {
  using Sample = teleassist_msgs_msg_dds__ThresholdUpdate_;
  static constexpr const dds_topic_descriptor_t* descriptor =
      &teleassist_msgs_msg_dds__ThresholdUpdate__desc;
  static constexpr std::string_view topic = kThresholdsTopic;
  // Thresholds are state: a (re)started RT process must get the current ones at once.
  static constexpr QosChoice qos{Reliability::reliable, Durability::transient_local};
  static void to_dds(const ThresholdUpdate& m, Sample& s) {
    s.sequence_number = m.sequence;
    s.publish_timestamp_ns = m.publish_timestamp_ns;
    s.signal_count = m.signal_count;
    s.thresholds_per_signal = m.thresholds_per_signal;
    for (std::size_t d = 0; d < kMaxSignals; ++d) {
      std::copy(m.thresholds[d].begin(), m.thresholds[d].end(), s.thresholds[d]);
    }
    s.has_hysteresis = m.has_hysteresis;
    std::copy(m.hysteresis.begin(), m.hysteresis.end(), s.hysteresis);
    s.agreement_present = m.agreement_present;
    s.agreement_transportation_force_n = m.agreement_transportation_force_n;
    s.agreement_positioning_force_n = m.agreement_positioning_force_n;
    std::copy(m.agreement_carrying_acceleration_m_per_s2.begin(),
              m.agreement_carrying_acceleration_m_per_s2.end(),
              s.agreement_carrying_acceleration_m_per_s2);
  }
  static void from_dds(const Sample& s, ThresholdUpdate& m) {
    m = ThresholdUpdate{};
    m.sequence = s.sequence_number;
    m.publish_timestamp_ns = s.publish_timestamp_ns;
    m.signal_count = s.signal_count;
    m.thresholds_per_signal = s.thresholds_per_signal;
    for (std::size_t d = 0; d < kMaxSignals; ++d) {
      std::copy(std::begin(s.thresholds[d]), std::end(s.thresholds[d]), m.thresholds[d].begin());
    }
    m.has_hysteresis = s.has_hysteresis;
    std::copy(std::begin(s.hysteresis), std::end(s.hysteresis), m.hysteresis.begin());
    m.agreement_present = s.agreement_present;
    m.agreement_transportation_force_n = s.agreement_transportation_force_n;
    m.agreement_positioning_force_n = s.agreement_positioning_force_n;
    std::copy(std::begin(s.agreement_carrying_acceleration_m_per_s2),
              std::end(s.agreement_carrying_acceleration_m_per_s2),
              m.agreement_carrying_acceleration_m_per_s2.begin());
  }
};

template <>
struct Binding<RtStatus> {
  using Sample = teleassist_msgs_msg_dds__RtStatus_;
  static constexpr const dds_topic_descriptor_t* descriptor =
      &teleassist_msgs_msg_dds__RtStatus__desc;
  static constexpr std::string_view topic = kStatusTopic;
  // Periodic snapshot: a lost one is replaced by the next, retransmitting it is useless.
  static constexpr QosChoice qos{Reliability::best_effort, Durability::volatile_};
  static void to_dds(const RtStatus& m, Sample& s) {
    s.sequence_number = m.sequence;
    s.timestamp_ns = m.timestamp_ns;
    s.cycles = m.cycles;
    s.overruns = m.overruns;
    s.max_cycle_time_ns = m.max_cycle_time_ns;
    s.events_dropped = m.events_dropped;
    s.samples_dropped = m.samples_dropped;
    s.labels_accepted = m.labels_accepted;
    s.labels_rejected = m.labels_rejected;
    s.safe_stop_latched = m.safe_stop_latched;
    s.label_valid = m.label_valid;
    s.active_task = m.active_task;
    s.active_assistance = m.active_assistance;
    s.first_stop_cause = m.first_stop_cause;
    s.stop_causes_at_latch = m.stop_causes_at_latch;
    s.stop_causes_seen = m.stop_causes_seen;
    s.stop_cycle = m.stop_cycle;
    s.stop_cause_index = m.stop_cause_index;
    s.safety_state = m.safety_state;
    s.recovery_result = m.recovery_result;
    s.recovery_blocking_causes = m.recovery_blocking_causes;
    s.recovery_cycle = m.recovery_cycle;
    s.drives_enabled = m.drives_enabled;
    s.drives_configured = m.drives_configured;
    s.agreement_dc = m.agreement_dc;
    s.agreement_mode = m.agreement_mode;
    s.max_wakeup_latency_ns = m.max_wakeup_latency_ns;
    s.operator_input_lease_valid = m.operator_input_lease_valid;
    s.operator_input_rejected = m.operator_input_rejected;
    s.console_instance = m.console_instance;
    static_assert(sizeof(s.bus_state) == kStatusBuses);
    s.bus_count = m.bus_count;
    std::copy(m.bus_state.begin(), m.bus_state.end(), s.bus_state);
    std::copy(m.bus_tx_errors.begin(), m.bus_tx_errors.end(), s.bus_tx_errors);
    std::copy(m.bus_rx_errors.begin(), m.bus_rx_errors.end(), s.bus_rx_errors);
  }
  static void from_dds(const Sample& s, RtStatus& m) {
    m = RtStatus{};
    m.sequence = s.sequence_number;
    m.timestamp_ns = s.timestamp_ns;
    m.cycles = s.cycles;
    m.overruns = s.overruns;
    m.max_cycle_time_ns = s.max_cycle_time_ns;
    m.events_dropped = s.events_dropped;
    m.samples_dropped = s.samples_dropped;
    m.labels_accepted = s.labels_accepted;
    m.labels_rejected = s.labels_rejected;
    m.safe_stop_latched = s.safe_stop_latched;
    m.label_valid = s.label_valid;
    m.active_task = s.active_task;
    m.active_assistance = s.active_assistance;
    m.first_stop_cause = s.first_stop_cause;
    m.stop_causes_at_latch = s.stop_causes_at_latch;
    m.stop_causes_seen = s.stop_causes_seen;
    m.stop_cycle = s.stop_cycle;
    m.stop_cause_index = s.stop_cause_index;
    m.safety_state = s.safety_state;
    m.recovery_result = s.recovery_result;
    m.recovery_blocking_causes = s.recovery_blocking_causes;
    m.recovery_cycle = s.recovery_cycle;
    m.drives_enabled = s.drives_enabled;
    m.drives_configured = s.drives_configured;
    m.agreement_dc = s.agreement_dc;
    m.agreement_mode = s.agreement_mode;
    m.max_wakeup_latency_ns = s.max_wakeup_latency_ns;
    m.operator_input_lease_valid = s.operator_input_lease_valid;
    m.operator_input_rejected = s.operator_input_rejected;
    m.console_instance = s.console_instance;
    m.bus_count = std::min<std::uint8_t>(s.bus_count, kStatusBuses);
    std::copy(std::begin(s.bus_state), std::end(s.bus_state), m.bus_state.begin());
    std::copy(std::begin(s.bus_tx_errors), std::end(s.bus_tx_errors), m.bus_tx_errors.begin());
    std::copy(std::begin(s.bus_rx_errors), std::end(s.bus_rx_errors), m.bus_rx_errors.begin());
  }
};

template <>
struct Binding<OperatorInput> {
  using Sample = teleassist_msgs_msg_dds__OperatorInput_;
  static constexpr const dds_topic_descriptor_t* descriptor =
      &teleassist_msgs_msg_dds__OperatorInput__desc;
  static constexpr std::string_view topic = kOperatorInputTopic;
  // The operator's switches are state (E-stop held, deadman released): a restarted RT process
  // must see the current state; the recovery counter's first value is its baseline, not a request.
  static constexpr QosChoice qos{Reliability::reliable, Durability::transient_local};
  static void to_dds(const OperatorInput& m, Sample& s) {
    s.sequence_number = m.sequence;
    s.deadman_pressed = m.deadman_pressed;
    s.gripper_closed = m.gripper_closed;
    s.estop_pressed = m.estop_pressed;
    s.ground_truth_task = m.ground_truth_task;
    s.recovery_requests = m.recovery_requests;
    s.console_instance = m.console_instance;
  }
  static void from_dds(const Sample& s, OperatorInput& m) {
    m = OperatorInput{};
    m.sequence = s.sequence_number;
    m.deadman_pressed = s.deadman_pressed;
    m.gripper_closed = s.gripper_closed;
    m.estop_pressed = s.estop_pressed;
    m.ground_truth_task = s.ground_truth_task;
    m.recovery_requests = s.recovery_requests;
    m.console_instance = s.console_instance;
  }
};

template <>
struct Binding<RemoteFeatureEvent> {
  using Sample = teleassist_msgs_msg_dds__FeatureEvent_;
  static constexpr const dds_topic_descriptor_t* descriptor =
      &teleassist_msgs_msg_dds__FeatureEvent__desc;
  static constexpr std::string_view topic = kFeatureEventsTopic;
  // Every event is a symbol of the classifier's history: reliable, and a deep keep-last rather
  // than keep-all, so a stalled or vanished reader makes the writer drop its oldest unacked
  // events (seen as a sequence gap, events_missed) instead of blocking the forwarder. Volatile:
  // a classifier that joins late starts at the current events, as a late shm reader does.
  static constexpr QosChoice qos{Reliability::reliable, Durability::volatile_,
                                 kFeatureEventHistoryDepth};
  static void to_dds(const RemoteFeatureEvent& m, Sample& s) {
    s.epoch = m.epoch;
    s.sequence_number = m.event.sequence;
    s.timestamp_ns = m.event.timestamp_ns;
    s.symbol = m.event.symbol;
    s.active_assistance = m.event.active_assistance;
    s.signal_count = m.event.signal_count;
    std::copy(m.event.signal_values.begin(), m.event.signal_values.end(), s.signal_values);
  }
  static void from_dds(const Sample& s, RemoteFeatureEvent& m) {
    m = RemoteFeatureEvent{};
    m.epoch = s.epoch;
    m.event.sequence = s.sequence_number;
    m.event.timestamp_ns = s.timestamp_ns;
    m.event.symbol = s.symbol;
    m.event.active_assistance = s.active_assistance;
    m.event.signal_count = s.signal_count;
    std::copy(std::begin(s.signal_values), std::end(s.signal_values),
              m.event.signal_values.begin());
  }
};

template <>
struct Binding<RemoteSignalSample> {
  using Sample = teleassist_msgs_msg_dds__SignalSample_;
  static constexpr const dds_topic_descriptor_t* descriptor =
      &teleassist_msgs_msg_dds__SignalSample__desc;
  static constexpr std::string_view topic = kSignalSamplesTopic;
  // 1 kHz samples only feed the threshold adaptation (THMS eq. 7–8: thousands of samples per
  // task, an update every few seconds): a lost one changes nothing measurable, retransmitting
  // 1 kHz traffic over the link would cost more. Best effort; the reader's history absorbs a
  // short stall of the classifier. Gaps are counted by the reader (samples_missed).
  static constexpr QosChoice qos{Reliability::best_effort, Durability::volatile_,
                                 kSignalSampleHistoryDepth};
  static void to_dds(const RemoteSignalSample& m, Sample& s) {
    s.epoch = m.epoch;
    s.sequence_number = m.sample.sequence;
    s.timestamp_ns = m.sample.timestamp_ns;
    std::copy(m.sample.signal_values.begin(), m.sample.signal_values.end(), s.signal_values);
    s.signal_count = m.sample.signal_count;
    s.active_assistance = m.sample.active_assistance;
    s.current_label = m.sample.current_label;
  }
  static void from_dds(const Sample& s, RemoteSignalSample& m) {
    m = RemoteSignalSample{};
    m.epoch = s.epoch;
    m.sample.sequence = s.sequence_number;
    m.sample.timestamp_ns = s.timestamp_ns;
    std::copy(std::begin(s.signal_values), std::end(s.signal_values),
              m.sample.signal_values.begin());
    m.sample.signal_count = s.signal_count;
    m.sample.active_assistance = s.active_assistance;
    m.sample.current_label = s.current_label;
  }
};

// RAII for dds_qos_t.
class Qos {
 public:
  explicit Qos(QosChoice choice) : qos_(dds_create_qos()) {
    dds_qset_reliability(qos_,
                         choice.reliability == Reliability::reliable ? DDS_RELIABILITY_RELIABLE
                                                                     : DDS_RELIABILITY_BEST_EFFORT,
                         DDS_MSECS(100));
    dds_qset_durability(qos_, choice.durability == Durability::transient_local
                                  ? DDS_DURABILITY_TRANSIENT_LOCAL
                                  : DDS_DURABILITY_VOLATILE);
    dds_qset_history(qos_, DDS_HISTORY_KEEP_LAST, choice.history_depth);
    // XCDR1 (DESIGN §6): what ROS 2 (rmw_cyclonedds) speaks for final types.
    const dds_data_representation_id_t xcdr1[] = {DDS_DATA_REPRESENTATION_XCDR1};
    dds_qset_data_representation(qos_, 1, xcdr1);
  }
  ~Qos() { dds_delete_qos(qos_); }
  Qos(const Qos&) = delete;
  Qos& operator=(const Qos&) = delete;
  Qos(Qos&&) = delete;
  Qos& operator=(Qos&&) = delete;
  [[nodiscard]] const dds_qos_t* get() const noexcept { return qos_; }
  // The writer's identity (dds.hpp kConsoleWriterIdentity, ...) as USER_DATA.
  void set_user_data(std::string_view data) noexcept {
    dds_qset_userdata(qos_, data.data(), data.size());
  }

 private:
  dds_qos_t* qos_;
};

// A publisher or subscriber (`create`) whose PARTITION QoS is the one name `partition`
// (dds_qset_partition1; partitions are QoS of publishers and subscribers, DDS 1.4 §2.2.3.13).
// Returns the entity or the negative return code.
dds_entity_t create_in_partition(const Participant& participant, std::string_view partition,
                                 dds_entity_t (*create)(dds_entity_t, const dds_qos_t*,
                                                        const dds_listener_t*)) {
  dds_qos_t* qos = dds_create_qos();
  const std::string name(partition);
  dds_qset_partition1(qos, name.c_str());
  const dds_entity_t entity = create(participant.handle(), qos, nullptr);
  dds_delete_qos(qos);
  return entity;
}

template <class Msg>
dds_entity_t create_topic(const Participant& participant) {
  using B = Binding<Msg>;
  Qos qos(B::qos);
  const std::string name(B::topic);
  return check(
      dds_create_topic(participant.handle(), B::descriptor, name.c_str(), qos.get(), nullptr),
      "creating topic " + name);
}

std::string read_profile(const std::filesystem::path& profile) {
  std::ifstream in(profile);
  if (!in) throw DdsError("DDS profile " + profile.string() + ": expected a readable XML file");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace

std::filesystem::path default_profile() {
  return TELEASSIST_DDS_LOOPBACK_PROFILE;
}

template <>
std::string_view topic_name<TaskLabel>() noexcept {
  return Binding<TaskLabel>::topic;
}
template <>
std::string_view topic_name<ThresholdUpdate>() noexcept {
  return Binding<ThresholdUpdate>::topic;
}
template <>
std::string_view topic_name<RtStatus>() noexcept {
  return Binding<RtStatus>::topic;
}
template <>
std::string_view topic_name<OperatorInput>() noexcept {
  return Binding<OperatorInput>::topic;
}
template <>
std::string_view topic_name<RemoteFeatureEvent>() noexcept {
  return Binding<RemoteFeatureEvent>::topic;
}
template <>
std::string_view topic_name<RemoteSignalSample>() noexcept {
  return Binding<RemoteSignalSample>::topic;
}
template <>
std::string_view type_name<TaskLabel>() noexcept {
  return Binding<TaskLabel>::descriptor->m_typename;
}
template <>
std::string_view type_name<ThresholdUpdate>() noexcept {
  return Binding<ThresholdUpdate>::descriptor->m_typename;
}
template <>
std::string_view type_name<RtStatus>() noexcept {
  return Binding<RtStatus>::descriptor->m_typename;
}
template <>
std::string_view type_name<OperatorInput>() noexcept {
  return Binding<OperatorInput>::descriptor->m_typename;
}
template <>
std::string_view type_name<RemoteFeatureEvent>() noexcept {
  return Binding<RemoteFeatureEvent>::descriptor->m_typename;
}
template <>
std::string_view type_name<RemoteSignalSample>() noexcept {
  return Binding<RemoteSignalSample>::descriptor->m_typename;
}

// ---------------------------------------------------------------------------------------------

Domain::Domain(std::uint32_t domain_id, const std::filesystem::path& profile) : id_(domain_id) {
  const std::string xml = read_profile(profile);
  handle_ = dds_create_domain(domain_id, xml.c_str());
  if (handle_ < 0) {
    throw DdsError("DDS domain " + std::to_string(domain_id) + " from profile " + profile.string() +
                   ": " + dds_text(handle_) +
                   (handle_ == DDS_RETCODE_PRECONDITION_NOT_MET
                        ? " (the domain already exists in this process)"
                        : " (check the XML)"));
  }
}

Domain::~Domain() {
  dds_delete(handle_);
}

Participant::Participant(const Domain& domain)
    : handle_(check(dds_create_participant(domain.id(), nullptr, nullptr),
                    "creating a participant on domain " + std::to_string(domain.id()))) {}

Participant::~Participant() {
  dds_delete(handle_);
}

template <class Msg>
Writer<Msg>::Writer(const Participant& participant, std::string_view identity)
    : Writer(participant, identity, identity) {}

template <class Msg>
Writer<Msg>::Writer(const Participant& participant, std::string_view identity,
                    std::string_view partition)
    : topic_(create_topic<Msg>(participant)) {
  const std::string what = "a writer for " + std::string(Binding<Msg>::topic);
  dds_entity_t parent = participant.handle();
  if (!partition.empty()) {
    publisher_ = create_in_partition(participant, partition, &dds_create_publisher);
    if (publisher_ < 0) {
      dds_delete(topic_);
      check(publisher_, "creating the publisher of " + what);
    }
    parent = publisher_;
  }
  Qos qos(Binding<Msg>::qos);
  if (!identity.empty()) qos.set_user_data(identity);
  writer_ = dds_create_writer(parent, topic_, qos.get(), nullptr);
  if (writer_ < 0) {
    if (publisher_ > 0) dds_delete(publisher_);
    dds_delete(topic_);
    check(writer_, "creating " + what);
  }
}

template <class Msg>
Writer<Msg>::~Writer() {
  dds_delete(writer_);
  if (publisher_ > 0) dds_delete(publisher_);
  dds_delete(topic_);
}

template <class Msg>
void Writer<Msg>::write(const Msg& message) {
  typename Binding<Msg>::Sample sample{};
  Binding<Msg>::to_dds(message, sample);
  const dds_return_t rc = dds_write(writer_, &sample);
  if (rc != DDS_RETCODE_OK) {
    throw DdsError("DDS: writing " + std::string(Binding<Msg>::topic) + " failed: " + dds_text(rc));
  }
}

template <class Msg>
std::uint32_t Writer<Msg>::matched_readers() const {
  dds_publication_matched_status_t status{};
  check(dds_get_publication_matched_status(writer_, &status), "publication matched status");
  return status.current_count;
}

template <class Msg>
bool Writer<Msg>::wait_for_readers(std::uint32_t n, std::chrono::nanoseconds timeout) const {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (matched_readers() < n) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

template <class Msg>
Reader<Msg>::Reader(const Participant& participant, std::string_view partition)
    : topic_(create_topic<Msg>(participant)) {
  const std::string what = "a reader for " + std::string(Binding<Msg>::topic);
  dds_entity_t parent = participant.handle();
  if (!partition.empty()) {
    subscriber_ = create_in_partition(participant, partition, &dds_create_subscriber);
    if (subscriber_ < 0) {
      dds_delete(topic_);
      check(subscriber_, "creating the subscriber of " + what);
    }
    parent = subscriber_;
  }
  Qos qos(Binding<Msg>::qos);
  reader_ = dds_create_reader(parent, topic_, qos.get(), nullptr);
  if (reader_ < 0) {
    if (subscriber_ > 0) dds_delete(subscriber_);
    dds_delete(topic_);
    check(reader_, "creating " + what);
  }
  waitset_ = check(dds_create_waitset(participant.handle()), "creating a waitset");
  condition_ = check(dds_create_readcondition(reader_, DDS_ANY_STATE), "creating a read condition");
  check(dds_waitset_attach(waitset_, condition_, reader_), "attaching the read condition");
}

template <class Msg>
Reader<Msg>::~Reader() {
  dds_delete(waitset_);
  dds_delete(condition_);
  dds_delete(reader_);
  if (subscriber_ > 0) dds_delete(subscriber_);
  dds_delete(topic_);
}

template <class Msg>
std::optional<std::string> Reader<Msg>::writer_identity(dds_instance_handle_t writer) const {
  dds_builtintopic_endpoint_t* endpoint = dds_get_matched_publication_data(reader_, writer);
  if (endpoint == nullptr) return std::nullopt;
  std::string identity;
  void* data = nullptr;
  std::size_t size = 0;
  if (endpoint->qos != nullptr && dds_qget_userdata(endpoint->qos, &data, &size) &&
      data != nullptr) {
    identity.assign(static_cast<const char*>(data), size);
    dds_free(data);
  }
  dds_builtintopic_free_endpoint(endpoint);
  return identity;
}

template <class Msg>
std::size_t Reader<Msg>::take(std::span<Msg> out, std::span<dds_instance_handle_t> writers) {
  if (!writers.empty() && writers.size() < out.size()) {
    throw std::invalid_argument("Reader::take: writers is shorter than out");
  }
  constexpr std::size_t kBatch = 16;
  using Sample = typename Binding<Msg>::Sample;
  std::array<Sample, kBatch> samples{};
  std::array<void*, kBatch> pointers{};
  std::array<dds_sample_info_t, kBatch> infos{};
  std::size_t n = 0;
  while (n < out.size()) {
    const std::size_t want = std::min(kBatch, out.size() - n);
    for (std::size_t i = 0; i < want; ++i) pointers[i] = &samples[i];
    const dds_return_t got =
        dds_take(reader_, pointers.data(), infos.data(), want, static_cast<std::uint32_t>(want));
    if (got < 0) {
      throw DdsError("DDS: taking from " + std::string(Binding<Msg>::topic) +
                     " failed: " + dds_text(got));
    }
    if (got == 0) break;
    for (std::size_t i = 0; i < static_cast<std::size_t>(got); ++i) {
      if (!infos[i].valid_data) continue;
      if (!writers.empty()) writers[n] = infos[i].publication_handle;
      Binding<Msg>::from_dds(samples[i], out[n++]);
    }
  }
  return n;
}

template <class Msg>
bool Reader<Msg>::wait_for_data(std::chrono::nanoseconds timeout) {
  const dds_return_t rc =
      dds_waitset_wait(waitset_, nullptr, 0, static_cast<dds_duration_t>(timeout.count()));
  if (rc < 0) throw DdsError("DDS: waiting for data failed: " + dds_text(rc));
  return rc > 0;
}

template <class Msg>
std::uint32_t Reader<Msg>::matched_writers() const {
  dds_subscription_matched_status_t status{};
  check(dds_get_subscription_matched_status(reader_, &status), "subscription matched status");
  return status.current_count;
}

template <class Msg>
Subscription<Msg>::Subscription(const Participant& participant, Sink sink, Delivery delivery)
    : reader_(participant), sink_(std::move(sink)), delivery_(delivery) {
  start(participant);
}

template <class Msg>
Subscription<Msg>::Subscription(const Participant& participant, Sink sink, WriterFilter filter)
    : reader_(participant, filter.accepted_identity),
      sink_(std::move(sink)),
      filter_(std::move(filter)) {
  start(participant);
}

template <class Msg>
void Subscription<Msg>::start(const Participant& participant) {
  if (delivery_ == Delivery::receive_thread) {
    dds_listener_t* listener = dds_create_listener(this);
    dds_lset_data_available(listener, &Subscription::on_data_available);
    const dds_return_t rc = dds_set_listener(reader_.handle(), listener);
    dds_delete_listener(listener);
    if (rc != DDS_RETCODE_OK) {
      throw DdsError("DDS: setting the data-available listener of " +
                     std::string(Binding<Msg>::topic) + " failed: " + dds_text(rc));
    }
    drain();  // whatever arrived before the listener was in place
    return;
  }
  waitset_ = check(dds_create_waitset(participant.handle()), "creating a waitset");
  guard_ = check(dds_create_guardcondition(participant.handle()), "creating a guard condition");
  condition_ =
      check(dds_create_readcondition(reader_.handle(), DDS_ANY_STATE), "creating a read condition");
  check(dds_waitset_attach(waitset_, guard_, guard_), "attaching the guard condition");
  check(dds_waitset_attach(waitset_, condition_, condition_), "attaching the read condition");
  thread_ = std::thread([this] { run(); });
}

template <class Msg>
bool Subscription<Msg>::accepted(dds_instance_handle_t writer) {
  if (const auto known = writer_accepted_.find(writer); known != writer_accepted_.end()) {
    return known->second;
  }
  const std::optional<std::string> identity = reader_.writer_identity(writer);
  if (!identity) return false;  // not matched (any more): nothing to remember
  const bool ok = *identity == filter_->accepted_identity;
  writer_accepted_.emplace(writer, ok);
  return ok;
}

template <class Msg>
Subscription<Msg>::~Subscription() {
  if (delivery_ == Delivery::receive_thread) {
    (void)dds_set_listener(reader_.handle(), nullptr);  // waits for a callback in progress
    return;
  }
  dds_set_guardcondition(guard_, true);
  thread_.join();
  dds_delete(waitset_);
  dds_delete(condition_);
  dds_delete(guard_);
}

template <class Msg>
void Subscription<Msg>::on_data_available(dds_entity_t /*reader*/, void* self) noexcept {
  static_cast<Subscription*>(self)->drain();
}

template <class Msg>
void Subscription<Msg>::drain() noexcept {
  std::array<Msg, 16> batch{};
  std::array<dds_instance_handle_t, 16> writers{};
  for (;;) {
    std::size_t got = 0;
    // A failing take is counted and retried at the next wake-up; the subscription never ends
    // early (a dead one would freeze the RT side's mailbox at its last value).
    if (!faults_.run([&] { got = filter_ ? reader_.take(batch, writers) : reader_.take(batch); })) {
      if (delivery_ == Delivery::own_thread) {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));  // no busy retry loop
      }
      return;
    }
    for (std::size_t i = 0; i < got; ++i) {
      (void)faults_.run([&] {
        if (!filter_ || accepted(writers[i])) {
          sink_(batch[i]);
        } else {
          rejected_.fetch_add(1, std::memory_order_relaxed);
          if (filter_->rejected) filter_->rejected();
        }
      });
    }
    received_.fetch_add(got, std::memory_order_relaxed);
    if (got < batch.size()) return;
  }
}

template <class Msg>
void Subscription<Msg>::run() noexcept {
  for (;;) {
    std::array<dds_attach_t, 2> triggered{};
    const dds_return_t n =
        dds_waitset_wait(waitset_, triggered.data(), triggered.size(), DDS_INFINITY);
    if (n < 0) return;  // entity deleted under us: shutting down
    bool stop = false;
    for (dds_return_t i = 0; i < n; ++i) {
      if (triggered[static_cast<std::size_t>(i)] == static_cast<dds_attach_t>(guard_)) stop = true;
    }
    if (stop) return;
    drain();
  }
}

template class Writer<TaskLabel>;
template class Writer<ThresholdUpdate>;
template class Writer<RtStatus>;
template class Writer<OperatorInput>;
template class Writer<RemoteFeatureEvent>;
template class Writer<RemoteSignalSample>;
template class Reader<TaskLabel>;
template class Reader<ThresholdUpdate>;
template class Reader<RtStatus>;
template class Reader<OperatorInput>;
template class Reader<RemoteFeatureEvent>;
template class Reader<RemoteSignalSample>;
template class Subscription<TaskLabel>;
template class Subscription<ThresholdUpdate>;
template class Subscription<RtStatus>;
template class Subscription<OperatorInput>;

}  // namespace teleassist::ipc::dds
