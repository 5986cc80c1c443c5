#include "spray/can/devices/section_valves.hpp"

#include <stdexcept>

namespace spray::can {
namespace {

SectionBits section_mask(const SectionValvesConfig& c, const SignalRef& command, const SignalRef& feedback) {
  if (c.section_count < 1 || c.section_count > kMaxSectionBits || c.section_count > command.field.length ||
      c.section_count > feedback.field.length) {
    throw std::invalid_argument("section_valves.section_count must be 1..64 and fit the DBC mask signals (" +
                                std::to_string(command.field.length) + " and " + std::to_string(feedback.field.length) +
                                " bits), got " + std::to_string(c.section_count));
  }
  return c.section_count == kMaxSectionBits ? ~SectionBits{0} : (SectionBits{1} << c.section_count) - 1U;
}

MessageRef node_message(const DbcDatabase& db, const std::string& name, int node_id) {
  return with_canopen_node(resolve_message(db, name), node_id, "section_valves");
}

// Shared decode of a mask frame: DLC and bits beyond the configured sections.
DecodeResult decode_mask(const MessageRef& m, const SignalRef& s, SectionBits valid, const CanFrame& f,
                         SectionBits& mask) noexcept {
  if (f.dlc != m.dlc) return DecodeResult::WrongDlc;
  const Decoded d = decode(s, f);
  if (d.status != CodecStatus::Ok) return DecodeResult::WrongDlc;
  if ((d.bits & ~valid) != 0) return DecodeResult::OutOfRange;
  mask = d.bits;
  return DecodeResult::Accepted;
}

}  // namespace

SectionValves::SectionValves(const DbcDatabase& db, const SectionValvesConfig& c)
    : command_msg_(node_message(db, c.command_message, c.node_id)),
      command_(resolve_signal(db, c.command_message, c.command_signal)),
      feedback_msg_(node_message(db, c.feedback_message, c.node_id)),
      feedback_sig_(resolve_signal(db, c.feedback_message, c.feedback_signal)),
      valid_mask_(section_mask(c, command_, feedback_sig_)),
      stale_after_ns_(ms_to_ns(c.feedback_stale_after_ms)),
      heartbeat_(db, c.heartbeat, c.node_id) {
  if (c.feedback_stale_after_ms <= 0) throw std::invalid_argument("section_valves.feedback_stale_after_ms must be > 0");
}

CodecStatus SectionValves::encode_command(SectionBits mask, int64_t now_ns, CanFrame& out) noexcept {
  const CodecStatus st = (mask & ~valid_mask_) != 0 ? CodecStatus::Clamped : CodecStatus::Ok;
  commanded_ = mask & valid_mask_;
  CanFrame f = command_msg_.make_frame();
  (void)encode_bits(command_, commanded_, f);
  out = f;
  update_mismatch(now_ns);
  return st;
}

DecodeResult SectionValves::on_frame(const CanFrame& frame) noexcept {
  DecodeResult r = DecodeResult::NotMine;
  if (feedback_msg_.matches(frame)) {
    SectionBits mask = 0;
    r = decode_mask(feedback_msg_, feedback_sig_, valid_mask_, frame, mask);
    if (r == DecodeResult::Accepted) {
      feedback_ = mask;
      fresh_.mark(frame.timestamp_ns);
      update_mismatch(frame.timestamp_ns);
    }
  } else if (heartbeat_.enabled() && heartbeat_.message().matches(frame)) {
    r = heartbeat_.on_frame(frame);
  }
  counters_.count(r);
  return r;
}

SectionBits SectionValves::mismatch_mask() const noexcept {
  return feedback_ ? (*feedback_ ^ commanded_) & valid_mask_ : 0;
}

void SectionValves::update_mismatch(int64_t now_ns) noexcept {
  if (mismatch_mask() == 0) {
    mismatch_since_.reset();
  } else if (!mismatch_since_) {
    mismatch_since_ = now_ns;
  }
}

int64_t SectionValves::mismatch_duration_ns(int64_t now_ns) const noexcept {
  if (!mismatch_since_) return 0;
  return now_ns > *mismatch_since_ ? now_ns - *mismatch_since_ : 0;
}

SectionValvesEmulator::SectionValvesEmulator(const DbcDatabase& db, const SectionValvesConfig& c)
    : command_msg_(node_message(db, c.command_message, c.node_id)),
      command_(resolve_signal(db, c.command_message, c.command_signal)),
      feedback_msg_(node_message(db, c.feedback_message, c.node_id)),
      feedback_sig_(resolve_signal(db, c.feedback_message, c.feedback_signal)),
      valid_mask_(section_mask(c, command_, feedback_sig_)),
      heartbeat_(db, c.heartbeat, c.node_id) {}

DecodeResult SectionValvesEmulator::on_frame(const CanFrame& frame) noexcept {
  DecodeResult r = DecodeResult::NotMine;
  if (command_msg_.matches(frame)) {
    SectionBits mask = 0;
    r = decode_mask(command_msg_, command_, valid_mask_, frame, mask);
    if (r == DecodeResult::Accepted) {
      last_command_ = mask;
      fresh_.mark(frame.timestamp_ns);
    }
  }
  counters_.count(r);
  return r;
}

CodecStatus SectionValvesEmulator::encode_feedback(SectionBits mask, CanFrame& out) const noexcept {
  CanFrame f = feedback_msg_.make_frame();
  (void)encode_bits(feedback_sig_, mask, f);  // all bits as given: lets a test inject stray ones
  out = f;
  return CodecStatus::Ok;
}

}  // namespace spray::can
