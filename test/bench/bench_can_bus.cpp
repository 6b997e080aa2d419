// Benchmark of the userspace CAN buses (reported, not asserted; DESIGN §11):
//  - shm: throughput between two processes (fork), bit-time budget off, frames/s;
//  - shm: one-way latency (sender's CLOCK_MONOTONIC stamp in the payload → receiver's clock at
//    receive(), both processes busy-polling), ping-pong so nothing queues; p50/p99/max;
//  - mem: single-thread VirtualCanBus send+receive throughput, for comparison.
// Usage: bench_can_bus [--frames N] [--pings N]
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "teleassist/drivers/can_clock.hpp"
#include "teleassist/drivers/shm_can_port.hpp"
#include "teleassist/drivers/virtual_can_bus.hpp"

namespace {

using namespace teleassist::drivers;

CanFrame stamped(std::uint32_t id, std::uint64_t value) {
  CanFrame f;
  f.id = id;
  f.length = 8;
  std::memcpy(f.data.data(), &value, 8);
  return f;
}

std::uint64_t value_of(const CanFrame& f) {
  std::uint64_t v = 0;
  std::memcpy(&v, f.data.data(), 8);
  return v;
}

ShmCanOptions options() {
  ShmCanOptions o;
  o.bus.budget_period_ns = 0;  // no bit-time budget: the transport's own limit
  o.ring_frames = 65536;
  o.bus.rx_queue_frames = 65536;
  return o;
}

constexpr std::uint32_t kData = 0x100;
constexpr std::uint32_t kAck = 0x200;
constexpr std::uint32_t kPing = 0x300;
constexpr std::uint32_t kPong = 0x301;
constexpr std::uint64_t kWindow = 16384;

// Child: counts data frames and acknowledges every kWindow/4, echoes pings, records one-way
// latencies of pings and writes p50/p99/max to `out_fd` at the end.
int child_main(const std::string& bus, std::uint64_t frames, std::uint64_t pings, int out_fd) {
  ShmCanPort port(bus, options());
  (void)port.send(stamped(kAck, 0));  // attached
  std::uint64_t got = 0;
  std::vector<std::int64_t> latency;
  latency.reserve(pings);
  CanFrame f;
  while (got < frames || latency.size() < pings) {
    if (port.receive(f) != CanIo::ok) continue;
    const std::int64_t now = monotonic_now_ns();
    if (f.id == kData) {
      if (value_of(f) != got) return 2;
      ++got;
      if (got % (kWindow / 4) == 0 || got == frames) {
        while (port.send(stamped(kAck, got)) != CanIo::ok) {
        }
      }
    } else if (f.id == kPing) {
      latency.push_back(now - static_cast<std::int64_t>(value_of(f)));
      while (port.send(stamped(kPong, 0)) != CanIo::ok) {
      }
    }
  }
  std::sort(latency.begin(), latency.end());
  std::int64_t result[3] = {0, 0, 0};
  if (!latency.empty()) {
    result[0] = latency[latency.size() / 2];
    result[1] = latency[latency.size() * 99 / 100];
    result[2] = latency.back();
  }
  if (::write(out_fd, result, sizeof(result)) != static_cast<ssize_t>(sizeof(result))) return 3;
  return port.counters().rx_dropped == 0 ? 0 : 4;
}

}  // namespace

int main(int argc, char** argv) {
  std::uint64_t frames = 2'000'000;
  std::uint64_t pings = 100'000;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (std::strcmp(argv[i], "--frames") == 0) frames = std::strtoull(argv[i + 1], nullptr, 10);
    if (std::strcmp(argv[i], "--pings") == 0) pings = std::strtoull(argv[i + 1], nullptr, 10);
  }
  const std::string bus = "teleassist-bench-" + std::to_string(::getpid());
  ShmCanPort::remove(bus);
  int pipe_fd[2];
  if (::pipe(pipe_fd) != 0) return 1;
  ShmCanPort port(bus, options());
  const pid_t child = ::fork();
  if (child == 0) {
    ::close(pipe_fd[0]);
    int rc = 1;
    try {
      rc = child_main(bus, frames, pings, pipe_fd[1]);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "child: %s\n", e.what());
    }
    ::_exit(rc);
  }
  ::close(pipe_fd[1]);
  CanFrame f;
  while (port.receive(f) != CanIo::ok || f.id != kAck) {
  }

  // Throughput: at most kWindow frames in flight (the receiver's queue bound).
  const auto t0 = std::chrono::steady_clock::now();
  std::uint64_t sent = 0;
  std::uint64_t acked = 0;
  while (acked < frames) {
    while (sent < frames && sent - acked < kWindow &&
           port.send(stamped(kData, sent)) == CanIo::ok) {
      ++sent;
    }
    if (port.receive(f) == CanIo::ok && f.id == kAck) acked = value_of(f);
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  // Latency: one ping at a time.
  for (std::uint64_t i = 0; i < pings; ++i) {
    while (port.send(stamped(kPing, static_cast<std::uint64_t>(monotonic_now_ns()))) != CanIo::ok) {
    }
    while (port.receive(f) != CanIo::ok || f.id != kPong) {
    }
  }
  std::int64_t result[3] = {0, 0, 0};
  const bool read_ok = ::read(pipe_fd[0], result, sizeof(result)) == sizeof(result);
  int status = 0;
  ::waitpid(child, &status, 0);
  ShmCanPort::remove(bus);

  // In-process bus, one thread: send one frame, receive it.
  VirtualCanBus mem("bench", {.budget_period_ns = 0});
  auto a = mem.open_port();
  auto b = mem.open_port();
  constexpr int kMem = 2'000'000;
  const auto m0 = std::chrono::steady_clock::now();
  for (int i = 0; i < kMem; ++i) {
    (void)a->send(stamped(kData, static_cast<std::uint64_t>(i)));
    (void)b->receive(f);
  }
  const double mem_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - m0).count();

  std::printf("shm: %llu frames between two processes in %.3f s: %.2f Mframes/s (budget off)\n",
              static_cast<unsigned long long>(frames), seconds,
              static_cast<double>(frames) / seconds / 1e6);
  std::printf("shm: one-way latency over %llu pings: p50 %.2f us, p99 %.2f us, max %.2f us\n",
              static_cast<unsigned long long>(pings), static_cast<double>(result[0]) / 1e3,
              static_cast<double>(result[1]) / 1e3, static_cast<double>(result[2]) / 1e3);
  std::printf("mem: %d send+receive in one thread: %.2f Mframes/s\n", kMem,
              static_cast<double>(kMem) / mem_s / 1e6);
  std::printf("child exit status %d%s\n", WIFEXITED(status) ? WEXITSTATUS(status) : -1,
              read_ok ? "" : " (no latency result)");
  return WIFEXITED(status) && WEXITSTATUS(status) == 0 && read_ok ? 0 : 1;
}
