// IPC benchmark (DESIGN §11: speed is a report, not a test). Between two processes on this host:
//   1. the teleassist event-stream ring (shared memory, SPSC): one-way latency p50/p99/max and
//      throughput, 56-byte FeatureEventRecord;
//   2. iceoryx (if found at configure time; iox-roudi is started by this program) with the same
//      payload size, measured the same way in the same run;
//   3. a minimal SPSC ring (two indices in an anonymous shared mapping) for the ring's own cost;
//   4. the reader's idle wait: a fixed 500 µs sleep (the classifier before), the futex wake-up
//      and spin-then-futex, with what each push cost the sender;
//   5. a plain Cyclone DDS ping-pong round trip on the loopback profile (TaskLabel, 80 bytes).
// One-way latency = receive time − the send timestamp in the payload (CLOCK_MONOTONIC is shared
// by the processes of one host); the receiver busy-polls, the sender sleeps between messages.
//
//   bench_ipc [--records N] [--throughput-records N] [--dds-rounds N] [--gap-us G]
//             [--samples DIR]

#include <dds/dds.h>
#include <sched.h>
#include <signal.h>
#include <spawn.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <new>
#include <string>
#include <thread>
#include <vector>

#include "TaskLabel.h"
#include "teleassist/ipc/dds.hpp"
#include "teleassist/ipc/event_stream.hpp"

#ifdef TELEASSIST_HAVE_ICEORYX
extern "C" {  // the C binding's headers do not declare C linkage themselves
#include "iceoryx_binding_c/publisher.h"
#include "iceoryx_binding_c/runtime.h"
#include "iceoryx_binding_c/subscriber.h"
}
#endif

extern char** environ;

namespace {

using teleassist::ipc::EventStreamOptions;
using teleassist::ipc::EventStreamReader;
using teleassist::ipc::EventStreamWriter;
using teleassist::ipc::FeatureEventRecord;
using teleassist::ipc::monotonic_now_ns;

struct Settings {
  std::uint64_t records = 10000;               // latency samples per transport
  std::uint64_t throughput_records = 2000000;  // records in the throughput run
  std::uint64_t dds_rounds = 2000;
  std::int64_t gap_ns = 500000;  // sender period in the latency runs (2 kHz)
};

struct Latency {
  double p50_us = 0, p99_us = 0, max_us = 0;
};

// --samples DIR: every latency sample of every run, one value in ns per line, sorted, in
// DIR/<name>.txt (the CDFs of scripts/timing_report.sh).
std::string g_samples_dir;

Latency summarise(std::vector<std::int64_t>& ns, const std::string& name) {
  Latency l;
  if (ns.empty()) return l;
  std::sort(ns.begin(), ns.end());
  if (!g_samples_dir.empty()) {
    if (std::FILE* f = std::fopen((g_samples_dir + "/" + name + ".txt").c_str(), "w")) {
      for (const std::int64_t v : ns) std::fprintf(f, "%lld\n", static_cast<long long>(v));
      std::fclose(f);
    }
  }
  const auto at = [&](double q) {
    return static_cast<double>(
               ns[static_cast<std::size_t>(q * static_cast<double>(ns.size() - 1))]) /
           1000.0;
  };
  l.p50_us = at(0.5);
  l.p99_us = at(0.99);
  l.max_us = static_cast<double>(ns.back()) / 1000.0;
  return l;
}

// The sender sleeps to its next send time (absolute, like the RT loop's period wait), so on a
// loaded machine only the receiver occupies a CPU.
void sleep_until(std::int64_t t_ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t_ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(t_ns % 1'000'000'000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) != 0) {
  }
}

// The senders' loop (every transport): records 0 … n − 1, the first `paced` of them one every
// gap_ns (sleep_until), the rest back to back (throughput); send(i) retries until it is taken.
template <class Send>
void send_paced(std::uint64_t n, std::uint64_t paced, std::int64_t gap_ns, Send send) {
  std::int64_t next = monotonic_now_ns();
  for (std::uint64_t i = 0; i < n; ++i) {
    if (i < paced) {
      next += gap_ns;
      sleep_until(next);
    }
    send(i);
  }
}

// The receiver's side of a ring run: attach to the segment the sender (a child) creates, then
// let the sender begin (one byte on its `go` pipe).
auto attach_and_start(const EventStreamOptions& o, int go_fd) {
  auto reader = EventStreamReader::wait_for(o, std::chrono::seconds(10));
  if (!reader || write(go_fd, "x", 1) != 1) std::exit(1);
  return reader;
}

int wait_child(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

FeatureEventRecord record(std::uint64_t i) {
  FeatureEventRecord r;
  r.sequence = i;
  r.timestamp_ns = monotonic_now_ns();
  return r;
}

// ---------------------------------------------------------------------------------------------
// teleassist ring

struct RingResult {
  Latency latency;
  double throughput_mps = 0;  // million records per second
  std::uint64_t lost = 0;
};

// The receiver of the ring runs: busy-polls `pop` until record n − 1 arrived; one-way latency
// per record (latency runs) or the throughput from the first to the last (throughput runs).
template <class Pop>
void receive_all(Pop pop, std::uint64_t n, bool throughput, RingResult& result,
                 std::vector<std::int64_t>& latencies) {
  FeatureEventRecord r;
  std::uint64_t got = 0;
  std::int64_t first = 0;
  while (got < n) {
    if (!pop(r)) continue;
    const std::int64_t now = monotonic_now_ns();
    if (got == 0) first = now;
    if (!throughput) latencies.push_back(now - r.timestamp_ns);
    result.lost += r.sequence - got;
    got = r.sequence + 1;
    if (throughput && got == n) {
      result.throughput_mps = static_cast<double>(n) / static_cast<double>(now - first) * 1e3;
    }
  }
}

RingResult bench_ring(const Settings& s) {
  RingResult result;
  EventStreamOptions o;
  o.name = "/teleassist-bench-" + std::to_string(getpid());
  o.geometry.event_capacity = 256;  // = iceoryx's maximum subscriber queue, for a fair queue depth
  o.geometry.sample_capacity = 2;
  for (const bool throughput : {false, true}) {
    // A fresh segment per run, so the reader cannot attach to the previous run's one.
    EventStreamWriter::remove(o.name);
    const std::uint64_t n = throughput ? s.throughput_records : s.records;
    int go[2];
    if (pipe(go) != 0) std::exit(1);
    const pid_t child = fork();
    if (child == 0) {
      auto w = EventStreamWriter::create(o);
      char byte = 0;
      if (read(go[0], &byte, 1) != 1) _exit(2);
      send_paced(n, throughput ? 0 : n, s.gap_ns, [&](std::uint64_t i) {
        while (!w.push_event(record(i))) {
        }
      });
      _exit(0);
    }
    auto reader = attach_and_start(o, go[1]);
    std::vector<std::int64_t> latencies;
    latencies.reserve(n);
    receive_all([&](FeatureEventRecord& r) { return reader->pop_event(r); }, n, throughput, result,
                latencies);
    wait_child(child);
    close(go[0]);
    close(go[1]);
    if (!throughput) result.latency = summarise(latencies, "shm_ring");
    reader.reset();
  }
  EventStreamWriter::remove(o.name);
  return result;
}

// ---------------------------------------------------------------------------------------------
// How the reader waits for the next event (the classifier's idle wait, docs/timing.md): the
// sender pushes one event every gap_ns (sleeping in between, like the RT loop), the reader
// pops everything and then waits in one of three ways; one-way latency as above, and what each
// push cost the sender.

enum class WaitMode { sleep_500us, futex, spin_50us_then_futex };

const char* to_string_id(WaitMode m) {
  switch (m) {
    case WaitMode::sleep_500us:
      return "sleep_500us";
    case WaitMode::futex:
      return "futex";
    case WaitMode::spin_50us_then_futex:
      return "spin_50us_futex";
  }
  return "unknown";
}

const char* to_string(WaitMode m) {
  switch (m) {
    case WaitMode::sleep_500us:
      return "ring, reader sleeps 500 us";
    case WaitMode::futex:
      return "ring, reader futex wake";
    case WaitMode::spin_50us_then_futex:
      return "ring, spin 50 us + futex";
  }
  return "?";
}

struct WakeResult {
  Latency latency;
  double push_ns_mean = 0;  // sender: push_event, the wake-up included
  double push_ns_p99 = 0;
  std::uint64_t wakeups = 0;  // FUTEX_WAKE calls the sender made
  std::uint64_t events = 0;
  bool sender_fifo = false;  // the sender ran SCHED_FIFO 80
};

WakeResult bench_wake(const Settings& s, WaitMode mode) {
  WakeResult result;
  EventStreamOptions o;
  o.name = "/teleassist-bench-wake-" + std::to_string(getpid());
  o.geometry.event_capacity = 256;
  o.geometry.sample_capacity = 2;
  EventStreamWriter::remove(o.name);
  const std::uint64_t n = s.records;
  int go[2];
  int back[2];
  if (pipe(go) != 0 || pipe(back) != 0) std::exit(1);
  const pid_t child = fork();
  if (child == 0) {
    // The sender plays the RT thread: SCHED_FIFO above the reader when permitted, so that a
    // woken reader does not preempt it inside push_event (as the classifier, below the RT
    // loop's priority, cannot preempt teleassist-rt).
    sched_param fifo{};
    fifo.sched_priority = 80;
    const bool rt = sched_setscheduler(0, SCHED_FIFO, &fifo) == 0;
    auto w = EventStreamWriter::create(o);
    char byte = 0;
    if (read(go[0], &byte, 1) != 1) _exit(2);
    std::vector<std::int64_t> push_ns;
    push_ns.reserve(n);
    send_paced(n, n, s.gap_ns, [&](std::uint64_t i) {
      const std::int64_t before = monotonic_now_ns();
      while (!w.push_event(record(i))) {
      }
      push_ns.push_back(monotonic_now_ns() - before);
    });
    WakeResult mine;
    double sum = 0;
    for (const auto v : push_ns) sum += static_cast<double>(v);
    mine.push_ns_mean = sum / static_cast<double>(push_ns.size());
    std::sort(push_ns.begin(), push_ns.end());
    mine.push_ns_p99 = static_cast<double>(push_ns[push_ns.size() * 99 / 100]);
    mine.wakeups = w.reader_wakeups();
    mine.sender_fifo = rt;
    if (write(back[1], &mine, sizeof mine) != static_cast<ssize_t>(sizeof mine)) _exit(3);
    _exit(0);
  }
  auto reader = attach_and_start(o, go[1]);
  std::vector<std::int64_t> latencies;
  latencies.reserve(n);
  FeatureEventRecord r;
  std::uint64_t got = 0;
  while (got < n) {
    if (reader->pop_event(r)) {
      latencies.push_back(monotonic_now_ns() - r.timestamp_ns);
      got = r.sequence + 1;
      continue;
    }
    switch (mode) {
      case WaitMode::sleep_500us:
        std::this_thread::sleep_for(std::chrono::microseconds(500));
        break;
      case WaitMode::futex:
        reader->wait_for_event(std::chrono::milliseconds(100));
        break;
      case WaitMode::spin_50us_then_futex:
        reader->wait_for_event(std::chrono::milliseconds(100), std::chrono::microseconds(50));
        break;
    }
  }
  WakeResult theirs;
  if (read(back[0], &theirs, sizeof theirs) == static_cast<ssize_t>(sizeof theirs)) {
    result = theirs;
  }
  wait_child(child);
  for (const int fd : {go[0], go[1], back[0], back[1]}) close(fd);
  result.latency = summarise(latencies, std::string("wake_") + to_string_id(mode));
  result.events = got;
  reader.reset();
  EventStreamWriter::remove(o.name);
  return result;
}

// ---------------------------------------------------------------------------------------------
// A minimal SPSC ring (the reference for the event-stream ring's own overhead: no header, no
// epoch, no liveness, no SIGBUS guard): two indices and 256 slots in an anonymous shared
// mapping, the same acquire/release protocol, the same receiver busy-poll.

struct MinimalRing {
  alignas(64) std::atomic<std::uint64_t> write{0};
  alignas(64) std::atomic<std::uint64_t> read{0};
  alignas(64) std::array<FeatureEventRecord, 256> slots{};
};

RingResult bench_minimal_ring(const Settings& s) {
  RingResult result;
  void* memory =
      mmap(nullptr, sizeof(MinimalRing), PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
  if (memory == MAP_FAILED) std::exit(1);
  for (const bool throughput : {false, true}) {
    auto* ring = new (memory) MinimalRing{};
    const std::uint64_t n = throughput ? s.throughput_records : s.records;
    const pid_t child = fork();
    if (child == 0) {
      std::uint64_t read_cache = 0;
      send_paced(n, throughput ? 0 : n, s.gap_ns, [&](std::uint64_t i) {
        while (i - read_cache >= ring->slots.size()) {
          read_cache = ring->read.load(std::memory_order_acquire);
        }
        ring->slots[i % ring->slots.size()] = record(i);
        ring->write.store(i + 1, std::memory_order_release);
      });
      _exit(0);
    }
    std::vector<std::int64_t> latencies;
    latencies.reserve(n);
    std::uint64_t read = 0;
    std::uint64_t write_cache = 0;
    const auto pop = [&](FeatureEventRecord& r) {
      if (read == write_cache) {
        write_cache = ring->write.load(std::memory_order_acquire);
        if (read == write_cache) return false;
      }
      r = ring->slots[read % ring->slots.size()];
      ring->read.store(++read, std::memory_order_release);
      return true;
    };
    receive_all(pop, n, throughput, result, latencies);
    wait_child(child);
    if (!throughput) result.latency = summarise(latencies, "minimal_ring");
  }
  munmap(memory, sizeof(MinimalRing));
  return result;
}

// ---------------------------------------------------------------------------------------------
// iceoryx

#ifdef TELEASSIST_HAVE_ICEORYX
struct Roudi {
  pid_t pid = -1;
  bool ours = false;
};

Roudi start_roudi() {
  Roudi r;
  const char* argv[] = {"iox-roudi", nullptr};
  if (posix_spawnp(&r.pid, "iox-roudi", nullptr, nullptr, const_cast<char**>(argv), environ) != 0) {
    r.pid = -1;
    return r;
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  int status = 0;
  if (waitpid(r.pid, &status, WNOHANG) == r.pid) {
    r.pid = -1;  // exited at once: another RouDi is probably running; use it
    return r;
  }
  r.ours = true;
  return r;
}

// RouDi SIGTERMs the processes still registered with it when it shuts down; this one has
// deregistered (iox_runtime_shutdown) but RouDi may not have processed it yet.
void stop_roudi(Roudi& r) {
  if (!r.ours) return;
  struct sigaction ignore {};
  struct sigaction previous {};
  ignore.sa_handler = SIG_IGN;
  sigaction(SIGTERM, &ignore, &previous);
  kill(r.pid, SIGINT);
  wait_child(r.pid);
  sigaction(SIGTERM, &previous, nullptr);
}

// One publisher process for both phases (latency, then throughput): iceoryx's runtime is a
// per-process singleton that must not be inherited through fork(), so the child is forked before
// this process initialises its own.
RingResult bench_iceoryx(const Settings& s) {
  RingResult result;
  const std::uint64_t n_latency = s.records;
  const std::uint64_t n_total = s.records + s.throughput_records;
  const pid_t child = fork();
  if (child == 0) {
    iox_runtime_init("teleassist-bench-pub");
    iox_pub_options_t options;
    iox_pub_options_init(&options);
    options.historyCapacity = 0;
    options.subscriberTooSlowPolicy = ConsumerTooSlowPolicy_WAIT_FOR_CONSUMER;
    iox_pub_storage_t storage;
    iox_pub_t pub = iox_pub_init(&storage, "teleassist", "bench", "events", &options);
    while (!iox_pub_has_subscribers(pub)) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    send_paced(n_total, n_latency, s.gap_ns, [&](std::uint64_t i) {
      void* chunk = nullptr;
      while (iox_pub_loan_chunk(pub, &chunk, sizeof(FeatureEventRecord)) !=
             AllocationResult_SUCCESS) {
      }
      const FeatureEventRecord r = record(i);
      std::memcpy(chunk, &r, sizeof r);
      iox_pub_publish_chunk(pub, chunk);
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    iox_pub_deinit(pub);
    iox_runtime_shutdown();
    std::exit(0);  // not _exit: the runtime deregisters from RouDi in its static destructor
  }
  // The subscriber runs in a child too, so both clients have deregistered before RouDi stops
  // (RouDi SIGTERMs registered clients at shutdown and then leaves its segments behind).
  int results[2];
  if (pipe(results) != 0) std::exit(1);
  const pid_t subscriber = fork();
  if (subscriber == 0) {
    iox_runtime_init("teleassist-bench-sub");
    iox_sub_options_t options;
    iox_sub_options_init(&options);
    options.queueCapacity = 256;  // iceoryx's maximum
    options.queueFullPolicy = QueueFullPolicy_BLOCK_PRODUCER;
    iox_sub_storage_t storage;
    iox_sub_t sub = iox_sub_init(&storage, "teleassist", "bench", "events", &options);
    iox_sub_subscribe(sub);
    std::vector<std::int64_t> latencies;
    latencies.reserve(n_latency);
    std::uint64_t got = 0;
    std::int64_t first = 0;
    const std::int64_t deadline = monotonic_now_ns() + 120'000'000'000;
    while (got < n_total && monotonic_now_ns() < deadline) {
      const void* chunk = nullptr;
      if (iox_sub_take_chunk(sub, &chunk) != ChunkReceiveResult_SUCCESS) continue;
      const std::int64_t now = monotonic_now_ns();
      FeatureEventRecord r;
      std::memcpy(&r, chunk, sizeof r);
      iox_sub_release_chunk(sub, chunk);
      if (r.sequence < n_latency) {
        latencies.push_back(now - r.timestamp_ns);
      } else if (r.sequence == n_latency) {
        first = now;
      }
      result.lost += r.sequence - got;
      got = r.sequence + 1;
      if (got == n_total) {
        result.throughput_mps =
            static_cast<double>(s.throughput_records - 1) / static_cast<double>(now - first) * 1e3;
      }
    }
    result.lost += n_total - got;
    iox_sub_deinit(sub);
    iox_runtime_shutdown();
    result.latency = summarise(latencies, "iceoryx");
    if (write(results[1], &result, sizeof result) != static_cast<ssize_t>(sizeof result)) _exit(3);
    std::exit(0);
  }
  if (read(results[0], &result, sizeof result) != static_cast<ssize_t>(sizeof result)) {
    std::printf("iceoryx subscriber failed\n");
  }
  wait_child(subscriber);
  wait_child(child);
  close(results[0]);
  close(results[1]);
  return result;
}
#endif

// ---------------------------------------------------------------------------------------------
// Cyclone DDS ping-pong (plain C API, TaskLabel type, topics bench/ping and bench/pong)

struct DdsEndpoint {
  dds_entity_t participant, reader, writer, waitset, condition;
};

DdsEndpoint dds_endpoint(std::uint32_t domain, const char* in, const char* out) {
  DdsEndpoint e{};
  e.participant = dds_create_participant(domain, nullptr, nullptr);
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 1);
  const dds_entity_t t_in =
      dds_create_topic(e.participant, &teleassist_msgs_msg_dds__TaskLabel__desc, in, qos, nullptr);
  const dds_entity_t t_out =
      dds_create_topic(e.participant, &teleassist_msgs_msg_dds__TaskLabel__desc, out, qos, nullptr);
  e.reader = dds_create_reader(e.participant, t_in, qos, nullptr);
  e.writer = dds_create_writer(e.participant, t_out, qos, nullptr);
  dds_delete_qos(qos);
  e.waitset = dds_create_waitset(e.participant);
  e.condition = dds_create_readcondition(e.reader, DDS_ANY_STATE);
  dds_waitset_attach(e.waitset, e.condition, 0);
  return e;
}

void wait_matched(const DdsEndpoint& e) {
  for (;;) {
    dds_publication_matched_status_t p{};
    dds_subscription_matched_status_t s{};
    dds_get_publication_matched_status(e.writer, &p);
    dds_get_subscription_matched_status(e.reader, &s);
    if (p.current_count > 0 && s.current_count > 0) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

bool take_one(const DdsEndpoint& e, teleassist_msgs_msg_dds__TaskLabel_& sample) {
  void* ptr = &sample;
  dds_sample_info_t info;
  for (;;) {
    dds_waitset_wait(e.waitset, nullptr, 0, DDS_SECS(5));
    const dds_return_t n = dds_take(e.reader, &ptr, &info, 1, 1);
    if (n < 0) return false;
    if (n == 1 && info.valid_data) return true;
  }
}

Latency bench_dds(const Settings& s) {
  const std::uint32_t domain = 200 + static_cast<std::uint32_t>(getpid()) % 30;
  const auto profile = teleassist::ipc::dds::default_profile();
  const pid_t child = fork();
  if (child == 0) {
    teleassist::ipc::dds::Domain d(domain, profile);
    const DdsEndpoint echo = dds_endpoint(domain, "bench/ping", "bench/pong");
    wait_matched(echo);
    teleassist_msgs_msg_dds__TaskLabel_ sample{};
    for (std::uint64_t i = 0; i < s.dds_rounds; ++i) {
      if (!take_one(echo, sample)) _exit(2);
      dds_write(echo.writer, &sample);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    dds_delete(echo.participant);
    _exit(0);
  }
  std::vector<std::int64_t> rtt;
  {
    teleassist::ipc::dds::Domain d(domain, profile);
    const DdsEndpoint ping = dds_endpoint(domain, "bench/pong", "bench/ping");
    wait_matched(ping);
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    teleassist_msgs_msg_dds__TaskLabel_ sample{};
    for (std::uint64_t i = 0; i < s.dds_rounds; ++i) {
      sample.sequence_number = i;
      const std::int64_t t0 = monotonic_now_ns();
      dds_write(ping.writer, &sample);
      if (!take_one(ping, sample)) break;
      rtt.push_back(monotonic_now_ns() - t0);
    }
    dds_delete(ping.participant);
  }
  wait_child(child);
  return summarise(rtt, "dds_rtt");
}

void print_row(const char* what, const RingResult& r) {
  std::printf("%-28s %9.2f %9.2f %9.2f %12.2f %8llu\n", what, r.latency.p50_us, r.latency.p99_us,
              r.latency.max_us, r.throughput_mps, static_cast<unsigned long long>(r.lost));
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // rows appear as they are measured
  Settings s;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string key = argv[i];
    const auto value = std::strtoull(argv[i + 1], nullptr, 10);
    if (key == "--records") {
      s.records = value;
    } else if (key == "--throughput-records") {
      s.throughput_records = value;
    } else if (key == "--dds-rounds") {
      s.dds_rounds = value;
    } else if (key == "--gap-us") {
      s.gap_ns = static_cast<std::int64_t>(value) * 1000;
    } else if (key == "--samples") {
      g_samples_dir = argv[i + 1];
    } else {
      std::fprintf(stderr, "bench_ipc: unknown option %s\n", key.c_str());
      return 2;
    }
  }
  std::printf(
      "bench_ipc: %llu latency samples (sender gap %lld us), %llu throughput records, "
      "payload %zu bytes, two processes, receiver busy-polls\n",
      static_cast<unsigned long long>(s.records), static_cast<long long>(s.gap_ns / 1000),
      static_cast<unsigned long long>(s.throughput_records), sizeof(FeatureEventRecord));
  std::printf("%-28s %9s %9s %9s %12s %8s\n", "transport", "p50_us", "p99_us", "max_us",
              "Mrecords/s", "lost");
  print_row("teleassist shm ring", bench_ring(s));
  print_row("minimal SPSC ring", bench_minimal_ring(s));
#ifdef TELEASSIST_HAVE_ICEORYX
  Roudi roudi = start_roudi();
  if (roudi.pid < 0 && !roudi.ours) {
    std::printf("%-28s started no iox-roudi (already running?); using the running one\n",
                "iceoryx");
  }
  print_row("iceoryx (C binding)", bench_iceoryx(s));
  stop_roudi(roudi);
#else
  std::printf("%-28s not built: iceoryx_binding_c not found at configure time\n", "iceoryx");
#endif
  std::printf(
      "\nwaking the reader (sender gap %lld us, one event per gap; push = the sender's "
      "push_event with the wake-up)\n",
      static_cast<long long>(s.gap_ns / 1000));
  std::printf("%-28s %9s %9s %9s %12s %12s %8s\n", "reader wait", "p50_us", "p99_us", "max_us",
              "push_ns_mean", "push_ns_p99", "wakeups");
  for (const WaitMode mode :
       {WaitMode::sleep_500us, WaitMode::futex, WaitMode::spin_50us_then_futex}) {
    const WakeResult w = bench_wake(s, mode);
    std::printf("%-28s %9.2f %9.2f %9.2f %12.1f %12.1f %8llu%s\n", to_string(mode),
                w.latency.p50_us, w.latency.p99_us, w.latency.max_us, w.push_ns_mean, w.push_ns_p99,
                static_cast<unsigned long long>(w.wakeups),
                w.sender_fifo ? "" : "  (sender not SCHED_FIFO: not permitted)");
  }
  std::printf("\n");
  const Latency dds = bench_dds(s);
  std::printf("%-28s %9.2f %9.2f %9.2f   (round trip, %llu rounds, loopback profile)\n",
              "Cyclone DDS ping-pong RTT", dds.p50_us, dds.p99_us, dds.max_us,
              static_cast<unsigned long long>(s.dds_rounds));
  return 0;
}
