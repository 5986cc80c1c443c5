#include "spray/sim/simulated_rig_nodes.hpp"

#include <algorithm>
#include <cmath>

#include "spray/can/devices/canopen.hpp"
#include "spray/can/signal_codec.hpp"

namespace spray::sim {
namespace {

can::MessageRef message_for(const can::DbcDatabase& db, const std::string& name, int node_id,
                            const std::string& what) {
  can::MessageRef m = can::resolve_message(db, name);
  return node_id >= 0 ? can::with_canopen_node(m, node_id, what) : m;
}

// An encoder wrote the frame (a clamped value is still a frame a real node would send).
bool sent_ok(can::CodecStatus st) noexcept {
  return st == can::CodecStatus::Ok || st == can::CodecStatus::Clamped;
}

}  // namespace

SimulatedRigNodes::SimulatedRigNodes(const can::DbcDatabase& db,
                                     const SimulatedRigNodesConfig& config, Plant& plant,
                                     can::CanBus& bus)
    : cfg_(config),
      plant_(plant),
      bus_(bus),
      transducer_(db, config.pressure),
      speed_ecu_(db, config.speed),
      valve_(db, config.valve),
      section_codec_(db, config.sections),
      section_cmd_msg_(message_for(db, config.sections.command_message, config.sections.node_id,
                                   "section command")),
      section_fb_msg_(message_for(db, config.sections.feedback_message, config.sections.node_id,
                                  "section feedback")),
      section_cmd_sig_(can::resolve_signal(db, config.sections.command_message,
                                           config.sections.command_signal)),
      section_fb_sig_(can::resolve_signal(db, config.sections.feedback_message,
                                          config.sections.feedback_signal)),
      section_heartbeat_(db, config.sections.heartbeat, config.sections.node_id) {
  for (const auto& src : config.speed.sources) {
    if (src.source != can::SpeedSource::MachineSelected) continue;
    const can::DbcMessage* m = db.find_message(src.message);
    if (m != nullptr && m->find_signal("MachineSelectedSpeedSource") != nullptr)
      selected_source_sig_ = can::resolve_signal(*m, "MachineSelectedSpeedSource");
  }
}

void SimulatedRigNodes::send_ground_speed(can::SpeedSource source, bool available,
                                          double speed_mps, bool reverse,
                                          int selected_source) noexcept {
  const uint64_t speed_bits =
      available ? static_cast<uint64_t>(std::llround(std::fabs(speed_mps) / 0.001)) : 0xFFFF;
  can::CanFrame f{};
  if (!sent_ok(speed_ecu_.encode_bits(source, std::min<uint64_t>(speed_bits, 0xFFFF),
                                      reverse ? 0b00 : 0b01, f)))
    return;
  if (source == can::SpeedSource::MachineSelected && selected_source_sig_.valid() &&
      selected_source >= 0)
    can::encode_bits(selected_source_sig_, static_cast<uint64_t>(selected_source), f);
  send(f);
}

bool SimulatedRigNodes::due(int64_t now_ns, int64_t& next_ns, int period_ms) const noexcept {
  if (period_ms <= 0 || now_ns < next_ns) return false;
  const int64_t period_ns = int64_t{period_ms} * 1'000'000;
  // Keep the grid; after a pause, resume from now rather than bursting the missed frames.
  next_ns += period_ns;
  if (next_ns <= now_ns) next_ns = now_ns + period_ns;
  return true;
}

void SimulatedRigNodes::send(const can::CanFrame& f) noexcept {
  if (bus_.send(f) == can::SendResult::Ok)
    ++stats_.frames_sent;
  else
    ++stats_.frames_dropped;
}

void SimulatedRigNodes::step(int64_t now_ns, double dt_s, double wheel_speed_mps,
                             bool reverse) noexcept {
  if (!started_) {
    started_ = true;
    next_pressure_ns_ = next_speed_ns_ = next_heartbeat_ns_ = next_valve_status_ns_ =
        next_section_fb_ns_ = now_ns;
  }
  // 1. Commands from the controller. service(): after a link-down the nodes reopen as the
  //    daemon does (otherwise they stay silent for good).
  bus_.service(now_ns);
  std::array<can::CanFrame, 64> rx{};
  for (;;) {
    const std::size_t n = bus_.receive(rx);
    for (std::size_t i = 0; i < n; ++i) {
      const can::CanFrame& f = rx[i];
      if (faults_.valve_ignores_commands) continue;
      if (valve_.on_frame(f) == can::DecodeResult::Accepted) {
        ++stats_.commands_received;
        continue;
      }
      if (section_cmd_msg_.matches(f)) {
        const can::Decoded d = can::decode(section_cmd_sig_, f);
        if (d.status == can::CodecStatus::Ok) section_cmd_ = d.bits;
      }
    }
    if (n < rx.size()) break;
  }

  // 2. The valve node drives the motor with the last command, and stops it by itself when
  //    commands stop (rigs.md: 50 ms).
  const auto cmd = valve_.latest_command();
  const bool timed_out = !cmd.has_value() || valve_.is_command_timed_out(now_ns);
  if (timed_out && !timed_out_ && cmd.has_value()) ++stats_.command_timeouts;
  timed_out_ = timed_out;
  motor_enabled_ = !timed_out && cmd->enable && !faults_.valve_ignores_commands;
  motor_v_ = motor_enabled_ ? cmd->output : 0.0;
  if (!std::isfinite(motor_v_)) motor_v_ = 0.0;

  plant_.set_sections(section_cmd_);
  plant_.step(faults_.valve_stuck ? 0.0 : motor_v_, dt_s);
  distance_m_ += std::fabs(wheel_speed_mps) * dt_s;

  // 3. Frames that are due.
  can::CanFrame f{};
  if (due(now_ns, next_pressure_ns_, cfg_.pressure_period_ms) && !faults_.pressure_silent) {
    if (faults_.pressure_nan) {
      send(transducer_.encode_pdo_bits(0x7FC00000u));  // IEEE 754 quiet NaN as the process value
    } else {
      if (sent_ok(transducer_.encode_pdo(
              plant_.measured_pressure_bar() + faults_.pressure_offset_bar, f)))
        send(f);
    }
  }
  if (due(now_ns, next_speed_ns_, cfg_.speed_period_ms) && !faults_.speed_silent) {
    const uint64_t dir_bits = reverse ? 0b00 : 0b01;
    const uint64_t speed_bits =
        faults_.speed_not_available
            ? 0xFFFF
            : static_cast<uint64_t>(std::llround(std::fabs(wheel_speed_mps) / 0.001));
    f = can::CanFrame{};
    if (sent_ok(speed_ecu_.encode_bits(cfg_.speed_source, speed_bits, dir_bits, f))) {
      if (faults_.speed_source_address >= 0 && f.extended)
        f.id = (f.id & ~0xFFu) | static_cast<uint32_t>(faults_.speed_source_address & 0xFF);
      send(f);
    }
  }
  if (due(now_ns, next_heartbeat_ns_, cfg_.heartbeat_period_ms)) {
    send(transducer_.encode_heartbeat(can::NmtState::Operational));
    if (!faults_.valve_heartbeat_silent && !faults_.valve_ignores_commands)
      send(valve_.encode_heartbeat(can::NmtState::Operational));
    if (section_heartbeat_.enabled()) send(section_heartbeat_.encode(can::NmtState::Operational));
  }
  if (due(now_ns, next_valve_status_ns_, cfg_.valve_status_period_ms) &&
      !faults_.valve_ignores_commands) {
    can::ValveStatus st{};
    st.output = motor_v_;
    st.enabled = motor_enabled_;
    st.stopped_by_timeout = timed_out && cmd.has_value();
    st.alive_counter = cmd.has_value() ? cmd->alive_counter : 0;
    st.timestamp_ns = now_ns;
    f = can::CanFrame{};
    if (sent_ok(valve_.encode_status(st, f))) send(f);
  }
  if (due(now_ns, next_section_fb_ns_, cfg_.section_feedback_period_ms)) {
    f = section_fb_msg_.make_frame();
    const SectionMask fb = faults_.section_stuck_mask >= 0
                               ? static_cast<SectionMask>(faults_.section_stuck_mask)
                            : plant_.section_feedback();  // end positions (section_valves.hpp)
    can::encode_bits(section_fb_sig_, fb, f);  // masked to the signal's length
    send(f);
  }
}

}  // namespace spray::sim
