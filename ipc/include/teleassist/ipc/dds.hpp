#pragma once
// Thin C++ RAII wrappers over Cyclone DDS's C API for the teleassist topics [DESIGN §6]. DDS
// calls run on non-RT threads only: a Subscription's thread takes samples and hands them to a
// sink (typically a mailbox's write()); the RT loop reads the mailbox.
//
// Topics (ROS 2 naming, types from ipc/idl/, final extensibility, no keys, XCDR1):
//   rt/teleassist/task_label      TaskLabel        reliable, keep-last 1, volatile
//   rt/teleassist/thresholds      ThresholdUpdate  reliable, keep-last 1, transient-local
//   rt/teleassist/status          RtStatus         best-effort, keep-last 1, volatile
//   rt/teleassist/operator_input  OperatorInput    reliable, keep-last 1, transient-local
//   rt/teleassist/feature_events  RemoteFeatureEvent  reliable, keep-last 4096, volatile
//   rt/teleassist/signal_samples  RemoteSignalSample  best-effort, keep-last 1024, volatile
// (the last two only with ipc.event_stream.transport: dds, dds_event_stream.hpp)
// docs/ipc.md explains each choice.

#include <dds/dds.h>

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <thread>
#include <unordered_map>

#include "teleassist/ipc/event_stream.hpp"
#include "teleassist/ipc/messages.hpp"
#include "teleassist/ipc/thread_faults.hpp"

namespace teleassist::ipc::dds {

class DdsError : public IpcError {
 public:
  using IpcError::IpcError;
};

// The shipped loopback profile (config/dds/cyclonedds-loopback.xml).
[[nodiscard]] std::filesystem::path default_profile();

inline constexpr std::string_view kTaskLabelTopic = "rt/teleassist/task_label";
inline constexpr std::string_view kThresholdsTopic = "rt/teleassist/thresholds";
inline constexpr std::string_view kStatusTopic = "rt/teleassist/status";
inline constexpr std::string_view kOperatorInputTopic = "rt/teleassist/operator_input";
inline constexpr std::string_view kFeatureEventsTopic = "rt/teleassist/feature_events";
inline constexpr std::string_view kSignalSamplesTopic = "rt/teleassist/signal_samples";
// History depths of the event-stream topics (docs/ipc.md "Remote classifier"): feature events
// must not be lost in normal operation, so the reliable writer keeps seconds of them unacked
// (at the seeds' symbol rates) rather than blocking; samples are best effort, and the reader's
// history absorbs a classifier stall of about 1 s at 1 kHz.
inline constexpr std::int32_t kFeatureEventHistoryDepth = 4096;
inline constexpr std::int32_t kSignalSampleHistoryDepth = 1024;

// The topic a message type is published on (defined for the six messages above).
template <class Msg>
[[nodiscard]] std::string_view topic_name() noexcept;
template <>
std::string_view topic_name<TaskLabel>() noexcept;
template <>
std::string_view topic_name<ThresholdUpdate>() noexcept;
template <>
std::string_view topic_name<RtStatus>() noexcept;
template <>
std::string_view topic_name<OperatorInput>() noexcept;
template <>
std::string_view topic_name<RemoteFeatureEvent>() noexcept;
template <>
std::string_view topic_name<RemoteSignalSample>() noexcept;
// The DDS type name ("teleassist_msgs::msg::dds_::TaskLabel_", ...).
template <class Msg>
[[nodiscard]] std::string_view type_name() noexcept;
template <>
std::string_view type_name<TaskLabel>() noexcept;
template <>
std::string_view type_name<ThresholdUpdate>() noexcept;
template <>
std::string_view type_name<RtStatus>() noexcept;
template <>
std::string_view type_name<OperatorInput>() noexcept;
template <>
std::string_view type_name<RemoteFeatureEvent>() noexcept;
template <>
std::string_view type_name<RemoteSignalSample>() noexcept;

// A DDS domain configured from a Cyclone XML profile (dds_create_domain). One per domain id per
// process; create it before any participant on that id.
class Domain {
 public:
  Domain(std::uint32_t domain_id, const std::filesystem::path& profile);
  ~Domain();
  Domain(const Domain&) = delete;
  Domain& operator=(const Domain&) = delete;
  Domain(Domain&&) = delete;
  Domain& operator=(Domain&&) = delete;
  [[nodiscard]] std::uint32_t id() const noexcept { return id_; }

 private:
  std::uint32_t id_;
  dds_entity_t handle_;
};

class Participant {
 public:
  explicit Participant(const Domain& domain);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;
  Participant(Participant&&) = delete;
  Participant& operator=(Participant&&) = delete;
  [[nodiscard]] dds_entity_t handle() const noexcept { return handle_; }

 private:
  dds_entity_t handle_;
};

// Writer identities (DDS USER_DATA QoS of the writer) of the OperatorInput publishers; the
// controller accepts only the one named by safety.console_writer (docs/safety.md "Operator
// input lease"). An identity tells the intended writer from a mistaken one (a simulator, a second
// console); it is not authentication (that is DDS Security's, docs/ipc.md).
//
// A writer with an identity also publishes in the DDS partition of that name (PARTITION QoS of
// its publisher), and the controller's OperatorInput reader subscribes to the partition of
// safety.console_writer only: a robot configured for the console never even matches
// teleassist-hil's writer, whatever domain the simulator runs on. The identity check
// (WriterFilter) stays behind it for a writer that puts itself into the console's partition.
inline constexpr std::string_view kConsoleWriterIdentity = "teleassist-console";
inline constexpr std::string_view kHilWriterIdentity = "teleassist-hil";

template <class Msg>
class Writer {
 public:
  // `identity`, when not empty, is the writer's USER_DATA (what Reader::writer_identity reads)
  // and the partition it publishes in; without one it publishes in the default partition.
  explicit Writer(const Participant& participant, std::string_view identity = {});
  // An explicit `partition` ("" = the default partition), whatever the identity.
  Writer(const Participant& participant, std::string_view identity, std::string_view partition);
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;
  Writer(Writer&&) = delete;
  Writer& operator=(Writer&&) = delete;

  void write(const Msg& message);  // throws DdsError
  [[nodiscard]] std::uint32_t matched_readers() const;
  // Polls until at least `n` readers match or `timeout` passes.
  bool wait_for_readers(std::uint32_t n, std::chrono::nanoseconds timeout) const;

 private:
  dds_entity_t topic_;
  dds_entity_t publisher_ = 0;  // only with a partition
  dds_entity_t writer_;
};

template <class Msg>
class Reader {
 public:
  // Subscribes in `partition` ("" = the default partition).
  explicit Reader(const Participant& participant, std::string_view partition = {});
  ~Reader();
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;
  Reader(Reader&&) = delete;
  Reader& operator=(Reader&&) = delete;

  // Takes up to out.size() samples with valid data (oldest first); returns how many. With
  // `writers` (at least out.size() long), writers[i] is the publication handle of out[i].
  std::size_t take(std::span<Msg> out, std::span<dds_instance_handle_t> writers = {});
  // The USER_DATA of a matched writer (Writer's `identity`; "" when it has none); nullopt when
  // no such writer is matched (any more).
  [[nodiscard]] std::optional<std::string> writer_identity(dds_instance_handle_t writer) const;
  // Blocks until data is available or `timeout` passes.
  bool wait_for_data(std::chrono::nanoseconds timeout);
  [[nodiscard]] std::uint32_t matched_writers() const;
  [[nodiscard]] dds_entity_t handle() const noexcept { return reader_; }

 private:
  dds_entity_t topic_;
  dds_entity_t subscriber_ = 0;  // only with a partition
  dds_entity_t reader_;
  dds_entity_t waitset_;
  dds_entity_t condition_;
};

// A non-RT thread that waits on a Reader (waitset) and passes every sample to `sink`.
// With a WriterFilter the reader subscribes in the partition `accepted_identity` only, and only
// samples of the writer whose identity is `accepted_identity` reach the sink; every other sample
// (a writer of another identity in that partition) is dropped and `rejected` is called (on the
// subscription's thread).
struct WriterFilter {
  std::string accepted_identity;
  std::function<void()> rejected;
};

// Where a Subscription's sink runs. `own_thread`: a thread of the Subscription that waits on a
// waitset. `receive_thread`: a DATA_AVAILABLE listener, i.e. on Cyclone's receive thread that
// stored the sample, one thread wake-up (≈ 20–60 µs on a loaded VM, docs/timing.md) earlier;
// the sink must then be short and never block (a mailbox write), as it holds up every other
// sample that thread delivers.
enum class Delivery : std::uint8_t { own_thread, receive_thread };

template <class Msg>
class Subscription {
 public:
  using Sink = std::function<void(const Msg&)>;
  Subscription(const Participant& participant, Sink sink, Delivery delivery = Delivery::own_thread);
  Subscription(const Participant& participant, Sink sink, WriterFilter filter);
  // Wakes the thread (guard condition) and joins it; or removes the listener, which waits for a
  // callback in progress (dds_set_listener).
  ~Subscription();
  Subscription(const Subscription&) = delete;
  Subscription& operator=(const Subscription&) = delete;
  Subscription(Subscription&&) = delete;
  Subscription& operator=(Subscription&&) = delete;

  [[nodiscard]] std::uint64_t received() const noexcept {
    return received_.load(std::memory_order_relaxed);
  }
  [[nodiscard]] std::uint32_t matched_writers() const { return reader_.matched_writers(); }
  // Samples dropped by the WriterFilter.
  [[nodiscard]] std::uint64_t rejected() const noexcept {
    return rejected_.load(std::memory_order_relaxed);
  }
  // What the thread caught (a throwing sink, a failing take); it carries on after each.
  [[nodiscard]] const ThreadFaults& faults() const noexcept { return faults_; }

 private:
  void start(const Participant& participant);
  void run() noexcept;
  // Takes every sample there is and passes each to the sink (either Delivery).
  void drain() noexcept;
  static void on_data_available(dds_entity_t reader, void* self) noexcept;
  [[nodiscard]] bool accepted(dds_instance_handle_t writer);
  Reader<Msg> reader_;
  Sink sink_;
  std::optional<WriterFilter> filter_;
  std::unordered_map<dds_instance_handle_t, bool> writer_accepted_;  // per matched writer
  std::atomic<std::uint64_t> rejected_{0};
  ThreadFaults faults_{"DDS subscription"};
  dds_entity_t waitset_ = 0;  // these three with Delivery::own_thread only
  dds_entity_t guard_ = 0;
  dds_entity_t condition_ = 0;
  std::atomic<std::uint64_t> received_{0};
  Delivery delivery_ = Delivery::own_thread;
  std::thread thread_;
};

extern template class Writer<TaskLabel>;
extern template class Writer<ThresholdUpdate>;
extern template class Writer<RtStatus>;
extern template class Writer<OperatorInput>;
extern template class Writer<RemoteFeatureEvent>;
extern template class Writer<RemoteSignalSample>;
extern template class Reader<TaskLabel>;
extern template class Reader<ThresholdUpdate>;
extern template class Reader<RtStatus>;
extern template class Reader<OperatorInput>;
extern template class Reader<RemoteFeatureEvent>;
extern template class Reader<RemoteSignalSample>;
extern template class Subscription<TaskLabel>;
extern template class Subscription<ThresholdUpdate>;
extern template class Subscription<RtStatus>;
extern template class Subscription<OperatorInput>;

}  // namespace teleassist::ipc::dds
