// ShmCanPort (`shm:`): the userspace bus across processes, crashed endpoints, bad headers.
#include "teleassist/drivers/shm_can_port.hpp"

#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "alloc_counter.hpp"
#include "teleassist/drivers/can_error.hpp"
#include "teleassist/drivers/shm_can_layout.hpp"

namespace teleassist::drivers {
namespace {

using ::testing::HasSubstr;

constexpr std::int64_t kMs = 1'000'000;

// A bus name of its own per test, removed before and after.
class BusName {
 public:
  explicit BusName(std::string_view tag) : name_(fmt_name(tag)) { ShmCanPort::remove(name_); }
  ~BusName() { ShmCanPort::remove(name_); }
  BusName(const BusName&) = delete;
  BusName& operator=(const BusName&) = delete;
  [[nodiscard]] const std::string& str() const { return name_; }

 private:
  static std::string fmt_name(std::string_view tag) {
    return "teleassist-test-" + std::to_string(::getpid()) + "-" + std::string(tag);
  }
  std::string name_;
};

CanFrame counted(std::uint32_t id, std::uint32_t n) {
  CanFrame f;
  f.id = id;
  f.length = 8;  // 135 bits on the wire with worst-case stuffing
  std::memcpy(f.data.data(), &n, 4);
  return f;
}

std::uint32_t count_of(const CanFrame& f) {
  std::uint32_t n = 0;
  std::memcpy(&n, f.data.data(), 4);
  return n;
}

std::vector<std::uint32_t> drain_ids(CanPort& port) {
  std::vector<std::uint32_t> ids;
  CanFrame f;
  while (port.receive(f) == CanIo::ok) ids.push_back(f.id);
  return ids;
}

ShmCanOptions no_budget() {
  ShmCanOptions o;
  o.bus.budget_period_ns = 0;
  return o;
}

TEST(ShmCanPort, BroadcastsToTheOtherEndpoints) {
  BusName bus("broadcast");
  ShmCanPort a(bus.str());
  ShmCanPort b(bus.str());
  ShmCanPort c(bus.str());
  EXPECT_EQ(a.uri(), "shm:" + bus.str());
  EXPECT_NE(a.endpoint_index(), b.endpoint_index());
  ASSERT_EQ(a.send(counted(0x181, 1)), CanIo::ok);
  ASSERT_EQ(b.send(counted(0x182, 2)), CanIo::ok);
  EXPECT_EQ(drain_ids(a), (std::vector<std::uint32_t>{0x182}));
  EXPECT_EQ(drain_ids(b), (std::vector<std::uint32_t>{0x181}));
  EXPECT_EQ(drain_ids(c), (std::vector<std::uint32_t>{0x181, 0x182}));
  EXPECT_EQ(c.counters().rx_frames, 2u);
  EXPECT_EQ(a.endpoints().size(), 3u);
}

TEST(ShmCanPort, FiltersAndReceiveOwn) {
  BusName bus("filters");
  ShmCanOptions own;
  own.endpoint.receive_own = true;
  ShmCanPort a(bus.str(), own);
  ShmCanPort b(bus.str());
  ASSERT_TRUE(b.set_filters(std::array{CanFilter{0x080 | kCanInvFilter, kCanSffMask}}));
  for (std::uint32_t id : {0x080U, 0x081U}) ASSERT_EQ(a.send(counted(id, 0)), CanIo::ok);
  EXPECT_EQ(drain_ids(a), (std::vector<std::uint32_t>{0x080, 0x081}));
  EXPECT_EQ(drain_ids(b), (std::vector<std::uint32_t>{0x081}));
}

TEST(ShmCanPort, FullRxQueueDropsTheOldest) {
  BusName bus("rxdrop");
  ShmCanOptions o = no_budget();
  o.bus.rx_queue_frames = 8;
  ShmCanPort a(bus.str(), o);
  ShmCanPort b(bus.str(), o);
  for (std::uint32_t i = 0; i < 20; ++i) ASSERT_EQ(a.send(counted(0x100 + i, i)), CanIo::ok);
  const auto got = drain_ids(b);
  ASSERT_EQ(got.size(), 8u);
  EXPECT_EQ(got.front(), 0x100u + 12);
  EXPECT_EQ(b.counters().rx_dropped, 12u);
}

TEST(ShmCanPort, RingOverrunIsCounted) {
  BusName bus("overrun");
  ShmCanOptions o = no_budget();
  o.ring_frames = 16;
  o.bus.rx_queue_frames = 1024;  // larger than the ring: the ring bounds the queue
  ShmCanPort a(bus.str(), o);
  ShmCanPort b(bus.str(), o);
  for (std::uint32_t i = 0; i < 40; ++i) ASSERT_EQ(a.send(counted(0x100, i)), CanIo::ok);
  CanFrame f;
  ASSERT_EQ(b.receive(f), CanIo::ok);
  EXPECT_EQ(count_of(f), 24u);
  EXPECT_EQ(b.counters().rx_dropped, 24u);
  EXPECT_EQ(b.counters().rx_overruns, 24u);
}

TEST(ShmCanPort, BusStateAndErrorFramesReachEveryEndpoint) {
  BusName bus("state");
  ShmCanPort a(bus.str());
  ShmCanPort b(bus.str());
  a.set_bus_state(CanBusState::bus_off);
  EXPECT_EQ(b.send(counted(0x200, 0)), CanIo::bus_off);
  (void)drain_ids(b);
  (void)drain_ids(a);
  EXPECT_EQ(b.counters().bus_off_events, 1u);
  EXPECT_EQ(a.counters().bus_off_events, 1u);  // injected for everyone, the injector too
  a.set_bus_state(CanBusState::error_active);
  (void)drain_ids(b);
  EXPECT_EQ(b.state(), CanBusState::error_active);
  EXPECT_EQ(b.send(counted(0x200, 0)), CanIo::ok);
  a.inject_error_frame(
      make_can_error_frame(kCanErrCrtl | kCanErrCnt, kCanErrCrtlTxPassive, 130, 0));
  (void)drain_ids(b);
  EXPECT_EQ(b.state(), CanBusState::error_passive);
  EXPECT_EQ(b.counters().tx_error_count, 130);
}

TEST(ShmCanPort, BusOffDiscardsDelayedFrames) {
  BusName bus("flush");
  ManualCanClock clock(100 * kMs);
  ShmCanPort a(bus.str(), {}, clock);
  ShmCanPort b(bus.str(), {}, clock);
  for (int i = 0; i < 10; ++i)
    ASSERT_EQ(a.send(counted(0x300, static_cast<std::uint32_t>(i))), CanIo::ok);
  EXPECT_EQ(drain_ids(b).size(), 7u);  // 7 × 135 µs fit into the period
  a.set_bus_state(CanBusState::bus_off);
  clock.advance_ns(5 * kMs);
  EXPECT_TRUE(drain_ids(b).empty());  // the 3 delayed frames died with the bus-off
  EXPECT_EQ(b.state(), CanBusState::bus_off);
}

TEST(ShmCanPort, BudgetDelaysOverSubscriptionOnly) {
  BusName bus("budget");
  ManualCanClock clock(100 * kMs);
  ShmCanOptions o;
  o.bus.tx_queue_frames = 4;
  ShmCanPort a(bus.str(), o, clock);
  ShmCanPort b(bus.str(), o, clock);
  for (int cycle = 0; cycle < 20; ++cycle) {
    for (int i = 0; i < 7; ++i) ASSERT_EQ(a.send(counted(0x100, 0)), CanIo::ok);
    EXPECT_EQ(drain_ids(b).size(), 7u);
    clock.advance_ns(kMs);
  }
  EXPECT_EQ(a.counters().tx_delayed, 0u);
  EXPECT_EQ(a.wire_time_ns(), 20 * 7 * 135'000);
  // 12 at once: 7 now, 4 delayed, then busy.
  int ok = 0;
  while (a.send(counted(0x100, static_cast<std::uint32_t>(ok))) == CanIo::ok) ++ok;
  EXPECT_EQ(ok, 11);
  EXPECT_EQ(a.counters().tx_delayed, 4u);
  EXPECT_EQ(a.bus_tx_delayed(), 4u);
  EXPECT_EQ(a.counters().tx_busy, 1u);
  EXPECT_EQ(drain_ids(b).size(), 7u);
  clock.advance_ns(kMs);
  std::vector<std::uint32_t> order;
  CanFrame f;
  while (b.receive(f) == CanIo::ok) order.push_back(count_of(f));
  EXPECT_EQ(order, (std::vector<std::uint32_t>{7, 8, 9, 10}));
  EXPECT_EQ(f.timestamp_ns, clock.now_ns() - clock.now_ns() % kMs);
}

TEST(ShmCanPort, SeveralBusesAreIndependent) {
  BusName one("one");
  BusName two("two");
  ShmCanPort a1(one.str());
  ShmCanPort b1(one.str());
  ShmCanPort a2(two.str());
  ShmCanPort b2(two.str());
  ASSERT_EQ(a1.send(counted(0x001, 0)), CanIo::ok);
  ASSERT_EQ(a2.send(counted(0x002, 0)), CanIo::ok);
  EXPECT_EQ(drain_ids(b1), (std::vector<std::uint32_t>{0x001}));
  EXPECT_EQ(drain_ids(b2), (std::vector<std::uint32_t>{0x002}));
}

TEST(ShmCanPort, SendAndReceiveDoNotAllocate) {
  BusName bus("alloc");
  ShmCanPort a(bus.str(), no_budget());
  ShmCanPort b(bus.str(), no_budget());
  std::size_t got = 0;
  {
    test::AllocationCounter counter;
    for (std::uint32_t i = 0; i < 1000; ++i) {
      (void)a.send(counted(0x123, i));
      CanFrame f;
      while (b.receive(f) == CanIo::ok) ++got;
    }
    a.inject_error_frame(make_can_error_frame(kCanErrCrtl, kCanErrCrtlRxWarning));
    (void)drain_ids(b);
    EXPECT_EQ(counter.count(), 0u);
  }
  EXPECT_EQ(got, 1000u);
}

// Several senders at once (threads here, processes in production): each sender's frames
// arrive in order, none is lost while the ring holds them all (the MPMC path of the ring).
TEST(ShmCanPort, ConcurrentSendersKeepTheirOrder) {
  BusName bus("threads");
  constexpr std::uint32_t kSenders = 3;
  constexpr std::uint32_t kFrames = 4000;
  ShmCanOptions o = no_budget();
  o.ring_frames = 16384;
  o.bus.rx_queue_frames = 16384;
  ShmCanPort rx(bus.str(), o);
  std::vector<std::unique_ptr<ShmCanPort>> ports;
  for (std::uint32_t k = 0; k < kSenders; ++k) {
    ports.push_back(std::make_unique<ShmCanPort>(bus.str(), o));
  }
  std::vector<std::thread> threads;
  for (std::uint32_t k = 0; k < kSenders; ++k) {
    threads.emplace_back([&, k] {
      for (std::uint32_t i = 0; i < kFrames; ++i) {
        while (ports[k]->send(counted(0x100 + k, i)) != CanIo::ok) {
        }
      }
    });
  }
  std::array<std::uint32_t, kSenders> next{};
  std::uint32_t total = 0;
  bool in_order = true;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (total < kSenders * kFrames && std::chrono::steady_clock::now() < deadline) {
    CanFrame f;
    if (rx.receive(f) != CanIo::ok) continue;
    const std::uint32_t k = f.id - 0x100;
    ASSERT_LT(k, kSenders);
    in_order = in_order && count_of(f) == next[k];
    ++next[k];
    ++total;
  }
  for (auto& t : threads) t.join();
  EXPECT_TRUE(in_order);
  EXPECT_EQ(total, kSenders * kFrames);
  EXPECT_EQ(rx.counters().rx_dropped, 0u);
}

// Two processes, both sending 5000 frames at once and receiving the other's: order kept,
// nothing lost while the ring holds everything.
TEST(ShmCanPort, TwoProcessesExchangeThousandsOfFrames) {
  BusName bus("fork");
  constexpr std::uint32_t kFrames = 5000;
  ShmCanOptions o = no_budget();
  o.ring_frames = 16384;
  o.bus.rx_queue_frames = 16384;
  const auto run = [&](ShmCanPort& port, std::uint32_t my_id, std::uint32_t peer_id) -> int {
    std::uint32_t sent = 0;
    std::uint32_t next = 0;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (next < kFrames || sent < kFrames) {
      if (std::chrono::steady_clock::now() > deadline) return 3;
      if (sent < kFrames && port.send(counted(my_id, sent)) == CanIo::ok) ++sent;
      CanFrame f;
      while (port.receive(f) == CanIo::ok) {
        if (f.id != peer_id) return 4;
        if (count_of(f) != next) return 5;
        ++next;
      }
    }
    return port.counters().rx_dropped == 0 ? 0 : 6;
  };
  ShmCanPort parent(bus.str(), o);  // created before the fork: both see every frame
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    int rc = 7;
    try {
      ShmCanPort port(bus.str(), o);
      // Tell the parent we are attached, then go.
      (void)port.send(counted(0x7FF, 0));
      rc = run(port, 0x200, 0x100);
    } catch (...) {
      rc = 8;
    }
    ::_exit(rc);
  }
  CanFrame hello;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (parent.receive(hello) != CanIo::ok && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::yield();
  }
  EXPECT_EQ(hello.id, 0x7FFu);
  EXPECT_EQ(run(parent, 0x100, 0x200), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "child: 3 timeout, 4 wrong id, 5 order, 6 drops";
}

// A process that dies in the middle of writing a slot (the writing marker names it).
TEST(ShmCanPort, CrashedWriterIsSkippedAndItsEntryReused) {
  BusName bus("crash");
  ShmCanPort a(bus.str(), no_budget());
  ShmCanPort b(bus.str(), no_budget());
  std::size_t crashed_index = 0;
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    auto* port = new ShmCanPort(bus.str(), no_budget());  // never destroyed: a crash
    const int fd = ::shm_open(("/" + bus.str()).c_str(), O_RDWR, 0600);
    const std::size_t bytes = shm_can::segment_bytes(4096);
    void* map = ::mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    auto* header = static_cast<shm_can::Header*>(map);
    auto* slots =
        reinterpret_cast<shm_can::Slot*>(static_cast<char*>(map) + sizeof(shm_can::Header));
    const std::uint64_t s = header->head.fetch_add(1);
    slots[s & 4095].seq.store(
        shm_can::kWriting |
        (static_cast<std::uint64_t>(port->endpoint_index()) << shm_can::kWriterShift) | (s + 1));
    ::_exit(static_cast<int>(port->endpoint_index()));
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  crashed_index = static_cast<std::size_t>(WEXITSTATUS(status));
  bool seen_dead = false;
  for (const auto& e : a.endpoints()) {
    if (e.index == crashed_index) seen_dead = !e.alive;
  }
  EXPECT_TRUE(seen_dead);
  ASSERT_EQ(a.send(counted(0x100, 1)), CanIo::ok);
  EXPECT_EQ(drain_ids(b), (std::vector<std::uint32_t>{0x100}));
  EXPECT_EQ(b.counters().rx_dropped, 1u);  // the torn slot
  ShmCanPort c(bus.str(), no_budget());
  EXPECT_EQ(c.endpoint_index(), crashed_index);
}

// A reservation without a writing mark: skipped at once when no live endpoint is reserving
// (the reserver died between fetch_add and marking), waited for while one is (up to the stall
// timeout, for a writer that is stopped).
TEST(ShmCanPort, UnmarkedReservationsAreSkippedOrWaitedFor) {
  BusName bus("stall");
  ManualCanClock clock(0);
  ShmCanOptions o = no_budget();
  o.stall_timeout_ns = 10 * kMs;
  ShmCanPort a(bus.str(), o, clock);
  ShmCanPort b(bus.str(), o, clock);
  const int fd = ::shm_open(("/" + bus.str()).c_str(), O_RDWR, 0600);
  void* map = ::mmap(nullptr, sizeof(shm_can::Header), PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  ::close(fd);
  auto* header = static_cast<shm_can::Header*>(map);

  header->head.fetch_add(1);  // nobody is reserving: a dead reserver
  ASSERT_EQ(a.send(counted(0x100, 1)), CanIo::ok);
  CanFrame f;
  ASSERT_EQ(b.receive(f), CanIo::ok);
  EXPECT_EQ(f.id, 0x100u);
  EXPECT_EQ(b.counters().rx_dropped, 1u);

  header->endpoints[a.endpoint_index()].reserving.store(1);  // a live writer, not yet marked
  header->head.fetch_add(1);
  header->endpoints[a.endpoint_index()].reserving.store(0);
  header->endpoints[b.endpoint_index()].reserving.store(1);  // (any live reserver holds readers)
  ASSERT_EQ(a.send(counted(0x101, 2)), CanIo::ok);
  EXPECT_EQ(b.receive(f), CanIo::empty);
  clock.advance_ns(5 * kMs);
  EXPECT_EQ(b.receive(f), CanIo::empty);
  clock.advance_ns(6 * kMs);  // past the stall timeout
  ASSERT_EQ(b.receive(f), CanIo::ok);
  EXPECT_EQ(f.id, 0x101u);
  EXPECT_EQ(b.counters().rx_dropped, 2u);
  header->endpoints[b.endpoint_index()].reserving.store(0);
  ::munmap(map, sizeof(shm_can::Header));
}

void write_segment(const std::string& name, const void* bytes, std::size_t size) {
  const int fd = ::shm_open(("/" + name).c_str(), O_RDWR | O_CREAT | O_TRUNC, 0600);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::write(fd, bytes, size), static_cast<ssize_t>(size));
  ::close(fd);
}

std::string open_error(const std::string& name, const ShmCanOptions& o = {}) {
  try {
    ShmCanPort port(name, o);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "opened without error";
}

TEST(ShmCanPort, BadHeadersAreNamed) {
  BusName bus("header");
  // A valid header to damage, taken from a real segment.
  std::vector<unsigned char> good(shm_can::segment_bytes(4096));
  {
    ShmCanPort port(bus.str());
    const int fd = ::shm_open(("/" + bus.str()).c_str(), O_RDONLY, 0600);
    ASSERT_EQ(::read(fd, good.data(), good.size()), static_cast<ssize_t>(good.size()));
    ::close(fd);
  }
  const std::string uri = "shm:" + bus.str();
  const auto damaged = [&](auto mutate) {
    // A copy aligned like the mapping (Header is alignas(64); UBSan checks the reference).
    std::vector<unsigned char> storage(good.size() + alignof(shm_can::Header));
    void* at = storage.data();
    std::size_t space = storage.size();
    unsigned char* copy =
        static_cast<unsigned char*>(std::align(alignof(shm_can::Header), good.size(), at, space));
    std::memcpy(copy, good.data(), good.size());
    mutate(*reinterpret_cast<shm_can::Header*>(copy));
    ShmCanPort::remove(bus.str());
    write_segment(bus.str(), copy, good.size());
    return open_error(bus.str());
  };
  EXPECT_THAT(damaged([](shm_can::Header& h) { h.magic.store(0x1234); }),
              HasSubstr(uri + ": bad shared-memory header: magic is 0x0000000000001234, expected"));
  EXPECT_THAT(damaged([](shm_can::Header& h) { h.abi_version = 99; }),
              HasSubstr("abi_version is 99, expected 2"));
  EXPECT_THAT(damaged([](shm_can::Header& h) { h.slot_bytes = 3; }), HasSubstr("slot_bytes is 3"));
  EXPECT_THAT(damaged([](shm_can::Header& h) { h.capacity = 1000; }),
              HasSubstr("capacity is 1000, expected a power of two"));
  EXPECT_THAT(damaged([](shm_can::Header& h) { h.capacity = 8192; }), HasSubstr("segment size is"));
  EXPECT_THAT(damaged([](shm_can::Header& h) { h.max_endpoints = 4; }),
              HasSubstr("max_endpoints is 4"));
  EXPECT_THAT(damaged([](shm_can::Header& h) { h.bitrate_bps = 0; }),
              HasSubstr("bitrate_bps is 0"));
  EXPECT_THAT(damaged([](shm_can::Header& h) { h.state.store(9); }), HasSubstr("state is 9"));
  ShmCanPort::remove(bus.str());
  write_segment(bus.str(), good.data(), 100);
  EXPECT_THAT(open_error(bus.str()), HasSubstr("segment size is 100 bytes"));
}

TEST(ShmCanPort, MismatchedOptionsAndBadNamesAreErrors) {
  BusName bus("mismatch");
  ShmCanPort first(bus.str());
  ShmCanOptions slow;
  slow.bus.bitrate_bps = 500'000;
  EXPECT_THAT(open_error(bus.str(), slow),
              HasSubstr("the bus exists with bitrate_bps = 1000000, this endpoint is configured "
                        "with 500000"));
  EXPECT_THAT(open_error(""), HasSubstr("shm:: bad shared-memory bus name"));
  EXPECT_THAT(open_error("a/b"), HasSubstr("shm:a/b: bad shared-memory bus name"));
  ShmCanOptions odd;
  odd.ring_frames = 1000;
  EXPECT_THAT(open_error(bus.str() + "x", odd), HasSubstr("ring_frames is 1000"));
}

TEST(ShmCanPort, FullEndpointTableIsAnError) {
  BusName bus("full");
  std::vector<std::unique_ptr<ShmCanPort>> ports;
  for (std::size_t i = 0; i < ShmCanPort::kMaxEndpoints; ++i) {
    ports.push_back(std::make_unique<ShmCanPort>(bus.str()));
  }
  EXPECT_THAT(open_error(bus.str()), HasSubstr("all 32 endpoints of the bus are in use"));
  ports.pop_back();
  EXPECT_NO_THROW(ShmCanPort again(bus.str()));
}

TEST(ShmCanPort, SegmentIsPrivateToTheUser) {
  BusName bus("mode");
  ShmCanPort port(bus.str());
  struct stat st {};
  ASSERT_EQ(::stat(("/dev/shm/" + bus.str()).c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
}

// ---- Broken or hostile peers (docs/can.md "Shared-memory buses and other local users") --------

// Maps a bus segment raw, as another process would (to damage or inspect it).
class RawBus {
 public:
  explicit RawBus(const std::string& name, std::size_t ring = 4096)
      : bytes_(shm_can::segment_bytes(ring)) {
    fd_ = ::shm_open(("/" + name).c_str(), O_RDWR, 0600);
    map_ = ::mmap(nullptr, bytes_, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, 0);
  }
  ~RawBus() {
    ::munmap(map_, bytes_);
    ::close(fd_);
  }
  RawBus(const RawBus&) = delete;
  RawBus& operator=(const RawBus&) = delete;
  shm_can::Header& header() { return *static_cast<shm_can::Header*>(map_); }
  shm_can::Slot& slot(std::size_t i) {
    return reinterpret_cast<shm_can::Slot*>(static_cast<char*>(map_) + sizeof(shm_can::Header))[i];
  }
  [[nodiscard]] int fd() const { return fd_; }

 private:
  std::size_t bytes_;
  int fd_ = -1;
  void* map_ = nullptr;
};

// Endpoints that crashed long ago and whose PIDs now belong to live processes (PID 1 here:
// kill(1, 0) says alive, or EPERM, which counted as alive): a PID test took the whole table for
// live. Their locks are free, so a new endpoint attaches.
TEST(ShmCanPort, EntriesLeftWithReusedPidsDoNotFillTheTable) {
  BusName bus("reused");
  std::optional<ShmCanPort> first(std::in_place, bus.str(), no_budget());
  {
    RawBus raw(bus.str());
    for (auto& e : raw.header().endpoints) e.pid.store(1);
  }
  first.reset();
  {
    RawBus raw(bus.str());
    for (auto& e : raw.header().endpoints) e.pid.store(1);  // the detach cleared one
  }
  std::optional<ShmCanPort> next;
  EXPECT_NO_THROW(next.emplace(bus.str(), no_budget()));
}

// A dead writer's half-written slot whose table entry a live process has taken over since: the
// generation in the mark tells the two apart, so the reader skips the slot at once instead of
// waiting for the new (innocent) owner of the entry until the stall timeout.
TEST(ShmCanPort, AHalfWrittenSlotOfADeadWriterIsNotBlamedOnTheEntrysNewOwner) {
  BusName bus("generation");
  ManualCanClock clock(0);
  ShmCanOptions o = no_budget();
  o.stall_timeout_ns = 1000 * kMs;
  ShmCanPort reader(bus.str(), o, clock);
  ShmCanPort sender(bus.str(), o, clock);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    auto* port = new ShmCanPort(bus.str(), o, clock);  // never destroyed: a crash
    RawBus raw(bus.str());
    const auto index = static_cast<std::uint64_t>(port->endpoint_index());
    const std::uint64_t generation =
        raw.header().endpoints[index].generation.load() & shm_can::kGenerationMask;
    const std::uint64_t s = raw.header().head.fetch_add(1);
    raw.slot(s & 4095).seq.store(shm_can::kWriting | (generation << shm_can::kGenerationShift) |
                                 (index << shm_can::kWriterShift) | (s + 1));
    ::_exit(static_cast<int>(index));
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  const auto crashed = static_cast<std::size_t>(WEXITSTATUS(status));
  ShmCanPort successor(bus.str(), o, clock);  // takes the dead writer's entry
  ASSERT_EQ(successor.endpoint_index(), crashed);
  ASSERT_EQ(sender.send(counted(0x123, 1)), CanIo::ok);
  CanFrame f;
  ASSERT_EQ(reader.receive(f), CanIo::ok);  // no stall: the torn slot is skipped at once
  EXPECT_EQ(f.id, 0x123u);
  EXPECT_EQ(reader.counters().rx_dropped, 1u);
}

// A sender that reserved frame s and then stalled for a whole lap (the ring moved on by its
// capacity) must not overwrite the newer frame now in its slot. Simulated by winding `head` back
// a lap, as if the sender's fetch_add had happened a lap ago.
TEST(ShmCanPort, ASenderLappedWhileStalledAbandonsItsFrame) {
  BusName bus("lapped");
  ShmCanOptions o = no_budget();
  o.ring_frames = 4;
  ShmCanPort stalled(bus.str(), o);
  ShmCanPort other(bus.str(), o);
  for (std::uint32_t n = 0; n < 8; ++n) ASSERT_EQ(other.send(counted(0x200 + n, n)), CanIo::ok);
  RawBus raw(bus.str(), 4);
  const std::uint64_t newer = raw.slot(0).seq.load();
  ASSERT_EQ(newer, 5U);            // frame 4 of `other`
  raw.header().head.fetch_sub(8);  // `stalled` reserved frame 0 two laps ago
  EXPECT_EQ(stalled.send(counted(0x666, 99)), CanIo::busy);
  EXPECT_EQ(stalled.tx_lapped(), 1U);
  EXPECT_EQ(raw.slot(0).seq.load(), newer);  // the newer frame is intact
  CanFrame kept;
  std::uint64_t words[shm_can::kFrameWords];
  for (std::size_t i = 0; i < shm_can::kFrameWords; ++i) words[i] = raw.slot(0).words[i].load();
  std::memcpy(&kept, words, sizeof(kept));
  EXPECT_EQ(kept.id, 0x204u);
  raw.header().head.fetch_add(8);
}

// Another local user pre-creates the bus name with mode 0666 (to inject TPDOs): refused, naming
// the owner and the mode.
TEST(ShmCanPort, ASegmentOthersMayOpenIsRefused) {
  BusName bus("hostile");
  { ShmCanPort creator(bus.str()); }  // a valid segment...
  {
    RawBus raw(bus.str());
    ASSERT_EQ(::fchmod(raw.fd(), 0666), 0);  // ...that everyone may write
  }
  EXPECT_THAT(open_error(bus.str()),
              HasSubstr("with mode 0666; expected uid " + std::to_string(::geteuid())));
  {
    RawBus raw(bus.str());
    ASSERT_EQ(::fchmod(raw.fd(), 0640), 0);
  }
  EXPECT_THAT(open_error(bus.str()), HasSubstr("mode 0640"));
  if (::geteuid() == 0) {  // only root can give the segment to another user
    RawBus raw(bus.str());
    ASSERT_EQ(::fchmod(raw.fd(), 0600), 0);
    ASSERT_EQ(::fchown(raw.fd(), 65534, 65534), 0);
    EXPECT_THAT(open_error(bus.str()), HasSubstr("owned by uid 65534"));
  }
}

// Another process truncates the bus segment under an attached endpoint: the SIGBUS is absorbed
// (in a child, so a failure kills only the child).
TEST(ShmCanPort, ATruncatedSegmentDoesNotKillTheEndpoint) {
  BusName bus("truncated");
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ShmCanPort a(bus.str(), no_budget());
    ShmCanPort b(bus.str(), no_budget());
    {
      RawBus raw(bus.str());
      if (::ftruncate(raw.fd(), 4096) != 0) ::_exit(3);
    }
    CanFrame f;
    for (std::uint32_t n = 0; n < 100; ++n) {
      (void)a.send(counted(0x300, n));
      (void)b.receive(f);
    }
    ::_exit(a.segment_faults() + b.segment_faults() > 0 ? 0 : 2);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
      << (WIFSIGNALED(status) ? "killed by signal " + std::to_string(WTERMSIG(status))
                              : "exit " + std::to_string(WEXITSTATUS(status)));
}

}  // namespace
}  // namespace teleassist::drivers
