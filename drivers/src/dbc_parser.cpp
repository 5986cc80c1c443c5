// Vector DBC parser: a small lexer and a keyword-driven recursive-descent parser.
// No packaged C++ DBC library exists, so this is the one place where hand-writing is right.
#include "spray/can/dbc_parser.hpp"

#include <algorithm>
#include <iterator>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

namespace spray::can {
namespace {

constexpr uint32_t kExtendedFlag = 0x80000000U;
// Vector's pseudo message holding signals that belong to no message.
constexpr uint32_t kIndependentSignalsId = 0xC0000000U;

enum class TokenKind : uint8_t { Identifier, Number, String, Punct, End };

struct Token {
  TokenKind kind = TokenKind::End;
  std::string text;  // identifier/number spelling, string contents (unescaped), punct char
  int line = 0;
  int column = 0;  // 0 = first character of its line
};

std::string describe(const Token& t) {
  switch (t.kind) {
    case TokenKind::End: return "end of file";
    case TokenKind::String: return "string \"" + t.text + "\"";
    default: return "'" + t.text + "'";
  }
}

bool is_ident_start(char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || c == '_'; }
bool is_digit(char c) { return c >= '0' && c <= '9'; }
bool is_ident_char(char c) { return is_ident_start(c) || is_digit(c); }

class Lexer {
 public:
  Lexer(std::string_view text, const std::string& file) : text_(text), file_(file) {}

  std::vector<Token> run() {
    std::vector<Token> out;
    while (true) {
      skip_space();
      Token t;
      t.line = line_;
      t.column = static_cast<int>(pos_ - line_start_);
      if (pos_ >= text_.size()) {
        t.kind = TokenKind::End;
        out.push_back(std::move(t));
        return out;
      }
      const char c = text_[pos_];
      if (is_ident_start(c)) {
        const std::size_t b = pos_;
        while (pos_ < text_.size() && is_ident_char(text_[pos_])) ++pos_;
        t.kind = TokenKind::Identifier;
        t.text = std::string(text_.substr(b, pos_ - b));
      } else if (starts_number()) {
        t.kind = TokenKind::Number;
        t.text = lex_number();
      } else if (c == '"') {
        t.kind = TokenKind::String;
        t.text = lex_string(t.line);
      } else if (std::string_view(":;|@()[],+-").find(c) != std::string_view::npos) {
        t.kind = TokenKind::Punct;
        t.text = std::string(1, c);
        ++pos_;
      } else {
        throw DbcError(file_, line_, "unexpected character '" + std::string(1, c) + "'");
      }
      out.push_back(std::move(t));
    }
  }

 private:
  void skip_space() {
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (c == '\n') {
        ++line_;
        ++pos_;
        line_start_ = pos_;
      } else if (c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v') {
        ++pos_;
      } else if (c == '/' && pos_ + 1 < text_.size() && text_[pos_ + 1] == '/') {
        while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;  // tolerated // comment
      } else {
        return;
      }
    }
  }

  bool starts_number() const {
    auto digit_at = [&](std::size_t i) { return i < text_.size() && is_digit(text_[i]); };
    std::size_t i = pos_;
    if (text_[i] == '+' || text_[i] == '-') ++i;
    if (digit_at(i)) return true;
    return i < text_.size() && text_[i] == '.' && digit_at(i + 1);
  }

  std::string lex_number() {
    const std::size_t b = pos_;
    if (text_[pos_] == '+' || text_[pos_] == '-') ++pos_;
    while (pos_ < text_.size() && (is_digit(text_[pos_]) || text_[pos_] == '.')) ++pos_;
    if (pos_ < text_.size() && (text_[pos_] == 'e' || text_[pos_] == 'E')) {
      std::size_t i = pos_ + 1;
      if (i < text_.size() && (text_[i] == '+' || text_[i] == '-')) ++i;
      if (i < text_.size() && is_digit(text_[i])) {
        pos_ = i;
        while (pos_ < text_.size() && is_digit(text_[pos_])) ++pos_;
      }
    }
    return std::string(text_.substr(b, pos_ - b));
  }

  std::string lex_string(int start_line) {
    std::string s;
    ++pos_;  // opening quote
    while (pos_ < text_.size()) {
      const char c = text_[pos_++];
      if (c == '"') return s;
      if (c == '\\' && pos_ < text_.size() && (text_[pos_] == '"' || text_[pos_] == '\\')) {
        s.push_back(text_[pos_++]);
        continue;
      }
      if (c == '\n') {
        ++line_;
        line_start_ = pos_;
      }
      s.push_back(c);
    }
    throw DbcError(file_, start_line, "unterminated string (missing closing '\"')");
  }

  std::string_view text_;
  const std::string& file_;
  std::size_t pos_ = 0;
  std::size_t line_start_ = 0;
  int line_ = 1;
};

// Section keywords that start a statement (used to detect a missing ';').
constexpr std::string_view kKeywords[] = {
    "VERSION", "NS_", "BS_", "BU_", "BO_", "SG_", "CM_", "BA_DEF_", "BA_DEF_DEF_", "BA_",
    "VAL_", "VAL_TABLE_", "SIG_VALTYPE_", "BO_TX_BU_", "EV_", "ENVVAR_DATA_", "SGTYPE_",
    "SGTYPE_VAL_", "BA_DEF_SGTYPE_", "BA_SGTYPE_", "SIG_TYPE_REF_", "SIG_GROUP_",
    "SG_MUL_VAL_", "BA_DEF_REL_", "BA_REL_", "BA_DEF_DEF_REL_", "BU_SG_REL_", "BU_EV_REL_",
    "BU_BO_REL_", "CAT_DEF_", "CAT_", "FILTER", "NS_DESC_", "SIGTYPE_VALTYPE_"};

bool is_keyword(const Token& t) {
  return t.kind == TokenKind::Identifier &&
         std::find(std::begin(kKeywords), std::end(kKeywords), t.text) != std::end(kKeywords);
}

class Parser {
 public:
  Parser(std::vector<Token> tokens, std::string file) : toks_(std::move(tokens)), file_(std::move(file)) {
    db_.filename = file_;
  }

  DbcDatabase run() {
    while (peek().kind != TokenKind::End) statement();
    finish();
    return std::move(db_);
  }

 private:
  // ---- token helpers ----
  const Token& peek(std::size_t ahead = 0) const {
    return toks_[std::min(pos_ + ahead, toks_.size() - 1)];
  }
  const Token& next() {
    const Token& t = toks_[pos_];
    if (pos_ + 1 < toks_.size()) ++pos_;
    return t;
  }
  [[noreturn]] void fail(const Token& at, const std::string& msg) const {
    throw DbcError(file_, at.line, msg);
  }
  [[noreturn]] void expected(const Token& got, const std::string& what) const {
    fail(got, "expected " + what + ", got " + describe(got));
  }
  bool peek_punct(char c) const { return peek().kind == TokenKind::Punct && peek().text[0] == c; }
  void expect_punct(char c, const std::string& context) {
    const Token& t = next();
    if (t.kind != TokenKind::Punct || t.text[0] != c) expected(t, "'" + std::string(1, c) + "' " + context);
  }
  const Token& expect_kind(TokenKind k, const std::string& what) {
    const Token& t = next();
    if (t.kind != k) expected(t, what);
    return t;
  }
  std::string expect_identifier(const std::string& what) { return expect_kind(TokenKind::Identifier, what).text; }
  std::string expect_string(const std::string& what) { return expect_kind(TokenKind::String, what).text; }

  template <typename Int>
  Int expect_integer(const std::string& what) {
    const Token& t = next();
    Int v{};
    if (t.kind == TokenKind::Number) {
      std::string_view s = t.text;
      if (!s.empty() && s[0] == '+') s.remove_prefix(1);
      const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
      if (r.ec == std::errc() && r.ptr == s.data() + s.size()) return v;
    }
    expected(t, what);
  }
  double expect_double(const std::string& what) {
    const Token& t = next();
    if (t.kind == TokenKind::Number) {
      std::string_view s = t.text;
      if (!s.empty() && s[0] == '+') s.remove_prefix(1);
      double v = 0.0;
      const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
      if (r.ec == std::errc() && r.ptr == s.data() + s.size()) return v;
    }
    expected(t, what);
  }

  // Skips a statement we do not interpret, up to and including its ';'.
  void skip_statement(const Token& start) {
    while (true) {
      const Token& t = peek();
      if (t.kind == TokenKind::End) {
        fail(t, "expected ';' to end the '" + start.text + "' statement begun at line " +
                    std::to_string(start.line) + ", got end of file");
      }
      if (t.column == 0 && t.line != start.line && is_keyword(t)) {
        fail(t, "expected ';' to end the '" + start.text + "' statement begun at line " +
                    std::to_string(start.line) + ", got '" + t.text + "'");
      }
      next();
      if (t.kind == TokenKind::Punct && t.text[0] == ';') return;
    }
  }

  DbcMessage* message_by_dbc_id(const Token& at, uint64_t dbc_id, const std::string& context) {
    const bool ext = (dbc_id & kExtendedFlag) != 0;
    const auto id = static_cast<uint32_t>(dbc_id & ~static_cast<uint64_t>(kExtendedFlag));
    for (auto& m : db_.messages) {
      if (m.id == id && m.extended == ext) return &m;
    }
    if (dbc_id == kIndependentSignalsId) return nullptr;
    fail(at, context + " refers to unknown message id " + std::to_string(dbc_id));
  }

  DbcSignal* signal_in(DbcMessage* m, const Token& at, const std::string& name, const std::string& context) {
    if (m == nullptr) return nullptr;
    for (auto& s : m->signals) {
      if (s.name == name) return &s;
    }
    fail(at, context + " refers to unknown signal '" + name + "' in message '" + m->name + "'");
  }

  // ---- statements ----
  void statement() {
    const Token& kw = next();
    if (kw.kind != TokenKind::Identifier) expected(kw, "a section keyword (BO_, SG_, CM_, ...)");
    const std::string& k = kw.text;
    if (k == "VERSION") {
      db_.version = expect_string("a version string after VERSION");
    } else if (k == "NS_") {
      expect_punct(':', "after NS_");
      // The NS_ list names keywords itself; it ends at BS_ or at the next unindented line.
      while (peek().kind == TokenKind::Identifier && peek().text != "BS_" &&
             (peek().column > 0 || peek().line == kw.line)) {
        next();
      }
    } else if (k == "BS_") {
      expect_punct(':', "after BS_");
      if (peek().kind == TokenKind::Number) {
        expect_integer<uint64_t>("a baud rate");
        expect_punct(':', "after the BS_ baud rate");
        expect_integer<uint64_t>("BTR1");
        expect_punct(',', "between BTR1 and BTR2");
        expect_integer<uint64_t>("BTR2");
      }
    } else if (k == "BU_") {
      expect_punct(':', "after BU_");
      while (peek().kind == TokenKind::Identifier && !is_keyword(peek())) db_.nodes.push_back(next().text);
    } else if (k == "BO_") {
      message(kw);
    } else if (k == "SG_") {
      fail(kw, "SG_ outside of a BO_ message (a signal must follow its BO_ line)");
    } else if (k == "CM_") {
      comment(kw);
    } else if (k == "BA_DEF_") {
      attribute_definition(kw);
    } else if (k == "BA_DEF_DEF_") {
      attribute_default();
    } else if (k == "BA_") {
      attribute_value(kw);
    } else if (k == "VAL_") {
      value_descriptions(kw);
    } else if (k == "SIG_VALTYPE_") {
      signal_value_type();
    } else {
      skip_statement(kw);
    }
  }

  void message(const Token& kw) {
    const Token& id_tok = peek();
    const auto dbc_id = expect_integer<uint64_t>("a message id after BO_");
    const std::string name = expect_identifier("a message name after the BO_ id");
    expect_punct(':', "after the message name");
    const Token& dlc_tok = peek();
    const auto dlc = expect_integer<unsigned>("the message DLC (bytes)");
    const std::string transmitter = expect_identifier("the transmitting node (or Vector__XXX)");

    DbcMessage m;
    m.extended = (dbc_id & kExtendedFlag) != 0;
    m.id = static_cast<uint32_t>(dbc_id & ~static_cast<uint64_t>(kExtendedFlag));
    m.name = name;
    m.transmitter = transmitter;
    m.line = kw.line;
    const bool pseudo = dbc_id == kIndependentSignalsId;
    if (!pseudo) {
      if (dbc_id > 0xFFFFFFFFULL || (m.extended && m.id > 0x1FFFFFFFU) || (!m.extended && m.id > 0x7FFU)) {
        fail(id_tok, "message id " + id_tok.text + " is neither an 11-bit id nor 0x80000000|29-bit id");
      }
      if (dlc > 64) fail(dlc_tok, "message '" + name + "' DLC " + dlc_tok.text + " exceeds 64 bytes");
      for (const auto& other : db_.messages) {
        if (other.id == m.id && other.extended == m.extended) {
          fail(id_tok, "duplicate message id " + id_tok.text + " ('" + name + "' and '" + other.name + "')");
        }
        if (other.name == name) fail(kw, "duplicate message name '" + name + "'");
      }
    }
    m.dlc = static_cast<uint8_t>(dlc);
    while (peek().kind == TokenKind::Identifier && peek().text == "SG_") {
      const Token& sg = next();
      m.signals.push_back(signal(sg, m, pseudo));
    }
    if (pseudo) return;  // signals of no message: parsed for syntax, then dropped
    const bool has_mux = m.multiplexor() != nullptr;
    for (const auto& s : m.signals) {
      if (s.mux_role == MuxRole::Multiplexed && !has_mux) {
        throw DbcError(file_, s.line, "signal '" + s.name + "' is multiplexed (m" + std::to_string(s.mux_value) +
                                          ") but message '" + name + "' has no multiplexor (M)");
      }
    }
    db_.messages.push_back(std::move(m));
  }

  DbcSignal signal(const Token& sg, const DbcMessage& m, bool pseudo) {
    DbcSignal s;
    s.line = sg.line;
    s.name = expect_identifier("a signal name after SG_");
    if (peek().kind == TokenKind::Identifier) {
      const Token& mux = next();
      const std::string& t = mux.text;
      if (t == "M") {
        if (m.multiplexor() != nullptr) fail(mux, "message '" + m.name + "' has a second multiplexor (M) '" + s.name + "'");
        s.mux_role = MuxRole::Multiplexor;
      } else if (t.size() >= 2 && t[0] == 'm' && std::all_of(t.begin() + 1, t.end(), is_digit)) {
        s.mux_role = MuxRole::Multiplexed;
        const auto r = std::from_chars(t.data() + 1, t.data() + t.size(), s.mux_value);
        if (r.ec != std::errc()) fail(mux, "multiplexer value in '" + t + "' is too large");
      } else if (t.size() >= 3 && t[0] == 'm' && t.back() == 'M') {
        fail(mux, "extended multiplexing ('" + t + "' on signal '" + s.name + "') is not supported");
      } else {
        expected(mux, "':' or a multiplexer indicator (M or m<n>) after signal '" + s.name + "'");
      }
    }
    expect_punct(':', "after signal name '" + s.name + "'");
    const Token& start_tok = peek();
    const auto start = expect_integer<unsigned>("the signal start bit");
    expect_punct('|', "between start bit and length");
    const Token& len_tok = peek();
    const auto length = expect_integer<unsigned>("the signal length (bits)");
    expect_punct('@', "before the byte order");
    const Token& order_tok = next();
    if (order_tok.kind != TokenKind::Number || (order_tok.text != "0" && order_tok.text != "1")) {
      expected(order_tok, "byte order 0 (Motorola) or 1 (Intel) after '@'");
    }
    const Token& sign_tok = next();
    if (sign_tok.kind != TokenKind::Punct || (sign_tok.text != "+" && sign_tok.text != "-")) {
      expected(sign_tok, "'+' (unsigned) or '-' (signed) after the byte order");
    }
    expect_punct('(', "before (factor,offset)");
    s.factor = expect_double("the signal factor");
    expect_punct(',', "between factor and offset");
    s.offset = expect_double("the signal offset");
    expect_punct(')', "after (factor,offset)");
    expect_punct('[', "before [minimum|maximum]");
    s.minimum = expect_double("the signal minimum");
    expect_punct('|', "between minimum and maximum");
    s.maximum = expect_double("the signal maximum");
    expect_punct(']', "after [minimum|maximum]");
    s.unit = expect_string("the unit string (\"...\")");
    // Receivers: comma separated (some writers use spaces) on the same line.
    while (peek().kind == TokenKind::Identifier && peek().line == sg.line && !is_keyword(peek())) {
      s.receivers.push_back(next().text);
      if (peek_punct(',')) next();
    }

    s.byte_order = order_tok.text == "1" ? ByteOrder::Intel : ByteOrder::Motorola;
    s.is_signed = sign_tok.text == "-";
    if (length < 1 || length > 64) fail(len_tok, "signal '" + s.name + "' length " + len_tok.text + " is not within 1..64");
    if (s.factor == 0.0) fail(sg, "signal '" + s.name + "' has factor 0");
    s.start_bit = static_cast<uint16_t>(std::min(start, 65535U));
    s.length = static_cast<uint16_t>(length);
    if (!pseudo) {
      // Bit positions in a linear layout: Intel counts up from the LSB, Motorola from the MSB
      // in MSB0 numbering (DBC start bit 7 = first bit on the wire).
      const unsigned first = s.byte_order == ByteOrder::Intel ? start : 8 * (start / 8) + 7 - start % 8;
      if (start >= 512 || first + length > 8U * m.dlc) {
        fail(start_tok, "signal '" + s.name + "' (" + start_tok.text + "|" + len_tok.text + "@" + order_tok.text +
                            ") does not fit in the " + std::to_string(m.dlc) + "-byte message '" + m.name + "'");
      }
      for (const auto& other : m.signals) {
        if (other.name == s.name) fail(sg, "duplicate signal '" + s.name + "' in message '" + m.name + "'");
      }
    }
    return s;
  }

  void comment(const Token& kw) {
    if (peek().kind == TokenKind::String) {  // network comment
      next();
      expect_punct(';', "after the comment");
      return;
    }
    const Token& what = peek();
    if (what.kind == TokenKind::Identifier && what.text == "BO_") {
      next();
      const Token& id_tok = peek();
      const auto id = expect_integer<uint64_t>("a message id after CM_ BO_");
      std::string text = expect_string("the comment string");
      expect_punct(';', "after the comment");
      // Comments never fail a file: one on an unknown message is dropped.
      if (DbcMessage* m = find_by_dbc_id(id)) m->comment = std::move(text);
      (void)id_tok;
    } else if (what.kind == TokenKind::Identifier && what.text == "SG_") {
      next();
      const auto id = expect_integer<uint64_t>("a message id after CM_ SG_");
      const std::string sig = expect_identifier("a signal name after the CM_ SG_ message id");
      std::string text = expect_string("the comment string");
      expect_punct(';', "after the comment");
      if (DbcMessage* m = find_by_dbc_id(id)) {
        for (auto& s : m->signals) {
          if (s.name == sig) s.comment = std::move(text);
        }
      }
    } else {
      skip_statement(kw);  // BU_ / EV_ comments
    }
  }

  DbcMessage* find_by_dbc_id(uint64_t dbc_id) {
    const bool ext = (dbc_id & kExtendedFlag) != 0;
    const auto id = static_cast<uint32_t>(dbc_id & ~static_cast<uint64_t>(kExtendedFlag));
    for (auto& m : db_.messages) {
      if (m.id == id && m.extended == ext) return &m;
    }
    return nullptr;
  }

  void attribute_definition(const Token& kw) {
    DbcAttributeDefault d;
    if (peek().kind == TokenKind::Identifier) d.object_type = next().text;
    d.name = expect_string("the attribute name (\"...\") after BA_DEF_");
    skip_statement(kw);  // the value type and its range are not needed
    for (auto& existing : db_.attribute_defaults) {
      if (existing.name == d.name) return;
    }
    db_.attribute_defaults.push_back(std::move(d));
  }

  // Reads a Number or String attribute value.
  void attribute_literal(std::optional<double>& number, std::string& text) {
    if (peek().kind == TokenKind::String) {
      text = next().text;
    } else {
      number = expect_double("an attribute value (number or string)");
    }
  }

  void attribute_default() {
    const std::string name = expect_string("the attribute name after BA_DEF_DEF_");
    const Token& value_tok = peek();
    std::optional<double> number;
    std::string text;
    attribute_literal(number, text);
    expect_punct(';', "after the BA_DEF_DEF_ value");
    if (name == "GenMsgCycleTime" && (!number || *number < 0 || *number > 3600000)) {
      expected(value_tok, "a GenMsgCycleTime default in ms (0..3600000)");
    }
    for (auto& d : db_.attribute_defaults) {
      if (d.name == name) {
        d.number = number;
        d.text = text;
        return;
      }
    }
    db_.attribute_defaults.push_back(DbcAttributeDefault{"", name, number, text});
  }

  void attribute_value(const Token& kw) {
    const std::string name = expect_string("the attribute name after BA_");
    if (peek().kind == TokenKind::Identifier && peek().text == "BO_") {
      next();
      const Token& id_tok = peek();
      const auto id = expect_integer<uint64_t>("a message id after BA_ \"" + name + "\" BO_");
      DbcAttributeValue v;
      v.name = name;
      attribute_literal(v.number, v.text);
      expect_punct(';', "after the BA_ value");
      DbcMessage* m = message_by_dbc_id(id_tok, id, "BA_ \"" + name + "\"");
      if (m == nullptr) return;
      if (name == "GenMsgCycleTime") {
        if (!v.number || *v.number < 0 || *v.number > 3600000) {
          fail(id_tok, "GenMsgCycleTime of message '" + m->name + "' must be a number of ms in 0..3600000");
        }
        m->cycle_time_ms = static_cast<int>(*v.number);
      }
      m->attributes.push_back(std::move(v));
    } else {
      skip_statement(kw);  // network, node, signal and env-var attributes are not used
    }
  }

  void value_descriptions(const Token& kw) {
    if (peek().kind != TokenKind::Number) {  // VAL_ on an environment variable
      skip_statement(kw);
      return;
    }
    const Token& id_tok = peek();
    const auto id = expect_integer<uint64_t>("a message id after VAL_");
    const Token& sig_tok = peek();
    const std::string sig = expect_identifier("a signal name after the VAL_ message id");
    std::vector<DbcValueDescription> values;
    while (!peek_punct(';')) {
      DbcValueDescription v;
      const Token& num = peek();
      const double d = expect_double("a raw value or ';' in VAL_");
      if (!(std::fabs(d) < 9.2e18) || d != std::trunc(d)) expected(num, "an integer raw value in VAL_");
      v.value = static_cast<int64_t>(d);
      v.text = expect_string("the description string after VAL_ value " + num.text);
      values.push_back(std::move(v));
    }
    next();
    DbcMessage* m = message_by_dbc_id(id_tok, id, "VAL_");
    if (DbcSignal* s = signal_in(m, sig_tok, sig, "VAL_")) s->values = std::move(values);
  }

  void signal_value_type() {
    const Token& id_tok = peek();
    const auto id = expect_integer<uint64_t>("a message id after SIG_VALTYPE_");
    const Token& sig_tok = peek();
    const std::string sig = expect_identifier("a signal name after the SIG_VALTYPE_ message id");
    if (peek_punct(':')) next();
    const Token& type_tok = peek();
    const auto type = expect_integer<unsigned>("value type 0, 1 (float32) or 2 (float64)");
    expect_punct(';', "after SIG_VALTYPE_");
    DbcMessage* m = message_by_dbc_id(id_tok, id, "SIG_VALTYPE_");
    DbcSignal* s = signal_in(m, sig_tok, sig, "SIG_VALTYPE_");
    if (s == nullptr) return;
    if (type == 0) {
      s->value_type = ValueType::Integer;
    } else if (type == 1 || type == 2) {
      const unsigned need = type == 1 ? 32 : 64;
      if (s->length != need) {
        fail(type_tok, "SIG_VALTYPE_ " + std::to_string(type) + " needs a " + std::to_string(need) +
                           "-bit signal, '" + sig + "' has " + std::to_string(s->length));
      }
      s->value_type = type == 1 ? ValueType::Float32 : ValueType::Float64;
    } else {
      expected(type_tok, "value type 0, 1 (float32) or 2 (float64)");
    }
  }

  void finish() {
    for (const auto& d : db_.attribute_defaults) {
      if (d.name != "GenMsgCycleTime" || !d.number) continue;
      for (auto& m : db_.messages) {
        if (!m.cycle_time_ms) m.cycle_time_ms = static_cast<int>(*d.number);
      }
    }
  }

  std::vector<Token> toks_;
  std::string file_;
  std::size_t pos_ = 0;
  DbcDatabase db_;
};

}  // namespace

DbcDatabase parse_dbc(std::string_view text, std::string_view filename) {
  std::string file(filename);
  Lexer lexer(text, file);
  Parser parser(lexer.run(), file);
  return parser.run();
}

DbcDatabase load_dbc_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DbcError(path.string(), 0, "cannot open DBC file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_dbc(ss.str(), path.string());
}

}  // namespace spray::can
