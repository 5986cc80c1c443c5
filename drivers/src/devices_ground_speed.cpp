#include "spray/can/devices/ground_speed.hpp"

#include <cmath>
#include <stdexcept>

#include "spray/can/devices/j1939.hpp"

namespace spray::can {

const char* to_string(SpeedSource source) noexcept {
  switch (source) {
    case SpeedSource::WheelBased: return "wheel-based";
    case SpeedSource::GroundBased: return "ground-based";
    case SpeedSource::MachineSelected: return "machine-selected";
  }
  return "?";
}

namespace {

void check_sources(const GroundSpeedConfig& c) {
  if (c.sources.empty() || c.sources.size() > GroundSpeed::kMaxSources) {
    throw std::invalid_argument("ground_speed.sources must list 1 to 3 sources");
  }
  for (std::size_t i = 0; i < c.sources.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (c.sources[i].source == c.sources[j].source) {
        throw std::invalid_argument(std::string("ground_speed.sources lists ") + to_string(c.sources[i].source) +
                                    " twice");
      }
    }
  }
}

const DbcMessage& j1939_message(const DbcDatabase& db, const SpeedSourceConfig& s) {
  const DbcMessage* m = db.find_message(s.message);
  if (m == nullptr) {
    throw std::invalid_argument("ground_speed.sources.message: DBC has no message '" + s.message + "'");
  }
  if (!m->extended) {
    throw std::invalid_argument("ground_speed.sources.message '" + s.message + "' is not a 29-bit J1939 message");
  }
  if (s.source_address < -1 || s.source_address > 253) {
    throw std::invalid_argument("ground_speed.sources.source_address must be -1 or 0..253");
  }
  return *m;
}

// ISO 11783-7 PGN 61474 "machine selected speed source" (3 bits), as rig-a.dbc names it.
constexpr const char* kSelectedSourceSignal = "MachineSelectedSpeedSource";

uint8_t configured_sa(const DbcMessage& m, const SpeedSourceConfig& s) {
  return s.source_address == -1 ? j1939::source_address(m.id) : static_cast<uint8_t>(s.source_address);
}

}  // namespace

GroundSpeed::GroundSpeed(const DbcDatabase& db, const GroundSpeedConfig& config)
    : stale_after_ns_(ms_to_ns(config.stale_after_ms)), require_direction_(config.require_direction) {
  check_sources(config);
  if (config.stale_after_ms <= 0) throw std::invalid_argument("ground_speed.stale_after_ms must be > 0");
  for (const auto& sc : config.sources) {
    const DbcMessage& m = j1939_message(db, sc);
    Source& s = sources_[source_count_++];
    s.kind = sc.source;
    s.pgn = j1939::pgn(m.id);
    s.source_address = configured_sa(m, sc);
    s.any_source = sc.accept_any_source;
    s.dlc = resolve_message(m).dlc;
    s.speed = resolve_signal(m, sc.speed_signal);
    if (!sc.direction_signal.empty()) {
      s.direction = resolve_signal(m, sc.direction_signal);
      if (s.direction.field.length != 2) {
        throw std::invalid_argument("ground_speed.sources.direction_signal '" + sc.direction_signal +
                                    "' must be a 2-bit J1939 state");
      }
    }
    if (sc.source == SpeedSource::MachineSelected) {
      if (m.find_signal(kSelectedSourceSignal) != nullptr) s.selected = resolve_signal(m, kSelectedSourceSignal);
    }
  }
}

DecodeResult GroundSpeed::on_frame(const CanFrame& frame) noexcept {
  DecodeResult r = DecodeResult::NotMine;
  if (!frame.error && !frame.remote && frame.extended) {
    const uint32_t pgn = j1939::pgn(frame.id);
    for (std::size_t i = 0; i < source_count_; ++i) {
      if (sources_[i].pgn == pgn) {
        r = decode_source(sources_[i], frame);
        break;
      }
    }
  }
  counters_.count(r);
  return r;
}

DecodeResult GroundSpeed::decode_source(Source& s, const CanFrame& frame) noexcept {
  // A stranger's frame says nothing about our source; the source's own bad frame withdraws it.
  if (!s.any_source && j1939::source_address(frame.id) != s.source_address) return DecodeResult::WrongSource;
  const DecodeResult r = decode_sample(s, frame);
  s.rejected = r != DecodeResult::Accepted;
  return r;
}

DecodeResult GroundSpeed::decode_sample(Source& s, const CanFrame& frame) const noexcept {
  if (frame.dlc != s.dlc) return DecodeResult::WrongDlc;
  const Decoded speed = decode(s.speed, frame);
  if (speed.status == CodecStatus::MuxMismatch) return DecodeResult::MuxMismatch;
  if (speed.status != CodecStatus::Ok) return DecodeResult::WrongDlc;
  switch (j1939::classify(speed.bits, s.speed.field.length)) {
    case j1939::Range::NotAvailable: return DecodeResult::NotAvailable;
    case j1939::Range::Error: return DecodeResult::ErrorIndicator;
    case j1939::Range::Reserved: return DecodeResult::OutOfRange;
    case j1939::Range::Valid: break;
  }
  TravelDirection dir = TravelDirection::Unknown;
  if (s.direction.valid()) {
    const Decoded d = decode(s.direction, frame);
    if (d.bits == 0b00) dir = TravelDirection::Reverse;
    if (d.bits == 0b01) dir = TravelDirection::Forward;
    if (d.bits == 0b10) return DecodeResult::BadDirection;
  }
  if (dir == TravelDirection::Unknown && require_direction_) return DecodeResult::BadDirection;
  GroundSpeedSample sample;
  sample.speed_mps = dir == TravelDirection::Reverse ? -speed.value : speed.value;
  sample.direction = dir;
  sample.source = s.kind;
  sample.timestamp_ns = frame.timestamp_ns;
  if (s.selected.valid()) sample.selected_source = static_cast<int>(decode(s.selected, frame).bits);
  s.latest = sample;
  s.fresh.mark(frame.timestamp_ns);
  return DecodeResult::Accepted;
}

bool GroundSpeed::serves(const Source& s, int64_t now_ns) const noexcept {
  return !s.rejected && !s.fresh.is_stale(now_ns, stale_after_ns_);
}

std::optional<GroundSpeedSample> GroundSpeed::latest(int64_t now_ns) const noexcept {
  for (std::size_t i = 0; i < source_count_; ++i) {
    if (serves(sources_[i], now_ns)) return sources_[i].latest;
  }
  return std::nullopt;
}

std::optional<GroundSpeedSample> GroundSpeed::fresh_from(SpeedSource source,
                                                         int64_t now_ns) const noexcept {
  for (std::size_t i = 0; i < source_count_; ++i) {
    if (sources_[i].kind == source) {
      return serves(sources_[i], now_ns) ? sources_[i].latest : std::nullopt;
    }
  }
  return std::nullopt;
}

std::optional<GroundSpeedSample> GroundSpeed::latest_from(SpeedSource source) const noexcept {
  for (std::size_t i = 0; i < source_count_; ++i) {
    if (sources_[i].kind == source) return sources_[i].latest;
  }
  return std::nullopt;
}

int64_t GroundSpeed::age_ns(int64_t now_ns) const noexcept {
  for (std::size_t i = 0; i < source_count_; ++i) {
    if (serves(sources_[i], now_ns)) return sources_[i].fresh.age_ns(now_ns);
  }
  return kNeverNs;
}

GroundSpeedEmulator::GroundSpeedEmulator(const DbcDatabase& db, const GroundSpeedConfig& config) {
  check_sources(config);
  for (const auto& sc : config.sources) {
    const DbcMessage& m = j1939_message(db, sc);
    Source& s = sources_[source_count_++];
    s.kind = sc.source;
    s.message = resolve_message(m);
    s.message.id = j1939::with_source_address(m.id, configured_sa(m, sc));
    s.speed = resolve_signal(m, sc.speed_signal);
    if (!sc.direction_signal.empty()) s.direction = resolve_signal(m, sc.direction_signal);
  }
}

const GroundSpeedEmulator::Source* GroundSpeedEmulator::find(SpeedSource source) const noexcept {
  for (std::size_t i = 0; i < source_count_; ++i) {
    if (sources_[i].kind == source) return &sources_[i];
  }
  return nullptr;
}

CodecStatus GroundSpeedEmulator::encode(SpeedSource source, double speed_mps, CanFrame& out) const noexcept {
  if (!std::isfinite(speed_mps)) return CodecStatus::NotFinite;
  const Source* s = find(source);
  if (s == nullptr) return CodecStatus::ShortFrame;
  CanFrame f = s->message.make_frame(0xFF);
  const CodecStatus st = spray::can::encode(s->speed, std::fabs(speed_mps), f);
  if (s->direction.valid()) (void)spray::can::encode_bits(s->direction, speed_mps < 0.0 ? 0b00 : 0b01, f);
  out = f;
  return st;
}

CodecStatus GroundSpeedEmulator::encode_bits(SpeedSource source, uint64_t speed_bits, uint64_t direction_bits,
                                             CanFrame& out) const noexcept {
  const Source* s = find(source);
  if (s == nullptr) return CodecStatus::ShortFrame;
  CanFrame f = s->message.make_frame(0xFF);
  (void)spray::can::encode_bits(s->speed, speed_bits, f);
  if (s->direction.valid()) (void)spray::can::encode_bits(s->direction, direction_bits, f);
  out = f;
  return CodecStatus::Ok;
}

}  // namespace spray::can
