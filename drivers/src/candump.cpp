// candump -L log format: writer, reader, recorder.
#include "teleassist/drivers/candump.hpp"

#include <fmt/format.h>
#include <time.h>

#include <fstream>
#include <istream>
#include <ostream>

namespace teleassist::drivers {

namespace {

constexpr char kHex[] = "0123456789ABCDEF";
constexpr std::size_t kMaxInterface = 15;  // IFNAMSIZ - 1

int hex_value(char c) noexcept {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

bool fd_length_valid(std::size_t n) noexcept {
  return n <= 8 || n == 12 || n == 16 || n == 20 || n == 24 || n == 32 || n == 48 || n == 64;
}

// "'text'" cut to a readable length, for the "got" part of messages.
std::string shown(std::string_view text) {
  if (text.empty()) return "the end of the line";
  constexpr std::size_t kMax = 40;
  if (text.size() > kMax) return fmt::format("'{}…'", text.substr(0, kMax));
  return fmt::format("'{}'", text);
}

}  // namespace

std::size_t format_candump_line(const CanFrame& frame, std::int64_t timestamp_ns,
                                std::string_view interface, std::span<char> out) noexcept {
  if (interface.empty() || interface.size() > kMaxInterface || out.size() < kCandumpMaxLine) {
    return 0;
  }
  std::size_t n = 0;
  const auto put = [&](char c) { out[n++] = c; };
  const auto put_hex = [&](std::uint64_t v, int digits) {
    for (int d = digits - 1; d >= 0; --d) put(kHex[(v >> (4 * d)) & 0xF]);
  };
  const auto put_dec = [&](std::uint64_t v, int digits) {
    char tmp[20];
    int len = 0;
    do {
      tmp[len++] = static_cast<char>('0' + v % 10);
      v /= 10;
    } while (v != 0 && len < 20);
    for (int i = len; i < digits; ++i) put('0');
    while (len > 0) put(tmp[--len]);
  };
  std::int64_t sec = timestamp_ns / 1'000'000'000;
  std::int64_t rem = timestamp_ns % 1'000'000'000;
  if (rem < 0) {  // before the epoch of the clock: keep usec in [0, 1e6)
    rem += 1'000'000'000;
    --sec;
  }
  put('(');
  if (sec < 0) {
    put('-');
    sec = -sec;
  }
  put_dec(static_cast<std::uint64_t>(sec), 10);
  put('.');
  put_dec(static_cast<std::uint64_t>(rem / 1000), 6);
  put(')');
  put(' ');
  for (char c : interface) put(c);
  put(' ');
  if (frame.error()) {
    put_hex(frame.id & (kCanErrMask | kCanErrFlag), 8);
  } else if (frame.extended()) {
    put_hex(frame.id & kCanEffMask, 8);
  } else {
    put_hex(frame.id & kCanSffMask, 3);
  }
  put('#');
  const std::size_t max = frame.fd() ? kCanMaxFdData : kCanMaxClassicData;
  const std::size_t length = frame.length > max ? max : frame.length;
  if (frame.fd()) {
    put('#');
    put(kHex[frame.flags & (kCanFdBrs | kCanFdEsi)]);
  } else if (frame.remote()) {
    put('R');
    if (length > 0) put(kHex[length]);
    return n;
  }
  for (std::size_t i = 0; i < length; ++i) put_hex(frame.data[i], 2);
  return n;
}

std::string to_candump_line(const CanFrame& frame, std::int64_t timestamp_ns,
                            std::string_view interface) {
  char buffer[kCandumpMaxLine];
  const std::size_t n = format_candump_line(frame, timestamp_ns, interface, buffer);
  if (n == 0) {
    throw std::invalid_argument(fmt::format(
        "candump: interface name '{}' must have 1 to {} characters", interface, kMaxInterface));
  }
  return {buffer, n};
}

bool parse_candump_line(std::string_view line, CandumpRecord& out, std::string& expected) {
  const auto fail = [&](std::string_view what, std::string_view got) {
    expected = fmt::format("expected {}, got {}", what, shown(got));
    return false;
  };
  while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t')) {
    line.remove_suffix(1);
  }
  std::string_view rest = line;
  // (SECONDS.MICROSECONDS)
  if (rest.empty() || rest.front() != '(') {
    return fail("'(' starting a timestamp '(SECONDS.MICROSECONDS)'", rest);
  }
  rest.remove_prefix(1);
  std::size_t i = 0;
  std::int64_t sec = 0;
  while (i < rest.size() && rest[i] >= '0' && rest[i] <= '9') {
    sec = sec * 10 + (rest[i] - '0');
    // Nanoseconds in an int64 reach 9223372036 s (year 2262).
    if (sec > 9'000'000'000) return fail("at most 9000000000 seconds in the timestamp", rest);
    ++i;
  }
  if (i == 0) return fail("the seconds of the timestamp (decimal digits)", rest);
  rest.remove_prefix(i);
  if (rest.empty() || rest.front() != '.') return fail("'.' after the seconds", rest);
  rest.remove_prefix(1);
  std::int64_t usec = 0;
  for (i = 0; i < 6; ++i) {
    if (i >= rest.size() || rest[i] < '0' || rest[i] > '9') {
      return fail("6 digits of microseconds in the timestamp", rest);
    }
    usec = usec * 10 + (rest[i] - '0');
  }
  rest.remove_prefix(6);
  if (rest.empty() || rest.front() != ')') {
    return fail("')' closing the timestamp after 6 digits of microseconds", rest);
  }
  rest.remove_prefix(1);
  if (rest.empty() || rest.front() != ' ') return fail("' ' and an interface name", rest);
  rest.remove_prefix(1);
  // Interface.
  const std::size_t space = rest.find(' ');
  const std::string_view iface = rest.substr(0, space);
  if (iface.empty() || iface.size() > kMaxInterface) {
    return fail("an interface name of 1 to 15 characters", rest);
  }
  if (space == std::string_view::npos) return fail("' ' and a frame after the interface", {});
  rest.remove_prefix(space + 1);
  // Identifier.
  const std::size_t hash = rest.find('#');
  if (hash == std::string_view::npos) return fail("a frame 'ID#DATA' (no '#')", rest);
  const std::string_view id_text = rest.substr(0, hash);
  if (id_text.size() != 3 && id_text.size() != 8) {
    return fail("an identifier of 3 hex digits (11-bit) or 8 hex digits (29-bit or error frame)",
                id_text);
  }
  std::uint32_t id = 0;
  for (char c : id_text) {
    const int v = hex_value(c);
    if (v < 0) return fail("hex digits in the identifier", id_text);
    id = (id << 4) | static_cast<std::uint32_t>(v);
  }
  CanFrame frame;
  if (id_text.size() == 3) {
    if (id > kCanSffMask) return fail("an 11-bit identifier (at most 7FF)", id_text);
    frame.id = id;
  } else if ((id & kCanErrFlag) != 0) {
    if ((id & (kCanEffFlag | kCanRtrFlag)) != 0) {
      return fail("an error frame identifier 2xxxxxxx", id_text);
    }
    frame.id = id;
  } else {
    if (id > kCanEffMask) {
      return fail("a 29-bit identifier (at most 1FFFFFFF) or an error frame 2xxxxxxx", id_text);
    }
    frame.id = id | kCanEffFlag;
  }
  rest.remove_prefix(hash + 1);
  std::size_t max = kCanMaxClassicData;
  if (!rest.empty() && rest.front() == '#') {
    if (frame.error()) return fail("a classic error frame ('#', not '##')", rest);
    rest.remove_prefix(1);
    if (rest.empty() || hex_value(rest.front()) < 0) {
      return fail("one hex digit of CAN FD flags after '##'", rest);
    }
    const int flags = hex_value(rest.front());
    if ((flags & ~(kCanFdBrs | kCanFdEsi | kCanFdFdf)) != 0) {
      return fail("CAN FD flags 0-7 (BRS = 1, ESI = 2, FDF = 4)", rest.substr(0, 1));
    }
    // FDF only says "FD frame", which '##' already does.
    frame.flags = static_cast<std::uint8_t>(kCanFdFrame | (flags & (kCanFdBrs | kCanFdEsi)));
    rest.remove_prefix(1);
    max = kCanMaxFdData;
  } else if (!rest.empty() && (rest.front() == 'R' || rest.front() == 'r')) {
    if (frame.error()) return fail("data bytes in an error frame, not 'R'", rest);
    rest.remove_prefix(1);
    frame.id |= kCanRtrFlag;
    if (!rest.empty()) {
      const int dlc = hex_value(rest.front());
      if (rest.size() != 1 || dlc < 0 || dlc > 8) {
        return fail("nothing or one DLC digit 0-8 after 'R'", rest);
      }
      frame.length = static_cast<std::uint8_t>(dlc);
    }
    out.timestamp_ns = sec * 1'000'000'000 + usec * 1000;
    out.interface.assign(iface);
    frame.timestamp_ns = out.timestamp_ns;
    out.frame = frame;
    return true;
  }
  std::size_t n = 0;
  while (!rest.empty()) {
    if (rest.front() == '.') {  // can-utils allows '.' between bytes
      rest.remove_prefix(1);
      continue;
    }
    if (rest.front() == '_')
      return fail("data bytes (the len8_dlc '_' suffix is not supported)", rest);
    if (rest.front() == ' ') return fail("the end of the line after the data", rest);
    if (rest.size() < 2 || hex_value(rest[0]) < 0 || hex_value(rest[1]) < 0) {
      return fail("data as pairs of hex digits", rest);
    }
    if (n == max) {
      return fail(max == kCanMaxFdData ? "at most 64 data bytes (CAN FD)"
                                       : "at most 8 data bytes (classic CAN; '##' for CAN FD)",
                  rest);
    }
    frame.data[n++] = static_cast<std::uint8_t>(hex_value(rest[0]) * 16 + hex_value(rest[1]));
    rest.remove_prefix(2);
  }
  if (frame.fd() && !fd_length_valid(n)) {
    return fail("a CAN FD length (0-8, 12, 16, 20, 24, 32, 48 or 64 bytes)",
                fmt::format("{} bytes", n));
  }
  frame.length = static_cast<std::uint8_t>(n);
  out.timestamp_ns = sec * 1'000'000'000 + usec * 1000;
  out.interface.assign(iface);
  frame.timestamp_ns = out.timestamp_ns;
  out.frame = frame;
  return true;
}

CandumpError::CandumpError(const std::string& source, std::size_t line, const std::string& message)
    : std::runtime_error(fmt::format("{}:{}: {}", source, line, message)), line_(line) {}

CandumpReader::CandumpReader(std::istream& in, std::string source)
    : in_(&in), source_(std::move(source)) {}

bool CandumpReader::next(CandumpRecord& record) {
  while (std::getline(*in_, text_)) {
    ++line_;
    std::string_view view(text_);
    while (!view.empty() && (view.back() == '\r' || view.back() == ' ')) view.remove_suffix(1);
    if (view.empty()) continue;
    std::string expected;
    if (!parse_candump_line(view, record, expected)) throw CandumpError(source_, line_, expected);
    return true;
  }
  return false;
}

std::vector<CandumpRecord> read_candump_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error(fmt::format("{}: cannot open the candump log", file.string()));
  CandumpReader reader(in, file.string());
  std::vector<CandumpRecord> records;
  CandumpRecord r;
  while (reader.next(r)) records.push_back(r);
  return records;
}

std::int64_t realtime_offset_ns() noexcept {
  timespec ts{};
  ::clock_gettime(CLOCK_REALTIME, &ts);
  const std::int64_t real = static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
  return real - monotonic_now_ns();
}

CandumpWriter::CandumpWriter(std::ostream& out, std::int64_t offset_ns)
    : out_(&out), offset_ns_(offset_ns) {}

void CandumpWriter::write(const CanFrame& frame, std::int64_t timestamp_ns,
                          std::string_view interface) {
  *out_ << to_candump_line(frame, timestamp_ns + offset_ns_, interface) << '\n';
}

// ---------------------------------------------------------------------------------------------

CandumpRecorder::CandumpRecorder(std::string interface, std::size_t capacity)
    : interface_(std::move(interface)), ring_(capacity < 2 ? 2 : capacity) {
  if (interface_.empty() || interface_.size() > kMaxInterface) {
    throw std::invalid_argument(fmt::format(
        "candump: interface name '{}' must have 1 to {} characters", interface_, kMaxInterface));
  }
}

void CandumpRecorder::record(const CanFrame& frame, std::int64_t timestamp_ns) noexcept {
  const std::size_t head = head_.load(std::memory_order_relaxed);
  const std::size_t tail = tail_.load(std::memory_order_acquire);
  if (head - tail == ring_.size()) {
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  CanFrame& slot = ring_[head % ring_.size()];
  slot = frame;
  slot.timestamp_ns = timestamp_ns;
  head_.store(head + 1, std::memory_order_release);
}

std::size_t CandumpRecorder::drain(CanPort& listener, std::size_t max_frames) noexcept {
  std::size_t n = 0;
  CanFrame f;
  // Frames the port consumed itself (error frames) count against max_frames too.
  for (std::size_t taken = 0; taken < max_frames; ++taken) {
    const CanIo io = listener.receive(f);
    if (io == CanIo::consumed) continue;
    if (io != CanIo::ok) break;
    record(f, f.timestamp_ns);
    ++n;
  }
  return n;
}

std::size_t CandumpRecorder::flush(CandumpWriter& writer) {
  const std::size_t head = head_.load(std::memory_order_acquire);
  std::size_t tail = tail_.load(std::memory_order_relaxed);
  std::size_t n = 0;
  for (; tail != head; ++tail, ++n) {
    const CanFrame& f = ring_[tail % ring_.size()];
    writer.write(f, f.timestamp_ns, interface_);
  }
  tail_.store(tail, std::memory_order_release);
  return n;
}

CanIo CandumpTap::send(const CanFrame& frame) noexcept {
  const CanIo io = inner_->send(frame);
  if (io == CanIo::ok) recorder_->record(frame, clock_->now_ns());
  return io;
}

CanIo CandumpTap::receive(CanFrame& frame) noexcept {
  const CanIo io = inner_->receive(frame);
  if (io == CanIo::ok) recorder_->record(frame, frame.timestamp_ns);
  return io;
}

}  // namespace teleassist::drivers
