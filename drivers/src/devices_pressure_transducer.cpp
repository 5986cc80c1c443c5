#include "spray/can/devices/pressure_transducer.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <stdexcept>

namespace spray::can {

double to_bar_factor(PressureUnit unit) noexcept {
  switch (unit) {
    case PressureUnit::Bar: return 1.0;
    case PressureUnit::MilliBar: return 1e-3;
    case PressureUnit::KPa: return 1e-2;
    case PressureUnit::MPa: return 10.0;
    case PressureUnit::Pa: return 1e-5;
    case PressureUnit::Psi: return 0.0689475729316836;  // 1 psi = 6894.757 Pa
    case PressureUnit::FromDbc: return 0.0;
  }
  return 0.0;
}

PressureUnit parse_pressure_unit(const std::string& text) {
  std::string t = text;
  std::transform(t.begin(), t.end(), t.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (t == "bar") return PressureUnit::Bar;
  if (t == "mbar") return PressureUnit::MilliBar;
  if (t == "kpa") return PressureUnit::KPa;
  if (t == "mpa") return PressureUnit::MPa;
  if (t == "pa") return PressureUnit::Pa;
  if (t == "psi") return PressureUnit::Psi;
  throw std::invalid_argument("pressure unit '" + text + "' is not one of bar, mbar, kPa, MPa, Pa, psi");
}

namespace {

double resolve_to_bar(const DbcDatabase& db, const PressureTransducerConfig& c) {
  if (c.unit != PressureUnit::FromDbc) return to_bar_factor(c.unit);
  const DbcSignal* s = db.find_message(c.pdo_message)->find_signal(c.pressure_signal);
  try {
    return to_bar_factor(parse_pressure_unit(s->unit));
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("pressure_transducer.unit: DBC signal '" + c.pressure_signal + "' has " +
                                e.what() + "; set the unit explicitly");
  }
}

}  // namespace

PressureTransducer::PressureTransducer(const DbcDatabase& db, const PressureTransducerConfig& config)
    : pdo_(with_canopen_node(resolve_message(db, config.pdo_message), config.node_id, "pressure_transducer")),
      pressure_(resolve_signal(db, config.pdo_message, config.pressure_signal)),
      to_bar_(resolve_to_bar(db, config)),
      min_valid_bar_(config.min_valid_bar),
      max_valid_bar_(config.max_valid_bar),
      stale_after_ns_(ms_to_ns(config.stale_after_ms)),
      heartbeat_(db, config.heartbeat, config.node_id) {
  if (!(config.min_valid_bar < config.max_valid_bar)) {
    throw std::invalid_argument("pressure_transducer.min_valid_bar must be below max_valid_bar");
  }
  if (config.stale_after_ms <= 0) throw std::invalid_argument("pressure_transducer.stale_after_ms must be > 0");
  if (config.error_raw_values.size() > error_codes_.size()) {
    throw std::invalid_argument("pressure_transducer.error_raw_values holds at most 4 codes");
  }
  for (const int64_t v : config.error_raw_values) error_codes_[error_code_count_++] = v;
}

DecodeResult PressureTransducer::on_frame(const CanFrame& frame) noexcept {
  DecodeResult r = DecodeResult::NotMine;
  if (pdo_.matches(frame)) {
    r = on_pdo(frame);
  } else if (heartbeat_.enabled() && heartbeat_.message().matches(frame)) {
    r = heartbeat_.on_frame(frame);
  }
  counters_.count(r);
  return r;
}

DecodeResult PressureTransducer::on_pdo(const CanFrame& frame) noexcept {
  if (frame.dlc != pdo_.dlc) return DecodeResult::WrongDlc;
  const Decoded d = decode(pressure_, frame);
  if (d.status == CodecStatus::NotFinite) return DecodeResult::NotFinite;
  if (d.status == CodecStatus::MuxMismatch) return DecodeResult::MuxMismatch;
  if (d.status != CodecStatus::Ok) return DecodeResult::WrongDlc;
  if (pressure_.value_type == ValueType::Integer) {
    const int64_t raw = bits_to_integer(pressure_, d.bits);
    for (std::size_t i = 0; i < error_code_count_; ++i) {
      if (error_codes_[i] == raw) return DecodeResult::ErrorIndicator;
    }
  }
  const double bar = d.value * to_bar_;
  if (!std::isfinite(bar)) return DecodeResult::NotFinite;
  if (bar < min_valid_bar_ || bar > max_valid_bar_) return DecodeResult::OutOfRange;
  latest_ = PressureSample{bar, frame.timestamp_ns};
  fresh_.mark(frame.timestamp_ns);
  return DecodeResult::Accepted;
}

PressureTransducerEmulator::PressureTransducerEmulator(const DbcDatabase& db, const PressureTransducerConfig& config)
    : pdo_(with_canopen_node(resolve_message(db, config.pdo_message), config.node_id, "pressure_transducer")),
      pressure_(resolve_signal(db, config.pdo_message, config.pressure_signal)),
      to_bar_(resolve_to_bar(db, config)),
      heartbeat_(db, config.heartbeat, config.node_id) {}

CodecStatus PressureTransducerEmulator::encode_pdo(double pressure_bar, CanFrame& out) const noexcept {
  CanFrame f = pdo_.make_frame();
  const CodecStatus st = encode(pressure_, pressure_bar / to_bar_, f);
  if (st == CodecStatus::Ok || st == CodecStatus::Clamped) out = f;
  return st;
}

CanFrame PressureTransducerEmulator::encode_pdo_bits(uint64_t raw_bits) const noexcept {
  CanFrame f = pdo_.make_frame();
  (void)encode_bits(pressure_, raw_bits, f);
  return f;
}

}  // namespace spray::can
