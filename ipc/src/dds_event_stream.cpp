// The event stream over DDS (dds_event_stream.hpp; docs/ipc.md "Remote classifier").

#include "teleassist/ipc/dds_event_stream.hpp"

#include <unistd.h>

#include <algorithm>
#include <random>
#include <string>

namespace teleassist::ipc::dds {

namespace {

dds_entity_t check(dds_entity_t entity, const char* what) {
  if (entity < 0) {
    throw DdsError(std::string("DDS: ") + what + " failed: " + dds_strretcode(entity));
  }
  return entity;
}

}  // namespace

std::uint64_t make_writer_epoch() {
  std::random_device rd;
  std::uint64_t v = (std::uint64_t{rd()} << 32) ^ std::uint64_t{rd()};
  v ^= static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
  v ^= static_cast<std::uint64_t>(::getpid()) << 17;
  // splitmix64 finaliser spreads the mixed bits; 0 means "no event yet" to the reader.
  v += 0x9E3779B97F4A7C15ULL;
  v = (v ^ (v >> 30)) * 0xBF58476D1CE4E5B9ULL;
  v = (v ^ (v >> 27)) * 0x94D049BB133111EBULL;
  v ^= v >> 31;
  return v == 0 ? 1 : v;
}

EventForwarderOptions event_forwarder_options(const config::EventStreamParameters& p) {
  EventForwarderOptions o;
  o.event_capacity = static_cast<std::uint64_t>(p.event_capacity);
  o.sample_capacity = static_cast<std::uint64_t>(p.sample_capacity);
  return o;
}

// ---------------------------------------------------------------------------------------------

EventForwarder::EventForwarder(const Participant& participant, const EventForwarderOptions& options)
    : epoch_(options.epoch != 0 ? options.epoch : make_writer_epoch()),
      poll_period_(options.poll_period),
      events_(options.event_capacity),
      samples_(options.sample_capacity),
      events_in_(events_.writer()),
      samples_in_(samples_.writer()),
      events_out_(events_.reader()),
      samples_out_(samples_.reader()),
      event_writer_(participant),
      sample_writer_(participant) {}

EventForwarder::~EventForwarder() {
  stop();
}

void EventForwarder::start() {
  if (thread_.joinable()) return;
  done_.store(false, std::memory_order_release);
  thread_ = std::thread([this] { run(); });
}

void EventForwarder::stop() {
  if (!thread_.joinable()) return;
  done_.store(true, std::memory_order_release);
  thread_.join();
}

std::size_t EventForwarder::forward_pending() {
  std::size_t taken = 0;
  RemoteFeatureEvent event;
  event.epoch = epoch_;
  while (events_out_.pop(event.event)) {
    ++taken;
    if (faults_.run([&] { event_writer_.write(event); })) {
      counters_.events_published.fetch_add(1, std::memory_order_relaxed);
    } else {
      counters_.publish_errors.fetch_add(1, std::memory_order_relaxed);
    }
  }
  RemoteSignalSample sample;
  sample.epoch = epoch_;
  while (samples_out_.pop(sample.sample)) {
    ++taken;
    if (faults_.run([&] { sample_writer_.write(sample); })) {
      counters_.samples_published.fetch_add(1, std::memory_order_relaxed);
    } else {
      counters_.publish_errors.fetch_add(1, std::memory_order_relaxed);
    }
  }
  return taken;
}

std::uint32_t EventForwarder::matched_readers() const {
  return std::min(event_writer_.matched_readers(), sample_writer_.matched_readers());
}

void EventForwarder::run() noexcept {
  // Polling, not a wake-up from the RT thread: a futex or eventfd write would be a system call
  // on the RT path. Draining everything per wake-up batches the 1 kHz samples.
  while (!done_.load(std::memory_order_acquire)) {
    if (forward_pending() == 0) std::this_thread::sleep_for(poll_period_);
  }
  forward_pending();  // what was pushed before stop()
}

// ---------------------------------------------------------------------------------------------

RemoteEventStreamReader::RemoteEventStreamReader(const Participant& participant)
    : events_(participant), samples_(participant) {
  waitset_ = check(dds_create_waitset(participant.handle()), "creating a waitset");
  event_condition_ = check(dds_create_readcondition(events_.handle(), DDS_ANY_STATE),
                           "creating a read condition for feature events");
  sample_condition_ = check(dds_create_readcondition(samples_.handle(), DDS_ANY_STATE),
                            "creating a read condition for signal samples");
  check(dds_waitset_attach(waitset_, event_condition_, event_condition_),
        "attaching the feature-event condition");
  check(dds_waitset_attach(waitset_, sample_condition_, sample_condition_),
        "attaching the signal-sample condition");
}

RemoteEventStreamReader::~RemoteEventStreamReader() {
  dds_delete(waitset_);
  dds_delete(event_condition_);
  dds_delete(sample_condition_);
}

bool RemoteEventStreamReader::wait(std::chrono::nanoseconds timeout) {
  if (event_next_ < event_count_ || sample_next_ < sample_count_) return true;
  const dds_return_t rc =
      dds_waitset_wait(waitset_, nullptr, 0, static_cast<dds_duration_t>(timeout.count()));
  if (rc < 0)
    throw DdsError(std::string("DDS: waiting for the event stream failed: ") + dds_strretcode(rc));
  return rc > 0;
}

bool RemoteEventStreamReader::pop_event(FeatureEventRecord& out) {
  if (event_next_ == event_count_) {
    event_next_ = 0;
    event_count_ = events_.take(event_batch_);
    if (event_count_ == 0) return false;
  }
  const RemoteFeatureEvent& m = event_batch_[event_next_++];
  if (m.epoch != epoch_) {
    epoch_ = m.epoch;
    ++epochs_seen_;
  }
  out = m.event;
  return true;
}

bool RemoteEventStreamReader::pop_sample(SignalSampleRecord& out) {
  if (sample_next_ == sample_count_) {
    sample_next_ = 0;
    sample_count_ = samples_.take(sample_batch_);
    if (sample_count_ == 0) return false;
  }
  const RemoteSignalSample& m = sample_batch_[sample_next_++];
  if (m.epoch != sample_epoch_) {
    sample_epoch_ = m.epoch;  // a new RT run: its sequence starts afresh
  } else if (m.sample.sequence > next_sample_sequence_) {
    samples_missed_ += m.sample.sequence - next_sample_sequence_;
  }
  next_sample_sequence_ = m.sample.sequence + 1;
  out = m.sample;
  return true;
}

}  // namespace teleassist::ipc::dds
