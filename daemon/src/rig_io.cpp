#include "spray/daemon/rig_io.hpp"

#include <cmath>

namespace spray::daemon {

RigIo::RigIo(const can::DbcDatabase& db, const RigIoConfig& config, can::CanBus& bus)
    : cfg_(config),
      bus_(bus),
      transducer_(db, config.pressure),
      speed_(db, config.speed),
      valve_(db, config.valve),
      sections_(db, config.sections) {
  if (config.send_status) status_codec_.emplace(db, config.status);
}

const RigInputs& RigIo::poll(int64_t now_ns) noexcept {
  bus_.service(now_ns);
  in_.pressure_new = false;
  in_.frames_this_cycle = 0;
  for (;;) {
    const std::size_t n = bus_.receive(rx_);
    in_.frames_this_cycle += n;
    for (std::size_t i = 0; i < n; ++i) {
      const can::CanFrame& f = rx_[i];
      if (f.error) continue;  // counted by the bus driver, reflected in its state
      // Each device claims its own ids; the first that does not answer NotMine owns the frame.
      const can::DecodeResult p = transducer_.on_frame(f);
      if (p != can::DecodeResult::NotMine) {
        if (transducer_.pdo_message().matches(f)) {
          pressure_frame_.mark(now_ns);
          pressure_last_ok_ = p == can::DecodeResult::Accepted;
          if (const auto s = transducer_.latest(); s && pressure_last_ok_) {
            in_.pressure_new = true;
            in_.pressure_bar = s->pressure_bar;
            in_.pressure_rx_ns = f.timestamp_ns != 0 ? f.timestamp_ns : now_ns;
            latency_rx_ns_ = in_.pressure_rx_ns;  // the latest sample is the one the law uses
          }
        }
        continue;
      }
      const can::DecodeResult v = speed_.on_frame(f);
      if (v != can::DecodeResult::NotMine) {
        // A speed PGN from another source address is not this rig's speed: if nothing else
        // comes, the speed goes stale rather than being judged by a stranger's frames.
        if (v != can::DecodeResult::WrongSource) {
          speed_frame_.mark(now_ns);
          speed_last_ok_ = v == can::DecodeResult::Accepted;
        }
        continue;
      }
      if (valve_.on_frame(f) != can::DecodeResult::NotMine) continue;
      if (sections_.on_frame(f) != can::DecodeResult::NotMine) continue;
      ++unknown_frames_;
    }
    if (n < rx_.size()) break;
  }
  in_.pressure_age_ns = pressure_frame_.age_ns(now_ns);
  in_.pressure_valid = pressure_last_ok_;
  in_.speed = speed_.latest(now_ns);
  in_.speed_age_ns = speed_frame_.age_ns(now_ns);
  // A frame from a lower-priority source may be rejected while a better one is fresh.
  in_.speed_valid = speed_last_ok_ || in_.speed.has_value();
  in_.valve_heartbeat_age_ns = valve_.heartbeat().enabled() ? valve_.heartbeat_age_ns(now_ns)
                                                            : valve_.age_ns(now_ns);
  in_.sections_fb_mask = sections_.feedback().value_or(0);
  in_.bus_state = bus_.state();
  return in_;
}

void RigIo::send_valve(double volts, bool enable) noexcept {
  can::CanFrame f{};
  if (!std::isfinite(volts)) {
    volts = 0.0;
    enable = false;
  }
  if (valve_.encode_command(volts, enable, f) == can::CodecStatus::ShortFrame) return;
  const can::SendResult sent = bus_.send(f);
  // One sample per new pressure sample, for the first command sent after it (not the safe stop
  // at shutdown, nor the cycles that reuse an old sample); a dropped frame commanded nothing.
  if (latency_clock_ != nullptr && latency_rx_ns_ >= 0 && sent == can::SendResult::Ok)
    sensor_to_command_.record(latency_clock_->now_ns() - latency_rx_ns_);
  latency_rx_ns_ = -1;
}

void RigIo::send_sections(SectionMask mask, int64_t now_ns) noexcept {
  const bool changed = mask != last_section_mask_;
  if (!changed && now_ns < next_section_ns_) return;
  can::CanFrame f{};
  if (sections_.encode_command(mask, now_ns, f) !=
      can::CodecStatus::ShortFrame)
    bus_.send(f);
  last_section_mask_ = mask;
  next_section_ns_ = now_ns + int64_t{cfg_.section_command_period_ms} * 1'000'000;
}

void RigIo::send_status(const can::RigStatus& status, int64_t now_ns) noexcept {
  if (!status_codec_ || now_ns < next_status_ns_) return;
  next_status_ns_ = now_ns + int64_t{cfg_.status_period_ms} * 1'000'000;
  can::CanFrame f{};
  if (status_codec_->encode(status, f) != can::CodecStatus::ShortFrame) bus_.send(f);
}

uint64_t RigIo::decode_rejects() const noexcept {
  return transducer_.counters().rejected() + speed_.counters().rejected() +
         valve_.counters().rejected() + sections_.counters().rejected();
}

}  // namespace spray::daemon
