// Look-ups on the DBC model (configuration time).
#include "spray/can/dbc.hpp"

namespace spray::can {

const std::string* DbcSignal::value_text(int64_t raw) const {
  for (const auto& v : values) {
    if (v.value == raw) return &v.text;
  }
  return nullptr;
}

const DbcSignal* DbcMessage::find_signal(std::string_view signal_name) const {
  for (const auto& s : signals) {
    if (s.name == signal_name) return &s;
  }
  return nullptr;
}

const DbcSignal* DbcMessage::multiplexor() const {
  for (const auto& s : signals) {
    if (s.mux_role == MuxRole::Multiplexor) return &s;
  }
  return nullptr;
}

const DbcMessage* DbcDatabase::find_message(std::string_view message_name) const {
  for (const auto& m : messages) {
    if (m.name == message_name) return &m;
  }
  return nullptr;
}

const DbcMessage* DbcDatabase::find_message(uint32_t id, bool extended) const {
  for (const auto& m : messages) {
    if (m.id == id && m.extended == extended) return &m;
  }
  return nullptr;
}

DbcError::DbcError(std::string file, int line, const std::string& message)
    : std::runtime_error(file + ":" + std::to_string(line) + ": " + message),
      file_(std::move(file)),
      line_(line),
      message_(message) {}

std::vector<CanFilter> receive_filters(const DbcDatabase& db, std::string_view own_node) {
  std::vector<CanFilter> f;
  for (const auto& m : db.messages) {
    if (m.transmitter == own_node) continue;
    f.push_back(m.extended ? CanFilter::ext_ignoring_source(m.id) : CanFilter::exact_std(m.id));
  }
  return f;
}

}  // namespace spray::can
