// candump -L text -> CandumpReader / parse_candump_line (drivers/include/spray/can/candump_log.hpp),
// the reader --replay uses. Contracts checked beyond "no crash, no sanitizer report":
//  - a bad line throws std::invalid_argument "candump line N: ..." and nothing else;
//  - an accepted line is a frame the header allows: dlc <= 8, an 11-bit standard id, a 29-bit
//    extended or error id, no remote error frame, a timestamp >= 0, and its timestamp field is
//    "(digits.digits)" (the header's "seconds.microseconds");
//  - format_candump_line of an accepted frame parses back to the same frame (timestamp to the
//    microsecond the format keeps), and CandumpWriter -> CandumpReader gives the frames back.
#include <cstddef>
#include <cstdint>
#include <exception>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz_support.hpp"
#include "spray/can/candump_log.hpp"

namespace {

using namespace spray::can;
using spray::fuzz::finding;
constexpr const char* kHarness = "fuzz_candump_log";

std::string show(const CanFrame& f) {
  std::string s = "id=" + std::to_string(f.id) + (f.extended ? " ext" : "") + (f.error ? " err" : "") +
                  (f.remote ? " rtr" : "") + " dlc=" + std::to_string(f.dlc) + " t=" +
                  std::to_string(f.timestamp_ns) + " data=";
  for (const uint8_t b : f.data) s += std::to_string(b) + ",";
  return s;
}

bool same_frame(const CanFrame& a, const CanFrame& b) {
  return a.id == b.id && a.extended == b.extended && a.error == b.error && a.remote == b.remote &&
         a.dlc == b.dlc && a.data == b.data && a.timestamp_ns == b.timestamp_ns;
}

void check_entry(const CandumpEntry& e) {
  const CanFrame& f = e.frame;
  if (f.dlc > 8) finding(kHarness, "dlc above 8: " + show(f));
  if (f.error ? (f.remote || f.extended || f.id > 0x1FFFFFFFU)
              : (f.extended ? f.id > 0x1FFFFFFFU : f.id > 0x7FFU))
    finding(kHarness, "frame the header does not allow: " + show(f));
  if (f.timestamp_ns < 0) finding(kHarness, "negative timestamp accepted: " + show(f));
  if (f.remote) {
    for (const uint8_t b : f.data)
      if (b != 0) finding(kHarness, "remote frame with data: " + show(f));
  }
  for (std::size_t i = f.dlc; i < f.data.size(); ++i)
    if (f.data[i] != 0) finding(kHarness, "bytes beyond the dlc set: " + show(f));
  if (e.interface.empty()) finding(kHarness, "empty interface name accepted");
  if (e.interface.size() > 15) return;  // candump never writes those (IFNAMSIZ); format refuses

  // The microseconds the log format keeps.
  CanFrame want = f;
  want.timestamp_ns = f.timestamp_ns / 1000 * 1000;
  std::string line;
  try {
    line = format_candump_line(f, e.interface);
  } catch (const std::exception& ex) {
    finding(kHarness, std::string("format_candump_line refused an accepted frame: ") + ex.what());
  }
  if (line.size() > kCandumpMaxLine) finding(kHarness, "formatted line longer than kCandumpMaxLine: " + line);
  CandumpEntry back;
  try {
    back = parse_candump_line(line, 1);
  } catch (const std::exception& ex) {
    finding(kHarness, std::string("a formatted line does not parse: ") + ex.what());
  }
  if (!same_frame(back.frame, want) || back.interface != e.interface)
    finding(kHarness, "format/parse round trip differs: '" + line + "' gives " + show(back.frame) +
                          ", was " + show(want));
}

// An independent reading of the timestamp field: "(" digits "." digits ")", nothing else.
void check_timestamp_text(std::string_view line) {
  std::size_t b = 0;
  while (b < line.size() && (line[b] == ' ' || line[b] == '\t')) ++b;
  const std::size_t e = line.find_first_of(" \t", b);
  const std::string_view ts = line.substr(b, e == std::string_view::npos ? std::string_view::npos : e - b);
  const std::size_t dot = ts.find('.');
  bool ok = ts.size() >= 5 && ts.front() == '(' && ts.back() == ')' && dot != std::string_view::npos && dot > 1 &&
            dot + 2 < ts.size();
  for (std::size_t i = 1; ok && i + 1 < ts.size(); ++i) ok = i == dot || (ts[i] >= '0' && ts[i] <= '9');
  if (!ok) finding(kHarness, "accepted the timestamp '" + std::string(ts) + "' (want (seconds.microseconds))");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  if (size > 64 * 1024) return 0;
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::istringstream in(text);
  CandumpReader reader(in);
  std::vector<CandumpEntry> accepted;
  // --replay stops at the first bad line; reading on after one checks that the reader keeps
  // its state (line numbers) across an exception.
  for (int guard = 0; guard < 100000; ++guard) {
    const std::size_t before = reader.line_number();
    try {
      auto e = reader.next();
      if (!e) break;
      check_entry(*e);
      accepted.push_back(std::move(*e));
    } catch (const std::invalid_argument& ex) {
      const std::string want = "candump line " + std::to_string(reader.line_number()) + ": ";
      if (!spray::fuzz::starts_with(ex.what(), want))
        finding(kHarness, "error does not start with '" + want + "': " + ex.what());
      if (reader.line_number() <= before) finding(kHarness, "line number did not advance on an error");
    } catch (const std::exception& ex) {
      spray::fuzz::undocumented(kHarness, "CandumpReader::next", ex);
    }
  }

  // Line by line, as parse_candump_line sees them.
  for (std::size_t pos = 0, n = 1; pos < text.size(); ++n) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    const std::string_view line(text.data() + pos, end - pos);
    pos = end + 1;
    try {
      (void)parse_candump_line(line, n);
    } catch (const std::invalid_argument&) {
      continue;
    }
    check_timestamp_text(line);
  }

  // What the recorder writes, the replay reads back.
  std::ostringstream out;
  CandumpWriter writer(out, "can0");
  for (const auto& e : accepted) writer.write(e.frame);
  writer.flush();
  if (writer.lines_written() != accepted.size()) finding(kHarness, "writer dropped a frame with dlc <= 8");
  std::istringstream again(out.str());
  CandumpReader reader2(again);
  for (const auto& e : accepted) {
    std::optional<CandumpEntry> r;
    try {
      r = reader2.next();
    } catch (const std::exception& ex) {
      finding(kHarness, std::string("a line CandumpWriter wrote does not read back: ") + ex.what());
    }
    CanFrame want = e.frame;
    want.timestamp_ns = want.timestamp_ns / 1000 * 1000;
    if (!r || !same_frame(r->frame, want) || r->interface != "can0")
      finding(kHarness, "writer/reader round trip differs for " + show(e.frame));
  }
  return 0;
}
