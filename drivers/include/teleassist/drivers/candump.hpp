#pragma once
// candump log files (`candump -L` format) [DESIGN §5, §8]: recording and replaying bus traffic
// so that captures interoperate with can-utils (candump, canplayer, log2asc, cansniffer).
//
//   (1436509052.249713) can0 123#DEADBEEF       classic, 11-bit identifier (3 hex digits)
//   (1436509052.249713) can0 12345678#00        29-bit identifier (8 hex digits)
//   (1436509052.249713) can0 123#R  123#R4      remote frame, optional DLC
//   (1436509052.249713) can0 123##1DEADBEEF     CAN FD: '##', one hex digit of flags (BRS=1,
//                                               ESI=2), data
//   (1436509052.249713) can0 20000040#0000000000000000   error frame (CAN_ERR_FLAG in the ID)
//
// Timestamps: the project's frames carry CLOCK_MONOTONIC nanoseconds; a writer adds its
// `offset_ns` (0 by default, or realtime_offset_ns() for wall-clock logs like candump's) and
// truncates to microseconds; the reader returns the microseconds as nanoseconds.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "teleassist/drivers/can_clock.hpp"
#include "teleassist/drivers/can_frame.hpp"
#include "teleassist/drivers/can_port.hpp"

namespace teleassist::drivers {

struct CandumpRecord {
  std::int64_t timestamp_ns = 0;
  std::string interface;
  CanFrame frame;  // frame.timestamp_ns == timestamp_ns
};

// Longest line format_candump_line() writes (FD frame, 15-character interface name).
inline constexpr std::size_t kCandumpMaxLine = 200;

// RT-safe. Writes one line (no newline) into `out`; returns its length, 0 when `out` is too
// small or the interface name is empty or longer than 15 characters.
std::size_t format_candump_line(const CanFrame& frame, std::int64_t timestamp_ns,
                                std::string_view interface, std::span<char> out) noexcept;
[[nodiscard]] std::string to_candump_line(const CanFrame& frame, std::int64_t timestamp_ns,
                                          std::string_view interface);

// A malformed line: what() is "SOURCE:LINE: expected …, got …".
class CandumpError : public std::runtime_error {
 public:
  CandumpError(const std::string& source, std::size_t line, const std::string& message);
  [[nodiscard]] std::size_t line() const noexcept { return line_; }

 private:
  std::size_t line_;
};

// Parses one line. On failure returns false and sets `expected` to "expected …, got …".
bool parse_candump_line(std::string_view line, CandumpRecord& out, std::string& expected);

// Reads a log line by line; empty lines are skipped, anything else malformed throws.
class CandumpReader {
 public:
  CandumpReader(std::istream& in, std::string source);
  // False at the end of the input.
  bool next(CandumpRecord& record);
  [[nodiscard]] std::size_t line() const noexcept { return line_; }

 private:
  std::istream* in_;
  std::string source_;
  std::size_t line_ = 0;
  std::string text_;
};

// Every record of a file; throws CandumpError (malformed) or std::runtime_error (unreadable).
[[nodiscard]] std::vector<CandumpRecord> read_candump_file(const std::filesystem::path& file);

// CLOCK_REALTIME − CLOCK_MONOTONIC now: add to monotonic stamps for wall-clock logs.
[[nodiscard]] std::int64_t realtime_offset_ns() noexcept;

class CandumpWriter {
 public:
  explicit CandumpWriter(std::ostream& out, std::int64_t offset_ns = 0);
  void write(const CanFrame& frame, std::int64_t timestamp_ns, std::string_view interface);
  void write(const CandumpRecord& record) {
    write(record.frame, record.timestamp_ns, record.interface);
  }

 private:
  std::ostream* out_;
  std::int64_t offset_ns_;
};

// Records the traffic of one bus for a candump log without disturbing the RT loop: record()
// and drain() are RT-safe (a preallocated single-producer/single-consumer ring; a full ring
// drops and counts), flush() writes the recorded lines from another thread (or the same one,
// outside the cycle).
class CandumpRecorder {
 public:
  // Non-RT. `interface` names the bus in the log (1–15 characters, like can0).
  CandumpRecorder(std::string interface, std::size_t capacity = 65536);
  // RT-safe. One frame (data, remote or error frame) at `timestamp_ns`.
  void record(const CanFrame& frame, std::int64_t timestamp_ns) noexcept;
  // RT-safe. Receives everything pending on a listening port (a tap endpoint on the bus, like
  // candump on an interface) and records it with its RX timestamp; returns the frame count.
  std::size_t drain(CanPort& listener, std::size_t max_frames = 4096) noexcept;
  // Non-RT. Writes and removes what was recorded so far; returns the line count.
  std::size_t flush(CandumpWriter& writer);
  [[nodiscard]] std::uint64_t dropped() const noexcept {
    return dropped_.load(std::memory_order_relaxed);
  }
  [[nodiscard]] const std::string& interface() const noexcept { return interface_; }

 private:
  std::string interface_;
  std::vector<CanFrame> ring_;
  alignas(64) std::atomic<std::size_t> head_{0};  // written by record()
  alignas(64) std::atomic<std::size_t> tail_{0};  // written by flush()
  std::atomic<std::uint64_t> dropped_{0};
};

// A CanPort decorator that records every frame sent and received through it.
class CandumpTap final : public CanPort {
 public:
  CandumpTap(CanPort& inner, CandumpRecorder& recorder, CanClock& clock = monotonic_can_clock())
      : inner_(&inner), recorder_(&recorder), clock_(&clock) {}
  CanIo send(const CanFrame& frame) noexcept override;
  CanIo receive(CanFrame& frame) noexcept override;
  [[nodiscard]] CanBusState state() const noexcept override { return inner_->state(); }
  [[nodiscard]] CanPortCounters counters() const noexcept override { return inner_->counters(); }
  [[nodiscard]] bool fd_enabled() const noexcept override { return inner_->fd_enabled(); }
  [[nodiscard]] std::string_view uri() const noexcept override { return inner_->uri(); }
  bool set_filters(std::span<const CanFilter> filters,
                   std::uint32_t error_mask = kCanErrAllClasses) override {
    return inner_->set_filters(filters, error_mask);
  }

 private:
  CanPort* inner_;
  CandumpRecorder* recorder_;
  CanClock* clock_;
};

}  // namespace teleassist::drivers
