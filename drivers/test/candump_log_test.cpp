#include "spray/can/candump_log.hpp"

#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <new>
#include <sstream>
#include <stdexcept>
#include <string>

#include "spray/alloc/heap_allocation_counter.hpp"

using namespace spray::can;

namespace {

std::string error_of(std::string_view line, std::size_t ln = 7) {
  try {
    (void)parse_candump_line(line, ln);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

std::filesystem::path temp_file(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("spray_candump_" + std::to_string(::getpid()) + "_" + name);
}

}  // namespace

TEST(CandumpLog, ParsesStandardFrame) {
  const auto e = parse_candump_line("(1436509052.249713) can0 123#DEADBEEF", 1);
  EXPECT_EQ(e.interface, "can0");
  EXPECT_EQ(e.frame.id, 0x123U);
  EXPECT_FALSE(e.frame.extended);
  EXPECT_EQ(e.frame.dlc, 4);
  EXPECT_EQ(e.frame.data[0], 0xDE);
  EXPECT_EQ(e.frame.data[3], 0xEF);
  EXPECT_EQ(e.frame.timestamp_ns, 1436509052249713000LL);
}

TEST(CandumpLog, ParsesExtendedRemoteEmptyErrorAndDottedFrames) {
  auto e = parse_candump_line("(0000000001.000001) vcan0 0CFE48F0#E803000000000001", 1);
  EXPECT_TRUE(e.frame.extended);
  EXPECT_EQ(e.frame.id, 0x0CFE48F0U);
  EXPECT_EQ(e.frame.dlc, 8);
  EXPECT_EQ(e.frame.timestamp_ns, 1'000'001'000LL);

  e = parse_candump_line("(1.000000) can1 12345678#R", 1);
  EXPECT_TRUE(e.frame.remote);
  EXPECT_EQ(e.frame.dlc, 0);
  e = parse_candump_line("(1.000000) can1 123#R5", 1);
  EXPECT_TRUE(e.frame.remote);
  EXPECT_EQ(e.frame.dlc, 5);

  e = parse_candump_line("(1.000000) can0 7FF#", 1);
  EXPECT_EQ(e.frame.id, 0x7FFU);
  EXPECT_EQ(e.frame.dlc, 0);

  e = parse_candump_line("(1.000000) can0 20000040#0000000000000000", 1);  // bus-off
  EXPECT_TRUE(e.frame.error);
  EXPECT_EQ(e.frame.id, 0x40U);
  EXPECT_EQ(e.frame.dlc, 8);

  e = parse_candump_line("(1.000000) can0 123#de.ad.be.ef\r\n", 1);  // lower case, separators, CRLF
  EXPECT_EQ(e.frame.dlc, 4);
  EXPECT_EQ(e.frame.data[1], 0xAD);
}

TEST(CandumpLog, MalformedLinesNameLineAndProblem) {
  struct Case {
    const char* line;
    const char* expect;
  };
  const Case cases[] = {
      {"(1.000000) can0 123#DEADBEGF", "bad hex 'GF'"},
      {"(1.000000) can0 123#0102030405060708FF", "more than 8 data bytes"},
      {"(1.000000) can0 123#ABC", "odd number of hex digits"},
      {"(1.000000) can0 123DEADBEEF", "has no '#'"},
      {"(1.000000) can0", "missing frame"},
      {"1.000000 can0 123#00", "timestamp"},
      {"(1,5) can0 123#00", "bad timestamp"},
      {"(2.-5) can0 123#00", "bad timestamp"},  // a sign in the fraction (fuzz_candump_log)
      {"(-1.000000) can0 123#00", "bad timestamp"},
      {"(1.000000) can0 1234#00", "3 (standard) or 8 (extended) hex digits"},
      {"(1.000000) can0 800#00", "exceeds 7FF"},
      {"(1.000000) can0 5FFFFFFF#00", "exceeds 1FFFFFFF"},
      {"(1.000000) can0 60000040#00", "EFF/RTR bits"},
      {"(1.000000) can0 123##0112233", "CAN FD"},
      {"(1.000000) can0 123#R9", "remote frame length"},
      {"(1.000000) can0 123#00 junk", "unexpected text"},
      {"", "missing"},
  };
  for (const auto& c : cases) {
    const std::string msg = error_of(c.line, 7);
    EXPECT_NE(msg.find("candump line 7:"), std::string::npos) << c.line << " -> " << msg;
    EXPECT_NE(msg.find(c.expect), std::string::npos) << c.line << " -> " << msg;
  }
}

TEST(CandumpLog, FormatMatchesCandumpLayout) {
  CanFrame f;
  f.id = 0x123;
  f.dlc = 4;
  f.data = {0xDE, 0xAD, 0xBE, 0xEF};
  f.timestamp_ns = 1436509052249713000LL;
  EXPECT_EQ(format_candump_line(f, "can0"), "(1436509052.249713) can0 123#DEADBEEF");
  f.timestamp_ns = 1'000'001'999;  // microseconds truncate as in candump; seconds zero-padded
  f.extended = true;
  f.id = 0x0CFE48F0;
  f.dlc = 0;
  EXPECT_EQ(format_candump_line(f, "vcan0"), "(0000000001.000001) vcan0 0CFE48F0#");
  f.remote = true;
  f.dlc = 3;
  EXPECT_EQ(format_candump_line(f, "vcan0"), "(0000000001.000001) vcan0 0CFE48F0#R3");
  CanFrame e;
  e.error = true;
  e.id = 0x40;
  e.dlc = 8;
  EXPECT_EQ(format_candump_line(e, "can0"), "(0000000000.000000) can0 20000040#0000000000000000");
  EXPECT_THROW(format_candump_line(f, "an-interface-name-too-long"), std::invalid_argument);
  std::array<char, 8> tiny{};
  EXPECT_EQ(format_candump_line(f, "can0", tiny), 0U);
}

TEST(CandumpLog, RoundTripThroughWriterAndReader) {
  std::stringstream ss;
  CandumpWriter w(ss, "can0");
  std::vector<CanFrame> frames;
  for (uint32_t i = 0; i < 20; ++i) {
    CanFrame f;
    f.id = i % 2 ? 0x18FF0000U + i : 0x100U + i;
    f.extended = (i % 2) != 0;
    f.remote = i == 4;
    f.error = i == 6;
    f.dlc = static_cast<uint8_t>(i % 9);
    if (!f.remote) {
      for (uint8_t k = 0; k < f.dlc; ++k) f.data[k] = static_cast<uint8_t>(i * 16 + k);
    }
    if (f.error) f.extended = false;
    f.timestamp_ns = 1'700'000'000'000'000'000LL + static_cast<int64_t>(i) * 1'000'000;
    frames.push_back(f);
    w.write(f);
  }
  EXPECT_EQ(w.lines_written(), 20U);
  CandumpReader r(ss);
  for (const auto& f : frames) {
    const auto e = r.next();
    ASSERT_TRUE(e.has_value());
    EXPECT_EQ(e->interface, "can0");
    EXPECT_EQ(e->frame.id, f.id);
    EXPECT_EQ(e->frame.extended, f.extended);
    EXPECT_EQ(e->frame.remote, f.remote);
    EXPECT_EQ(e->frame.error, f.error);
    EXPECT_EQ(e->frame.dlc, f.dlc);
    EXPECT_EQ(e->frame.data, f.data);
    EXPECT_EQ(e->frame.timestamp_ns, f.timestamp_ns);
  }
  EXPECT_FALSE(r.next().has_value());
}

TEST(CandumpLog, ReaderSkipsCommentsAndReportsLineNumbers) {
  std::stringstream ss("# recorded on the rig\n\n(1.000000) can0 123#00\n(1.000000) can0 123#0G\n");
  CandumpReader r(ss);
  ASSERT_TRUE(r.next().has_value());
  EXPECT_EQ(r.line_number(), 3U);
  try {
    (void)r.next();
    FAIL() << "expected invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("candump line 4:"), std::string::npos) << e.what();
  }
}

// Lines in the layout can-utils' candump -L writes (lib.c sprint_canframe, "(%010lu.%06lu)"),
// as captured from `candump -L vcan0` inside the test VM; the VM test also cross-checks live.
TEST(CandumpLog, ParsesRealCandumpOutput) {
  const auto p = temp_file("real.log");
  {
    std::ofstream f(p);
    f << "(1797166989.536389) vcan0 123#DEADBEEF\n"
         "(1797166989.537001) vcan0 0CFE48F0#E8030000FFFFFF01\n"
         "(1797166989.537120) vcan0 18FF0080#R\n"
         "(1797166989.537180) vcan0 701#05\n"
         "(1797166989.537200) vcan0 5A1#\n"
         "(1797166989.540000) vcan0 20000004#0010000000000000\n";
  }
  const auto v = CandumpReader::read_all(p);
  std::filesystem::remove(p);
  ASSERT_EQ(v.size(), 6U);
  EXPECT_EQ(v[1].frame.id, 0x0CFE48F0U);
  EXPECT_TRUE(v[2].frame.remote);
  EXPECT_EQ(v[4].frame.dlc, 0);
  EXPECT_TRUE(v[5].frame.error);
  EXPECT_EQ(v[5].frame.data[1], 0x10);
  EXPECT_EQ(format_candump_line(v[0].frame, v[0].interface), "(1797166989.536389) vcan0 123#DEADBEEF");
}

TEST(CandumpLog, MissingFileIsAClearError) {
  EXPECT_THROW(CandumpReader("/nonexistent/dir/x.log"), std::runtime_error);
  EXPECT_THROW(CandumpWriter("/nonexistent/dir/x.log", "can0"), std::runtime_error);
}

TEST(LogRecorder, PushNeverAllocatesAndFullQueueDrops) {
  const auto p = temp_file("full.log");
  LogRecorder rec(p, "can0", 16, /*start_writer=*/false);
  CanFrame f;
  f.dlc = 1;
  int accepted = 0;
  // Only this thread's allocations count: the writer thread's own are not tracked.
  using spray::alloc::HeapAllocationCounter;
  ASSERT_TRUE(HeapAllocationCounter::hooks_linked());
  HeapAllocationCounter::track_this_thread();
  const uint64_t before = HeapAllocationCounter::this_thread_allocations();
  for (int i = 0; i < 100; ++i) accepted += rec.push(f) ? 1 : 0;
  const uint64_t pushed = HeapAllocationCounter::this_thread_allocations() - before;
  HeapAllocationCounter::untrack_this_thread();
  EXPECT_EQ(pushed, 0u);
  EXPECT_GE(accepted, 16);   // at least the requested capacity
  EXPECT_LT(accepted, 100);  // and bounded: the rest were dropped, not queued on the heap
  EXPECT_EQ(rec.dropped(), static_cast<uint64_t>(100 - accepted));
  rec.start();
  rec.flush();
  EXPECT_EQ(rec.written(), static_cast<uint64_t>(accepted));
  rec.stop();
  EXPECT_EQ(CandumpReader::read_all(p).size(), static_cast<std::size_t>(accepted));
  std::filesystem::remove(p);
}

TEST(LogRecorder, WriterThreadWritesEverythingPushedInOrder) {
  const auto p = temp_file("order.log");
  {
    LogRecorder rec(p, "vcan0", 4096);
    for (uint32_t i = 0; i < 3000; ++i) {
      CanFrame f;
      f.id = i & 0x7FF;
      f.dlc = 2;
      f.data[0] = static_cast<uint8_t>(i >> 8);
      f.data[1] = static_cast<uint8_t>(i);
      f.timestamp_ns = static_cast<int64_t>(i) * 1000;
      while (!rec.push(f)) {  // test only: wait for the writer to make room
        std::this_thread::yield();
      }
    }
  }  // destructor drains
  const auto v = CandumpReader::read_all(p);
  std::filesystem::remove(p);
  ASSERT_EQ(v.size(), 3000U);
  for (uint32_t i = 0; i < 3000; ++i) {
    ASSERT_EQ((v[i].frame.data[0] << 8) | v[i].frame.data[1], static_cast<int>(i & 0xFFFF));
  }
}
