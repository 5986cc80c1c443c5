#pragma once
// The in-memory model of a Vector DBC file (messages, signals, value tables, attributes).
// Configuration-time data: it allocates freely. The per-frame path uses SignalRef
// (signal_codec.hpp), resolved once from this model.
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "spray/can/can_filter.hpp"

namespace spray::can {

enum class ByteOrder : uint8_t {
  Intel,     // @1: little endian, start bit = LSB
  Motorola,  // @0: big endian, start bit = MSB in DBC "sawtooth" numbering
};

enum class ValueType : uint8_t {
  Integer,  // signed or unsigned by DbcSignal::is_signed
  Float32,  // SIG_VALTYPE_ ... : 1
  Float64,  // SIG_VALTYPE_ ... : 2
};

enum class MuxRole : uint8_t {
  None,
  Multiplexor,  // "M"
  Multiplexed,  // "m<n>": present only when the multiplexor's raw value is n
};

struct DbcValueDescription {
  int64_t value = 0;
  std::string text;
};

struct DbcSignal {
  std::string name;
  uint16_t start_bit = 0;  // exactly as written in the DBC
  uint16_t length = 0;     // bits, 1..64
  ByteOrder byte_order = ByteOrder::Intel;
  bool is_signed = false;
  ValueType value_type = ValueType::Integer;
  double factor = 1.0;
  double offset = 0.0;
  double minimum = 0.0;  // physical; minimum == maximum means "no range given"
  double maximum = 0.0;
  std::string unit;
  std::vector<std::string> receivers;
  MuxRole mux_role = MuxRole::None;
  uint64_t mux_value = 0;  // for MuxRole::Multiplexed
  std::vector<DbcValueDescription> values;  // VAL_
  std::string comment;                      // CM_ SG_
  int line = 0;                             // where it was defined (diagnostics)

  bool has_range() const { return minimum < maximum; }
  // Text of a VAL_ entry, or nullptr.
  const std::string* value_text(int64_t raw) const;
};

struct DbcAttributeValue {
  std::string name;
  std::optional<double> number;  // numeric attributes (INT, HEX, FLOAT, ENUM index)
  std::string text;              // STRING attributes
};

struct DbcMessage {
  uint32_t id = 0;        // without the DBC's bit-31 extended flag
  bool extended = false;  // DBC id had bit 31 set
  std::string name;
  uint8_t dlc = 0;  // bytes
  std::string transmitter;
  std::vector<DbcSignal> signals;
  std::string comment;                        // CM_ BO_
  std::vector<DbcAttributeValue> attributes;  // BA_ ... BO_
  std::optional<int> cycle_time_ms;           // GenMsgCycleTime (explicit or BA_DEF_DEF_ default)
  int line = 0;

  const DbcSignal* find_signal(std::string_view signal_name) const;
  const DbcSignal* multiplexor() const;
  // The id as a DBC writes it (bit 31 set for extended frames).
  uint32_t dbc_id() const { return extended ? (id | 0x80000000U) : id; }
};

struct DbcAttributeDefault {
  std::string object_type;  // "", "BU_", "BO_", "SG_", "EV_"
  std::string name;
  std::optional<double> number;
  std::string text;
};

struct DbcDatabase {
  std::string version;
  std::vector<std::string> nodes;  // BU_
  std::vector<DbcMessage> messages;
  std::vector<DbcAttributeDefault> attribute_defaults;  // BA_DEF_ + BA_DEF_DEF_
  std::string filename;

  const DbcMessage* find_message(std::string_view message_name) const;
  const DbcMessage* find_message(uint32_t id, bool extended) const;
};

// Receive filters for the node `own_node` of the database: every message another node sends (a
// J1939 PGN from any source address; the source is checked by the device that decodes it).
std::vector<CanFilter> receive_filters(const DbcDatabase& db, std::string_view own_node);

// A DBC file is malformed. what() is "file:line: message".
class DbcError : public std::runtime_error {
 public:
  DbcError(std::string file, int line, const std::string& message);
  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& message() const { return message_; }

 private:
  std::string file_;
  int line_;
  std::string message_;
};

}  // namespace spray::can
