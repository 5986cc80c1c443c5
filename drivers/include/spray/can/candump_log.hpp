#pragma once
// candump -L log lines, "(1436509052.249713) can0 123#DEADBEEF" (can-utils' log format):
//   std ids as 3 hex digits, ext ids as 8, error frames as 8 digits with CAN_ERR_FLAG
//   (0x20000000) set, "123#R" / "123#R5" remote frames, "123#" empty data, data bytes may be
//   separated by '.'. The timestamp (seconds.microseconds, whatever clock candump used) is
//   kept in CanFrame::timestamp_ns. CAN FD ("123##...") is rejected.
// CandumpReader/Writer are config/offline-time code (they allocate and throw). LogRecorder is
// the RT bridge: push() from the loop thread into a preallocated lock-free SPSC queue, a
// writer thread it owns formats the lines to a file.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iosfwd>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "spray/can/can_frame.hpp"

namespace spray::can {

inline constexpr uint32_t kCandumpErrFlag = 0x20000000U;  // CAN_ERR_FLAG in the log's id

struct CandumpEntry {
  CanFrame frame;         // frame.timestamp_ns = the log's timestamp
  std::string interface;  // e.g. "can0"
};

// Throws std::invalid_argument "candump line N: <what is wrong>: '<line>'".
CandumpEntry parse_candump_line(std::string_view line, std::size_t line_number);

// Longest line format_candump_line writes (no newline): "(%010u.%06u) " + iface + " " + frame.
inline constexpr std::size_t kCandumpMaxLine = 64;
// Writes one line without '\n' into out; returns its length, 0 if out is too small or the
// interface name is longer than 15 characters. No allocation (the writer thread's hot part).
std::size_t format_candump_line(const CanFrame& frame, std::string_view interface, std::span<char> out);
std::string format_candump_line(const CanFrame& frame, std::string_view interface);

class CandumpReader {
 public:
  explicit CandumpReader(const std::filesystem::path& path);  // std::runtime_error if unreadable
  explicit CandumpReader(std::istream& in);
  // Next frame; blank lines and lines starting with '#' are skipped; nullopt at the end.
  std::optional<CandumpEntry> next();
  std::size_t line_number() const { return line_number_; }

  static std::vector<CandumpEntry> read_all(const std::filesystem::path& path);

 private:
  std::unique_ptr<std::ifstream> file_;
  std::istream* in_;
  std::size_t line_number_ = 0;
  std::string line_;
};

class CandumpWriter {
 public:
  CandumpWriter(const std::filesystem::path& path, std::string interface);  // truncates
  CandumpWriter(std::ostream& out, std::string interface);
  void write(const CanFrame& frame);
  void flush();
  uint64_t lines_written() const { return lines_; }

 private:
  std::unique_ptr<std::ofstream> file_;
  std::ostream* out_;
  std::string interface_;
  uint64_t lines_ = 0;
};

// Frames from the loop thread to a candump -L file, without blocking or allocating the loop.
class LogRecorder {
 public:
  // capacity: frames the queue holds before push() drops (moodycamel::ReaderWriterQueue
  // preallocated with it, so try_enqueue never allocates). start_writer = false leaves the
  // writer thread off until start() (lets tests fill the queue deterministically).
  LogRecorder(const std::filesystem::path& path, std::string interface, std::size_t capacity = 8192,
              bool start_writer = true);
  ~LogRecorder();  // stops the writer after draining what was pushed
  LogRecorder(const LogRecorder&) = delete;
  LogRecorder& operator=(const LogRecorder&) = delete;

  // RT side (one producer thread): false and dropped() + 1 when the queue is full.
  bool push(const CanFrame& frame) noexcept;
  uint64_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }
  uint64_t pushed() const noexcept { return pushed_.load(std::memory_order_relaxed); }

  // Non-RT side.
  void start();
  void flush();  // waits until every frame pushed so far is written and flushed to the file
  void stop();   // drains, flushes, joins; idempotent
  uint64_t written() const noexcept { return written_.load(std::memory_order_acquire); }

 private:
  struct Queue;
  void run();

  std::unique_ptr<Queue> queue_;
  CandumpWriter writer_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<uint64_t> pushed_{0};
  std::atomic<uint64_t> dropped_{0};
  std::atomic<uint64_t> written_{0};
};

}  // namespace spray::can
