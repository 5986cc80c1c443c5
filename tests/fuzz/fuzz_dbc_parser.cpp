// DBC text -> parse_dbc (drivers/include/spray/can/dbc_parser.hpp), then the signal codec on
// every signal of what it accepted. Contracts checked beyond "no crash, no sanitizer report":
//  - parse_dbc returns a database or throws DbcError, nothing else ("fuzz-friendly entry point");
//  - DbcError::what() is "file:line: message" with the file name given;
//  - what the parser accepts, the codec can resolve: a message of <= 8 bytes resolves, and each
//    of its signals (the parser checked that it fits the DLC) resolves without throwing;
//  - look-ups find what was parsed (names and ids are unique);
//  - extract/insert agree: writing back the bits just read changes no byte, and bits written
//    into a field read back masked to its length without touching other fields' bits.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <string>
#include <string_view>

#include "fuzz_support.hpp"
#include "spray/can/dbc.hpp"
#include "spray/can/dbc_parser.hpp"
#include "spray/can/signal_codec.hpp"

namespace {

using namespace spray::can;
using spray::fuzz::finding;
constexpr const char* kHarness = "fuzz_dbc_parser";
constexpr std::string_view kFile = "fuzz.dbc";

uint64_t mask_of(unsigned length) { return length >= 64 ? ~uint64_t{0} : (uint64_t{1} << length) - 1; }

// Frame payloads for the codec checks: the input's own bytes, so the fuzzer steers them too.
CanFrame frame_from(std::string_view text, std::size_t k, uint8_t dlc) {
  CanFrame f;
  f.dlc = dlc;
  uint64_t h = 1469598103934665603ull + k;  // FNV-1a over the text, a different start per frame
  for (const char c : text) h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ull;
  for (std::size_t i = 0; i < 8; ++i) {
    f.data[i] = k < 2 && text.size() >= 8 ? static_cast<uint8_t>(text[text.size() - 8 + i])
                                          : static_cast<uint8_t>(h >> (8 * i));
  }
  if (k == 2) f.data.fill(0xFF);
  return f;
}

void check_signal(const DbcMessage& m, const DbcSignal& s, std::string_view text) {
  SignalRef r;
  try {
    r = resolve_signal(m, s.name);
  } catch (const std::exception& e) {
    finding(kHarness, "parse_dbc accepted signal '" + s.name + "' of '" + m.name +
                          "' (line " + std::to_string(s.line) + ") but resolve_signal throws: " + e.what());
  }
  if (r.field.bytes_needed > m.dlc) finding(kHarness, "signal '" + s.name + "' needs more bytes than the DLC");
  for (std::size_t k = 0; k < 3; ++k) {
    const CanFrame f = frame_from(text, k, m.dlc);
    const Decoded d = decode(r, f);
    if (d.status == CodecStatus::ShortFrame || d.status == CodecStatus::Clamped)
      finding(kHarness, "decode of '" + s.name + "' on a full-DLC frame gave " + to_string(d.status));
    if (d.status == CodecStatus::MuxMismatch) continue;
    if ((d.bits & ~mask_of(r.field.length)) != 0) finding(kHarness, "decode returned bits beyond the field");
    if (d.status == CodecStatus::Ok && !std::isfinite(d.value))
      finding(kHarness, "decode status Ok with a non-finite value for '" + s.name + "'");
    // Reading then writing the same bits is the identity.
    CanFrame g = f;
    if (encode_bits(r, d.bits, g) != CodecStatus::Ok || g.data != f.data)
      finding(kHarness, "encode_bits(decode(frame)) changed the frame for '" + s.name + "'");
    // Written bits read back masked; outside the field nothing moves. (Not for multiplexed
    // signals: the parser does not reject a field that overlaps its multiplexor, and
    // encode_bits then writes the multiplexor value over it.)
    if (!r.multiplexed) {
      const uint64_t probe = ~d.bits ^ (uint64_t{0x9E3779B97F4A7C15} * (k + 1));
      CanFrame w = f;
      (void)encode_bits(r, probe, w);
      if (extract_bits(r.field, w.data) != (probe & mask_of(r.field.length)))
        finding(kHarness, "extract_bits(insert_bits(x)) != x for '" + s.name + "'");
      CanFrame back = w;
      insert_bits(r.field, extract_bits(r.field, f.data), back.data);
      if (back.data != f.data) finding(kHarness, "insert_bits of '" + s.name + "' touched bits outside its field");
    }
    // encode of a physical value never reports ShortFrame on a full frame, and never touches a
    // NaN (the frame stays as it was).
    CanFrame e = f;
    const CodecStatus st = encode(r, d.value, e);
    if (st == CodecStatus::ShortFrame) finding(kHarness, "encode on a full-DLC frame gave short frame");
    CanFrame n = f;
    if (encode(r, std::nan(""), n) != CodecStatus::NotFinite || n.data != f.data)
      finding(kHarness, "encode(NaN) did not refuse and leave the frame untouched");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  if (size > 256 * 1024) return 0;  // real DBC files are a few hundred kB at most
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  DbcDatabase db;
  try {
    db = parse_dbc(text, kFile);
  } catch (const DbcError& e) {
    const std::string what = e.what();
    if (!spray::fuzz::starts_with(what, std::string(kFile) + ":") || e.file() != kFile || e.line() < 1)
      finding(kHarness, "DbcError without 'file:line:' (line " + std::to_string(e.line()) + "): " + what);
    return 0;
  } catch (const std::exception& e) {
    spray::fuzz::undocumented(kHarness, "parse_dbc", e);
  }
  if (db.filename != kFile) finding(kHarness, "database filename is not the one given");

  for (const DbcMessage& m : db.messages) {
    if (m.extended ? m.id > 0x1FFFFFFFU : m.id > 0x7FFU)
      finding(kHarness, "message '" + m.name + "' with an id beyond its frame format");
    if (db.find_message(m.name) != &m) finding(kHarness, "find_message(name) misses '" + m.name + "'");
    if (db.find_message(m.id, m.extended) != &m) finding(kHarness, "find_message(id) misses '" + m.name + "'");
    if (m.cycle_time_ms && (*m.cycle_time_ms < 0 || *m.cycle_time_ms > 3600000))
      finding(kHarness, "cycle time out of 0..3600000 ms in '" + m.name + "'");
    for (const DbcSignal& s : m.signals) {
      if (s.length < 1 || s.length > 64) finding(kHarness, "signal '" + s.name + "' length outside 1..64");
      if (s.factor == 0.0 || !std::isfinite(s.factor) || !std::isfinite(s.offset))
        finding(kHarness, "signal '" + s.name + "' with factor 0 or a non-finite scaling");
      if ((s.value_type == ValueType::Float32 && s.length != 32) ||
          (s.value_type == ValueType::Float64 && s.length != 64))
        finding(kHarness, "float signal '" + s.name + "' of the wrong length");
      if (m.find_signal(s.name) != &s) finding(kHarness, "find_signal misses '" + s.name + "'");
    }
    if (m.dlc > 8) {
      try {
        (void)resolve_message(m);
        finding(kHarness, "resolve_message accepted a DLC above 8");
      } catch (const std::invalid_argument&) {
      }
      continue;  // CAN FD lengths: parsed, but the codec is classic CAN only
    }
    MessageRef ref;
    try {
      ref = resolve_message(m);
    } catch (const std::exception& e) {
      finding(kHarness, "resolve_message refused the classic message '" + m.name + "': " + e.what());
    }
    if (ref.id != m.id || ref.extended != m.extended || ref.dlc != m.dlc) finding(kHarness, "MessageRef differs");
    for (const DbcSignal& s : m.signals) check_signal(m, s, text);
  }
  return 0;
}
