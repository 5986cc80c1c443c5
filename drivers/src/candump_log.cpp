#include "spray/can/candump_log.hpp"

#include <readerwriterqueue/readerwriterqueue.h>

#include <charconv>
#include <chrono>
#include <istream>
#include <ostream>
#include <stdexcept>

namespace spray::can {

namespace {

constexpr char kHexUpper[] = "0123456789ABCDEF";

[[noreturn]] void bad(std::size_t line_number, const std::string& what, std::string_view line) {
  throw std::invalid_argument("candump line " + std::to_string(line_number) + ": " + what + ": '" +
                              std::string(line) + "'");
}

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

bool parse_hex_u32(std::string_view s, uint32_t& out) {
  uint32_t v = 0;
  for (char c : s) {
    const int h = hex_value(c);
    if (h < 0) return false;
    v = (v << 4U) | static_cast<uint32_t>(h);
  }
  out = v;
  return true;
}

bool parse_digits(std::string_view s, int64_t& out) {
  // Digits only: from_chars alone would take a sign ("(2.-5)", found by fuzz_candump_log).
  if (s.empty() || s.find_first_not_of("0123456789") != std::string_view::npos) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc{} && r.ptr == s.data() + s.size();
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.back() == '\r' || s.back() == '\n' || s.back() == ' ' || s.back() == '\t')) {
    s.remove_suffix(1);
  }
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) {
    s.remove_prefix(1);
  }
  return s;
}

std::string_view next_token(std::string_view& rest) {
  while (!rest.empty() && (rest.front() == ' ' || rest.front() == '\t')) rest.remove_prefix(1);
  std::size_t n = 0;
  while (n < rest.size() && rest[n] != ' ' && rest[n] != '\t') ++n;
  std::string_view tok = rest.substr(0, n);
  rest.remove_prefix(n);
  return tok;
}

}  // namespace

CandumpEntry parse_candump_line(std::string_view raw, std::size_t ln) {
  const std::string_view line = trim(raw);
  std::string_view rest = line;
  CandumpEntry e;

  // (seconds.fraction)
  const std::string_view ts = next_token(rest);
  if (ts.size() < 3 || ts.front() != '(' || ts.back() != ')') {
    bad(ln, "missing '(seconds.microseconds)' timestamp", line);
  }
  const std::string_view inner = ts.substr(1, ts.size() - 2);
  const std::size_t dot = inner.find('.');
  int64_t sec = 0;
  int64_t frac = 0;
  if (dot == std::string_view::npos || !parse_digits(inner.substr(0, dot), sec) ||
      inner.size() - dot - 1 > 9 || !parse_digits(inner.substr(dot + 1), frac) || sec < 0) {
    bad(ln, "bad timestamp '" + std::string(ts) + "' (want (seconds.microseconds))", line);
  }
  for (std::size_t d = inner.size() - dot - 1; d < 9; ++d) frac *= 10;
  if (sec > 9'000'000'000LL) bad(ln, "timestamp out of range", line);
  e.frame.timestamp_ns = sec * 1'000'000'000LL + frac;

  e.interface = std::string(next_token(rest));
  if (e.interface.empty() || e.interface.find('#') != std::string::npos) {
    bad(ln, "missing interface name", line);
  }
  const std::string_view frame = next_token(rest);
  if (frame.empty()) bad(ln, "missing frame 'ID#DATA'", line);
  const std::string_view extra = next_token(rest);
  if (!(extra.empty() || extra == "R" || extra == "T") || !trim(rest).empty()) {
    bad(ln, "unexpected text after the frame", line);  // newer can-utils may add R/T (rx/tx)
  }

  const std::size_t hash = frame.find('#');
  if (hash == std::string_view::npos) bad(ln, "frame '" + std::string(frame) + "' has no '#'", line);
  const std::string_view id_hex = frame.substr(0, hash);
  std::string_view data = frame.substr(hash + 1);
  if (!data.empty() && data.front() == '#') bad(ln, "CAN FD frames (##) are not supported", line);

  uint32_t id = 0;
  if ((id_hex.size() != 3 && id_hex.size() != 8) || !parse_hex_u32(id_hex, id)) {
    bad(ln, "id '" + std::string(id_hex) + "' must be 3 (standard) or 8 (extended) hex digits", line);
  }
  if (id_hex.size() == 3) {
    if (id > 0x7FFU) bad(ln, "standard id " + std::string(id_hex) + " exceeds 7FF", line);
    e.frame.id = id;
  } else if ((id & kCandumpErrFlag) != 0U) {
    if ((id & 0xC0000000U) != 0U) bad(ln, "error frame id " + std::string(id_hex) + " has EFF/RTR bits", line);
    e.frame.error = true;
    e.frame.id = id & 0x1FFFFFFFU;
  } else {
    if (id > 0x1FFFFFFFU) bad(ln, "extended id " + std::string(id_hex) + " exceeds 1FFFFFFF", line);
    e.frame.extended = true;
    e.frame.id = id;
  }

  if (!data.empty() && (data.front() == 'R' || data.front() == 'r')) {
    if (e.frame.error) bad(ln, "an error frame cannot be a remote frame", line);
    e.frame.remote = true;
    data.remove_prefix(1);
    if (data.size() > 1 || (data.size() == 1 && (data[0] < '0' || data[0] > '8'))) {
      bad(ln, "remote frame length must be one digit 0..8", line);
    }
    e.frame.dlc = data.empty() ? 0 : static_cast<uint8_t>(data[0] - '0');
    return e;
  }
  std::size_t n = 0;
  std::size_t i = 0;
  while (i < data.size()) {
    if (data[i] == '.') {  // optional byte separator
      ++i;
      continue;
    }
    if (i + 1 >= data.size() || data[i + 1] == '.') bad(ln, "odd number of hex digits in data", line);
    const int hi = hex_value(data[i]);
    const int lo = hex_value(data[i + 1]);
    if (hi < 0 || lo < 0) bad(ln, "bad hex '" + std::string(data.substr(i, 2)) + "' in data", line);
    if (n == 8) bad(ln, "more than 8 data bytes", line);
    e.frame.data[n++] = static_cast<uint8_t>((hi << 4) | lo);
    i += 2;
  }
  e.frame.dlc = static_cast<uint8_t>(n);
  return e;
}

std::size_t format_candump_line(const CanFrame& f, std::string_view iface, std::span<char> out) {
  if (iface.size() > 15 || f.dlc > 8) {
    return 0;
  }
  char buf[kCandumpMaxLine + 16];
  std::size_t p = 0;
  const int64_t t = f.timestamp_ns < 0 ? 0 : f.timestamp_ns;
  const uint64_t sec = static_cast<uint64_t>(t / 1'000'000'000LL);
  const uint64_t usec = static_cast<uint64_t>((t % 1'000'000'000LL) / 1000);
  buf[p++] = '(';
  char digits[24];
  const auto r = std::to_chars(digits, digits + sizeof digits, sec);
  const std::size_t nd = static_cast<std::size_t>(r.ptr - digits);
  for (std::size_t k = nd; k < 10; ++k) buf[p++] = '0';  // candump pads seconds to 10 digits
  for (std::size_t k = 0; k < nd && k < 20; ++k) buf[p++] = digits[k];
  buf[p++] = '.';
  uint64_t div = 100000;
  for (int k = 0; k < 6; ++k, div /= 10) buf[p++] = static_cast<char>('0' + (usec / div) % 10);
  buf[p++] = ')';
  buf[p++] = ' ';
  for (char c : iface) buf[p++] = c;
  buf[p++] = ' ';
  auto put_hex = [&](uint32_t v, int ndig) {
    for (int k = ndig - 1; k >= 0; --k) buf[p++] = kHexUpper[(v >> (4 * k)) & 0xFU];
  };
  if (f.error) {
    put_hex((f.id & 0x1FFFFFFFU) | kCandumpErrFlag, 8);
  } else if (f.extended) {
    put_hex(f.id & 0x1FFFFFFFU, 8);
  } else {
    put_hex(f.id & 0x7FFU, 3);
  }
  buf[p++] = '#';
  if (f.remote && !f.error) {
    buf[p++] = 'R';
    if (f.dlc > 0) buf[p++] = static_cast<char>('0' + f.dlc);
  } else {
    for (std::size_t k = 0; k < f.dlc; ++k) put_hex(f.data[k], 2);
  }
  if (p > out.size()) {
    return 0;
  }
  for (std::size_t k = 0; k < p; ++k) out[k] = buf[k];
  return p;
}

std::string format_candump_line(const CanFrame& frame, std::string_view iface) {
  char buf[kCandumpMaxLine];
  const std::size_t n = format_candump_line(frame, iface, buf);
  if (n == 0) {
    throw std::invalid_argument("format_candump_line: interface name '" + std::string(iface) +
                                "' longer than 15 characters or dlc > 8");
  }
  return std::string(buf, n);
}

// ---- reader / writer -----------------------------------------------------------------------

CandumpReader::CandumpReader(const std::filesystem::path& path)
    : file_(std::make_unique<std::ifstream>(path)), in_(file_.get()) {
  if (!*file_) {
    throw std::runtime_error("CandumpReader: cannot open '" + path.string() + "'");
  }
}

CandumpReader::CandumpReader(std::istream& in) : in_(&in) {}

std::optional<CandumpEntry> CandumpReader::next() {
  while (std::getline(*in_, line_)) {
    ++line_number_;
    const std::string_view t = trim(line_);
    if (t.empty() || t.front() == '#') {
      continue;
    }
    return parse_candump_line(t, line_number_);
  }
  return std::nullopt;
}

std::vector<CandumpEntry> CandumpReader::read_all(const std::filesystem::path& path) {
  CandumpReader r(path);
  std::vector<CandumpEntry> v;
  while (auto e = r.next()) {
    v.push_back(std::move(*e));
  }
  return v;
}

CandumpWriter::CandumpWriter(const std::filesystem::path& path, std::string interface)
    : file_(std::make_unique<std::ofstream>(path, std::ios::out | std::ios::trunc)),
      out_(file_.get()),
      interface_(std::move(interface)) {
  if (!*file_) {
    throw std::runtime_error("CandumpWriter: cannot create '" + path.string() + "'");
  }
  (void)format_candump_line(CanFrame{}, interface_);  // throws now on a bad interface name
}

CandumpWriter::CandumpWriter(std::ostream& out, std::string interface)
    : out_(&out), interface_(std::move(interface)) {
  (void)format_candump_line(CanFrame{}, interface_);
}

void CandumpWriter::write(const CanFrame& frame) {
  char buf[kCandumpMaxLine + 1];
  const std::size_t n = format_candump_line(frame, interface_, std::span<char>(buf, kCandumpMaxLine));
  if (n == 0) {
    return;  // dlc > 8: not a frame candump could have written
  }
  buf[n] = '\n';
  out_->write(buf, static_cast<std::streamsize>(n + 1));
  ++lines_;
}

void CandumpWriter::flush() { out_->flush(); }

// ---- LogRecorder ---------------------------------------------------------------------------

struct LogRecorder::Queue {
  explicit Queue(std::size_t capacity) : q(capacity) {}
  moodycamel::ReaderWriterQueue<CanFrame> q;  // preallocated: try_enqueue never allocates
};

LogRecorder::LogRecorder(const std::filesystem::path& path, std::string interface,
                         std::size_t capacity, bool start_writer)
    : writer_(path, std::move(interface)) {
  if (capacity == 0) {
    throw std::invalid_argument("LogRecorder: capacity must be > 0");
  }
  queue_ = std::make_unique<Queue>(capacity);
  if (start_writer) {
    start();
  }
}

LogRecorder::~LogRecorder() { stop(); }

bool LogRecorder::push(const CanFrame& frame) noexcept {
  if (!queue_->q.try_enqueue(frame)) {
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  pushed_.fetch_add(1, std::memory_order_relaxed);
  return true;
}

void LogRecorder::start() {
  if (!thread_.joinable()) {
    stop_.store(false);
    thread_ = std::thread([this] { run(); });
  }
}

void LogRecorder::run() {
  CanFrame f;
  for (;;) {
    // Read the stop flag before draining so that everything pushed before stop() is written.
    const bool stopping = stop_.load(std::memory_order_acquire);
    uint64_t n = 0;
    while (queue_->q.try_dequeue(f)) {
      writer_.write(f);
      ++n;
    }
    if (n > 0) {
      writer_.flush();
      written_.fetch_add(n, std::memory_order_release);
    }
    if (stopping) {
      return;
    }
    if (n == 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));  // polling keeps push() syscall-free
    }
  }
}

void LogRecorder::flush() {
  const uint64_t target = pushed();
  if (!thread_.joinable()) {
    return;
  }
  while (written() < target) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

void LogRecorder::stop() {
  if (thread_.joinable()) {
    stop_.store(true, std::memory_order_release);
    thread_.join();
  }
}

}  // namespace spray::can
