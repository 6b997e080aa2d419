// candump -L logs: writer, reader (every malformed-line path), recorder, can-utils interop.
#include "teleassist/drivers/candump.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "alloc_counter.hpp"
#include "teleassist/drivers/can_error.hpp"
#include "teleassist/drivers/virtual_can_bus.hpp"

namespace teleassist::drivers {
namespace {

using ::testing::HasSubstr;

CanFrame data_frame(std::uint32_t id, std::initializer_list<std::uint8_t> bytes,
                    std::uint8_t flags = 0) {
  CanFrame f;
  f.id = id;
  f.flags = flags;
  for (auto b : bytes) f.data[f.length++] = b;
  return f;
}

constexpr std::int64_t kStamp = 1436509052'249713'000;

TEST(Candump, WritesTheCanUtilsFormat) {
  EXPECT_EQ(to_candump_line(data_frame(0x123, {0xDE, 0xAD, 0xBE, 0xEF}), kStamp, "can0"),
            "(1436509052.249713) can0 123#DEADBEEF");
  EXPECT_EQ(to_candump_line(data_frame(kCanEffFlag | 0x12345, {0x00}), kStamp, "can1"),
            "(1436509052.249713) can1 00012345#00");
  CanFrame remote = data_frame(0x7FF | kCanRtrFlag, {});
  EXPECT_EQ(to_candump_line(remote, kStamp, "can0"), "(1436509052.249713) can0 7FF#R");
  remote.length = 4;
  EXPECT_EQ(to_candump_line(remote, kStamp, "can0"), "(1436509052.249713) can0 7FF#R4");
  EXPECT_EQ(to_candump_line(data_frame(0x123, {1, 2}, kCanFdFrame | kCanFdBrs), kStamp, "can0"),
            "(1436509052.249713) can0 123##10102");
  EXPECT_EQ(to_candump_line(make_can_error_frame(kCanErrBusOff), kStamp, "can0"),
            "(1436509052.249713) can0 20000040#0000000000000000");
  EXPECT_EQ(to_candump_line(data_frame(0x001, {}), 12'000, "vcan0"),
            "(0000000000.000012) vcan0 001#");
  EXPECT_THROW((void)to_candump_line(data_frame(1, {}), 0, ""), std::invalid_argument);
  EXPECT_THROW((void)to_candump_line(data_frame(1, {}), 0, "an-interface-name"),
               std::invalid_argument);
}

TEST(Candump, RoundTripsEveryKindOfFrame) {
  std::vector<CanFrame> frames = {
      data_frame(0x000, {}),
      data_frame(0x185, {1, 2, 3, 4, 5, 6, 7, 8}),
      data_frame(kCanEffFlag | 0x1FFFFFFF, {0xFF}),
      data_frame(0x123 | kCanRtrFlag, {}),
      data_frame(kCanEffFlag | kCanRtrFlag | 0x100, {}),
      make_can_error_frame(kCanErrCrtl | kCanErrCnt, kCanErrCrtlRxPassive, 130, 7),
  };
  CanFrame fd = data_frame(0x321, {}, kCanFdFrame | kCanFdBrs | kCanFdEsi);
  fd.length = 64;
  for (std::uint8_t i = 0; i < 64; ++i) fd.data[i] = i;
  frames.push_back(fd);
  std::ostringstream out;
  CandumpWriter writer(out);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    writer.write(frames[i], kStamp + static_cast<std::int64_t>(i) * 1000, "can3");
  }
  std::istringstream in(out.str());
  CandumpReader reader(in, "round.log");
  CandumpRecord r;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    ASSERT_TRUE(reader.next(r)) << i;
    EXPECT_EQ(r.interface, "can3");
    EXPECT_EQ(r.timestamp_ns, kStamp + static_cast<std::int64_t>(i) * 1000);
    EXPECT_EQ(r.frame.id, frames[i].id) << i;
    EXPECT_EQ(r.frame.length, frames[i].length) << i;
    EXPECT_EQ(r.frame.flags, frames[i].flags) << i;
    EXPECT_EQ(r.frame.payload().size(), frames[i].length);
    for (std::size_t k = 0; k < frames[i].length; ++k)
      EXPECT_EQ(r.frame.data[k], frames[i].data[k]);
  }
  EXPECT_FALSE(reader.next(r));
}

TEST(Candump, ReaderAcceptsCanUtilsVariants) {
  CandumpRecord r;
  std::string why;
  ASSERT_TRUE(parse_candump_line("(1.000001) can0 123#de.ad.be.ef\r", r, why)) << why;
  EXPECT_EQ(r.frame.length, 4);
  EXPECT_EQ(r.frame.data[0], 0xDE);
  EXPECT_EQ(r.timestamp_ns, 1'000'001'000);
  ASSERT_TRUE(parse_candump_line("(1.000001) can0 123#r", r, why)) << why;
  EXPECT_TRUE(r.frame.remote());
  std::istringstream in("\n(1.000001) can0 123#\n\n(2.000000) can0 124#01\n");
  CandumpReader reader(in, "x.log");
  ASSERT_TRUE(reader.next(r));
  ASSERT_TRUE(reader.next(r));
  EXPECT_EQ(r.frame.id, 0x124u);
  EXPECT_EQ(reader.line(), 4u);
}

// Issue 16 item 11: Linux 6.x sets CANFD_FDF (0x04) on every received FD frame, so candump -L
// of a real FD bus writes "##5" (FDF | BRS) or "##4"; such logs parse.
TEST(Candump, ReaderAcceptsTheFdfFlagOfLinux6Logs) {
  CandumpRecord r;
  std::string why;
  ASSERT_TRUE(parse_candump_line("(1.000001) can0 123##5112233445566778899AABBCC", r, why)) << why;
  EXPECT_TRUE(r.frame.fd());
  EXPECT_EQ(r.frame.length, 12);
  EXPECT_EQ(r.frame.flags & kCanFdBrs, kCanFdBrs);
  ASSERT_TRUE(parse_candump_line("(1.000001) can0 123##4AA", r, why)) << why;
  EXPECT_TRUE(r.frame.fd());
  EXPECT_EQ(r.frame.flags & (kCanFdBrs | kCanFdEsi), 0);
  ASSERT_TRUE(parse_candump_line("(1.000001) can0 123##7AA", r, why)) << why;
  EXPECT_EQ(r.frame.flags & (kCanFdBrs | kCanFdEsi), kCanFdBrs | kCanFdEsi);
  EXPECT_FALSE(parse_candump_line("(1.000001) can0 123##8AA", r, why));
  EXPECT_THAT(why, HasSubstr("CAN FD flags 0-7"));
}

struct Malformed {
  const char* line;
  const char* message;
};

class CandumpMalformed : public ::testing::TestWithParam<Malformed> {};

TEST_P(CandumpMalformed, IsReportedWithLineNumberAndExpectation) {
  std::istringstream in(std::string("(1.000000) can0 123#00\n") + GetParam().line + "\n");
  CandumpReader reader(in, "bad.log");
  CandumpRecord r;
  ASSERT_TRUE(reader.next(r));
  try {
    (void)reader.next(r);
    ADD_FAILURE() << "accepted: " << GetParam().line;
  } catch (const CandumpError& e) {
    EXPECT_EQ(e.line(), 2u);
    EXPECT_THAT(e.what(), HasSubstr(std::string("bad.log:2: ") + GetParam().message));
  }
}

INSTANTIATE_TEST_SUITE_P(
    EveryPath, CandumpMalformed,
    ::testing::Values(
        Malformed{"1.000000) can0 123#00", "expected '(' starting a timestamp"},
        Malformed{"(x.000000) can0 123#00", "expected the seconds of the timestamp"},
        Malformed{"(1234567890123.000000) can0 123#00",
                  "expected at most 9000000000 seconds in the timestamp"},
        Malformed{"(1,000000) can0 123#00", "expected '.' after the seconds, got ',000000)"},
        Malformed{"(1.00000) can0 123#00", "expected 6 digits of microseconds"},
        Malformed{"(1.0000001) can0 123#00", "expected ')' closing the timestamp"},
        Malformed{"(1.000000)can0 123#00", "expected ' ' and an interface name"},
        Malformed{"(1.000000)  123#00", "expected an interface name of 1 to 15 characters"},
        Malformed{"(1.000000) can0", "expected ' ' and a frame after the interface, got the end"},
        Malformed{"(1.000000) can0 12300", "expected a frame 'ID#DATA' (no '#'), got '12300'"},
        Malformed{"(1.000000) can0 1234#00", "expected an identifier of 3 hex digits"},
        Malformed{"(1.000000) can0 12G#00", "expected hex digits in the identifier, got '12G'"},
        Malformed{"(1.000000) can0 800#00", "expected an 11-bit identifier (at most 7FF)"},
        Malformed{"(1.000000) can0 80000001#00", "expected a 29-bit identifier"},
        Malformed{"(1.000000) can0 60000001#00", "expected an error frame identifier"},
        Malformed{"(1.000000) can0 20000040##0", "expected a classic error frame"},
        Malformed{"(1.000000) can0 20000040#R", "expected data bytes in an error frame"},
        Malformed{"(1.000000) can0 123##", "expected one hex digit of CAN FD flags"},
        Malformed{"(1.000000) can0 123##800", "expected CAN FD flags 0-7"},
        Malformed{"(1.000000) can0 123#R9", "expected nothing or one DLC digit 0-8 after 'R'"},
        Malformed{"(1.000000) can0 123#R12", "expected nothing or one DLC digit 0-8 after 'R'"},
        Malformed{"(1.000000) can0 123#0", "expected data as pairs of hex digits, got '0'"},
        Malformed{"(1.000000) can0 123#0Z", "expected data as pairs of hex digits"},
        Malformed{"(1.000000) can0 123#000102030405060708", "expected at most 8 data bytes"},
        Malformed{"(1.000000) can0 123##0000102030405060708", "expected a CAN FD length"},
        Malformed{"(1.000000) can0 123#0011_5",
                  "expected data bytes (the len8_dlc '_' suffix is not supported), got '_5'"},
        Malformed{"(1.000000) can0 123#00 T", "expected the end of the line after the data"}));

TEST(CandumpMalformedFd, TooManyBytes) {
  std::string line = "(1.000000) can0 123##0";
  for (int i = 0; i < 65; ++i) line += "00";
  CandumpRecord r;
  std::string why;
  EXPECT_FALSE(parse_candump_line(line, r, why));
  EXPECT_THAT(why, HasSubstr("expected at most 64 data bytes (CAN FD)"));
}

TEST(Candump, MissingFileIsAnError) {
  try {
    (void)read_candump_file("/nonexistent/x.log");
    ADD_FAILURE();
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/x.log: cannot open the candump log"));
  }
}

TEST(CandumpRecorder, TapsABusAndFlushesWithoutLosingOrder) {
  ManualCanClock clock(5'000'000'000);
  VirtualCanBus bus("rec", {.budget_period_ns = 0}, clock);
  auto node = bus.open_port();
  auto tap_port = bus.open_port();
  CandumpRecorder recorder("can0", 16);
  for (std::uint32_t i = 0; i < 10; ++i) {
    ASSERT_EQ(node->send(data_frame(0x100 + i, {static_cast<std::uint8_t>(i)})), CanIo::ok);
    clock.advance_ns(1000);
  }
  std::size_t drained = 0;
  {
    test::AllocationCounter counter;
    drained = recorder.drain(*tap_port);
    EXPECT_EQ(counter.count(), 0u);
  }
  EXPECT_EQ(drained, 10u);
  std::ostringstream out;
  CandumpWriter writer(out);
  EXPECT_EQ(recorder.flush(writer), 10u);
  std::istringstream in(out.str());
  CandumpReader reader(in, "rec.log");
  CandumpRecord r;
  for (std::uint32_t i = 0; i < 10; ++i) {
    ASSERT_TRUE(reader.next(r));
    EXPECT_EQ(r.frame.id, 0x100 + i);
    EXPECT_EQ(r.timestamp_ns, 5'000'000'000 + static_cast<std::int64_t>(i) * 1000);
  }
  // A full ring drops and counts.
  for (int i = 0; i < 20; ++i) recorder.record(data_frame(1, {}), 0);
  EXPECT_EQ(recorder.dropped(), 4u);
}

TEST(CandumpRecorder, TapRecordsBothDirections) {
  ManualCanClock clock(1'000'000'000);
  VirtualCanBus bus("tap", {}, clock);
  auto a = bus.open_port();
  auto b = bus.open_port();
  CandumpRecorder recorder("can1");
  CandumpTap tap(*a, recorder, clock);
  ASSERT_EQ(tap.send(data_frame(0x201, {1})), CanIo::ok);
  ASSERT_EQ(b->send(data_frame(0x181, {2})), CanIo::ok);
  CanFrame f;
  ASSERT_EQ(tap.receive(f), CanIo::ok);
  EXPECT_EQ(tap.uri(), "mem:tap");
  std::ostringstream out;
  CandumpWriter writer(out);
  EXPECT_EQ(recorder.flush(writer), 2u);
  EXPECT_EQ(out.str(), "(0000000001.000000) can1 201#01\n(0000000001.000000) can1 181#02\n");
}

TEST(Candump, FormattingDoesNotAllocate) {
  char buffer[kCandumpMaxLine];
  CanFrame fd = data_frame(0x321, {}, kCanFdFrame);
  fd.length = 64;
  std::size_t n = 0;
  {
    test::AllocationCounter counter;
    n = format_candump_line(fd, kStamp, "can0", buffer);
    EXPECT_EQ(counter.count(), 0u);
  }
  EXPECT_EQ(n, std::string_view("(1436509052.249713) can0 321##0").size() + 128);
  EXPECT_EQ(format_candump_line(fd, kStamp, "can0", std::span<char>(buffer, 10)), 0u);
}

// can-utils' log2asc must accept what we write (interop with Vector tools via ASC).
TEST(CandumpInterop, Log2AscAcceptsOurLogs) {
  if (std::system("command -v log2asc > /dev/null 2>&1") != 0) {
    GTEST_SKIP() << "log2asc (can-utils) is not installed: apt-get install can-utils";
  }
  const auto dir =
      std::filesystem::temp_directory_path() / ("teleassist_candump_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto log = dir / "bus.log";
  const auto asc = dir / "bus.asc";
  {
    std::ofstream out(log);
    CandumpWriter writer(out);
    writer.write(data_frame(0x123, {0xDE, 0xAD, 0xBE, 0xEF}), kStamp, "can0");
    writer.write(data_frame(kCanEffFlag | 0x12345678, {0x00, 0x11}), kStamp + 87'000, "can0");
    writer.write(data_frame(0x080 | kCanRtrFlag, {}), kStamp + 100'000, "can0");
    writer.write(data_frame(0x456, {0xCA, 0xFE}, kCanFdFrame | kCanFdBrs), kStamp + 200'000,
                 "can0");
    writer.write(make_can_error_frame(kCanErrBusOff), kStamp + 300'000, "can0");
  }
  const std::string command =
      "log2asc -I '" + log.string() + "' -O '" + asc.string() + "' can0 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  std::ifstream in(asc);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_THAT(text, HasSubstr("123             Rx   d 4 DE AD BE EF"));
  EXPECT_THAT(text, HasSubstr("12345678x       Rx   d 2 00 11"));
  EXPECT_THAT(text, HasSubstr("80              Rx   r"));
  EXPECT_THAT(text, HasSubstr("CANFD"));
  EXPECT_THAT(text, HasSubstr("CA FE"));
  EXPECT_THAT(text, HasSubstr("ErrorFrame"));
  EXPECT_THAT(text, HasSubstr("   0.000087 1"));  // relative time from our microseconds
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace teleassist::drivers
