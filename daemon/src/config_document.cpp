#include "spray/daemon/config_document.hpp"

#include <fmt/format.h>

#include <toml++/toml.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <set>
#include <tuple>
#include <utility>

namespace spray::daemon {

// ---------------------------------------------------------------------------------------------
// Errors, ranges

ConfigError::ConfigError(std::string location, std::string key, const std::string& message)
    : std::invalid_argument(fmt::format("{}: {}: {}", location, key, message)),
      location_(std::move(location)),
      key_(std::move(key)) {}

ConfigError::ConfigError(std::string location, const std::string& message)
    : std::invalid_argument(fmt::format("{}: {}", location, message)),
      location_(std::move(location)) {}

bool Range::contains(double v) const {
  if (std::isnan(v)) return false;
  const bool lo_ok = lo_open ? v > lo : v >= lo;
  const bool hi_ok = hi_open ? v < hi : v <= hi;
  return lo_ok && hi_ok;
}

std::string Range::describe() const {
  const bool has_lo = std::isfinite(lo);
  const bool has_hi = std::isfinite(hi);
  if (has_lo && has_hi) {
    return fmt::format("in {}{}, {}{}", lo_open ? '(' : '[', lo, hi, hi_open ? ')' : ']');
  }
  if (has_lo) return fmt::format("{} {}", lo_open ? ">" : ">=", lo);
  if (has_hi) return fmt::format("{} {}", hi_open ? "<" : "<=", hi);
  return "a number";
}

// ---------------------------------------------------------------------------------------------
// Document state and paths

namespace config_detail {

struct DocumentState {
  std::string source_name;
  std::string text;
  toml::table root;
  std::vector<std::string> overrides;                        // raw assignments, for the hash
  std::vector<std::pair<std::string, std::string>> override_paths;  // dotted path -> "--set k"
  mutable std::set<std::string, std::less<>> used;           // paths asked for (and ancestors)
  mutable std::vector<KeyUse> key_uses;                      // typed reads, for the reference
  mutable std::map<std::string, std::size_t, std::less<>> key_use_index;
};

namespace {

struct PathPart {
  std::string key;        // empty for an index
  std::size_t index = 0;  // when key is empty
  std::string path;       // dotted path up to and including this part
};

std::vector<PathPart> split_path(std::string_view full) {
  std::vector<PathPart> parts;
  std::size_t i = 0;
  auto bad = [&]() -> std::vector<PathPart> {
    // A key spelled wrong in the code, not in the file: still name it.
    throw std::invalid_argument(fmt::format("invalid configuration key path '{}'", full));
  };
  while (i < full.size()) {
    if (full[i] == '[') {
      const std::size_t close = full.find(']', i);
      if (close == std::string_view::npos || close == i + 1 || parts.empty()) return bad();
      std::size_t idx = 0;
      for (std::size_t k = i + 1; k < close; ++k) {
        if (full[k] < '0' || full[k] > '9') return bad();
        idx = idx * 10 + static_cast<std::size_t>(full[k] - '0');
      }
      PathPart p;
      p.index = idx;
      p.path = std::string(full.substr(0, close + 1));
      parts.push_back(std::move(p));
      i = close + 1;
      if (i < full.size() && full[i] == '.') ++i;
      continue;
    }
    std::size_t end = i;
    while (end < full.size() && full[end] != '.' && full[end] != '[') ++end;
    if (end == i) return bad();
    PathPart p;
    p.key = std::string(full.substr(i, end - i));
    p.path = std::string(full.substr(0, end));
    parts.push_back(std::move(p));
    i = end;
    if (i < full.size() && full[i] == '.') {
      ++i;
      if (i == full.size()) return bad();
    }
  }
  return parts;
}

std::string join(std::string_view prefix, std::string_view key) {
  if (prefix.empty()) return std::string(key);
  if (key.empty()) return std::string(prefix);
  if (key.front() == '[') return fmt::format("{}{}", prefix, key);
  return fmt::format("{}.{}", prefix, key);
}

const toml::node* child(const toml::node* n, const PathPart& part) {
  if (n == nullptr) return nullptr;
  if (!part.key.empty()) {
    const toml::table* t = n->as_table();
    return t != nullptr ? t->get(part.key) : nullptr;
  }
  const toml::array* a = n->as_array();
  return (a != nullptr && part.index < a->size()) ? a->get(part.index) : nullptr;
}

bool has_source(const toml::source_region& s) { return s.begin.line > 0; }

std::string position(const DocumentState& doc, const toml::source_region& s) {
  return fmt::format("{}:{}:{}", doc.source_name, s.begin.line, s.begin.column);
}

// "an integer", "a string", ... : the actual TOML type in messages.
std::string_view type_phrase(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a floating-point number";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::date: return "a date";
    case toml::node_type::time: return "a time";
    case toml::node_type::date_time: return "a date-time";
    case toml::node_type::none: break;
  }
  return "nothing";
}

template <class T>
constexpr std::string_view expected_phrase() {
  if constexpr (std::is_same_v<T, double>) return "a number";
  if constexpr (std::is_same_v<T, int64_t>) return "an integer";
  if constexpr (std::is_same_v<T, bool>) return "a boolean";
  if constexpr (std::is_same_v<T, std::string>) return "a string";
}

template <class T>
constexpr std::string_view plural_phrase() {
  if constexpr (std::is_same_v<T, double>) return "numbers";
  if constexpr (std::is_same_v<T, int64_t>) return "integers";
  if constexpr (std::is_same_v<T, bool>) return "booleans";
  if constexpr (std::is_same_v<T, std::string>) return "strings";
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  // Hand-written: a dozen lines, and no packaged library in the tree offers Levenshtein.
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0u : 1u)});
      diag = up;
    }
  }
  return row[b.size()];
}

std::pair<std::string_view, std::string_view> parent_and_leaf(std::string_view path) {
  const std::size_t cut = path.find_last_of(".[");
  if (cut == std::string_view::npos) return {{}, path};
  if (path[cut] == '[') return {path.substr(0, cut), path.substr(cut)};
  return {path.substr(0, cut), path.substr(cut + 1)};
}

std::string_view trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t\r\n");
  return s.substr(first, last - first + 1);
}

bool is_bare_word(std::string_view v) {
  return !v.empty() && std::none_of(v.begin(), v.end(), [](char c) {
    return std::strchr("\"'[]{}=,# \t\r\n", c) != nullptr;
  });
}

bool is_valid_key_segment(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
           c == '_' || c == '-';
  });
}

}  // namespace

// Everything ConfigView does that needs toml++ types, kept out of the public header.
struct Access {
  static const toml::node* lookup(const ConfigView& v, std::string_view key, bool mark_used) {
    const std::string full = v.path(key);
    const auto parts = split_path(full);
    const toml::node* n = &v.doc_->root;
    for (const auto& part : parts) {
      if (mark_used) v.doc_->used.insert(part.path);
      n = child(n, part);
    }
    return n;
  }

  static std::string where_path(const DocumentState& doc, std::string_view full) {
    // The deepest override that covers this path wins.
    const std::pair<std::string, std::string>* best = nullptr;
    for (const auto& ov : doc.override_paths) {
      const std::string& p = ov.first;
      const bool covers =
          full == p || (full.size() > p.size() && full.substr(0, p.size()) == p &&
                        (full[p.size()] == '.' || full[p.size()] == '['));
      if (covers && (best == nullptr || p.size() > best->first.size())) best = &ov;
    }
    if (best != nullptr) return best->second;
    const toml::node* n = &doc.root;
    toml::source_region last = doc.root.source();
    if (!full.empty()) {
      for (const auto& part : split_path(full)) {
        n = child(n, part);
        if (n == nullptr) break;
        if (has_source(n->source())) last = n->source();
      }
    }
    if (!has_source(last)) return fmt::format("{}:1:1", doc.source_name);
    return position(doc, last);
  }

  // The reference's record of one read. A later, more specific read of the same path (an enum
  // after the string read inside it) replaces the entry.
  static void record(const ConfigView& v, std::string_view key, std::string type,
                     std::string default_value, std::string allowed, bool required) {
    std::string path;
    const std::string full = v.path(key);
    for (std::size_t i = 0; i < full.size(); ++i) {  // fold "[12]" to "[]"
      path += full[i];
      if (full[i] == '[') {
        while (i + 1 < full.size() && full[i + 1] != ']') ++i;
      }
    }
    KeyUse use{path, std::move(type), std::move(default_value), std::move(allowed), required};
    auto& index = v.doc_->key_use_index;
    if (const auto it = index.find(path); it != index.end()) {
      v.doc_->key_uses[it->second] = std::move(use);
      return;
    }
    index.emplace(path, v.doc_->key_uses.size());
    v.doc_->key_uses.push_back(std::move(use));
  }

  template <class T>
  static std::string show(const T& value) {
    if constexpr (std::is_same_v<T, std::string>) {
      return fmt::format("\"{}\"", value);
    } else if constexpr (std::is_same_v<T, bool>) {
      return value ? "true" : "false";
    } else {
      return fmt::format("{}", value);
    }
  }

  template <class T>
  static std::string show_array(const std::vector<T>& values) {
    std::string out = "[";
    for (std::size_t i = 0; i < values.size(); ++i) {
      if constexpr (std::is_same_v<T, bool>) {
        out += fmt::format("{}{}", i == 0 ? "" : ", ", values[i] ? "true" : "false");
      } else {
        out += fmt::format("{}{}", i == 0 ? "" : ", ", show(values[i]));
      }
    }
    return out + "]";
  }

  template <class T>
  static std::string allowed_phrase(Range range) {
    if constexpr (std::is_same_v<T, double> || std::is_same_v<T, int64_t>) {
      if (std::isfinite(range.lo) || std::isfinite(range.hi)) return range.describe();
    }
    return {};
  }

  template <class T>
  static std::string type_name() {
    if constexpr (std::is_same_v<T, double>) return "number";
    if constexpr (std::is_same_v<T, int64_t>) return "integer";
    if constexpr (std::is_same_v<T, bool>) return "boolean";
    if constexpr (std::is_same_v<T, std::string>) return "string";
  }

  [[noreturn]] static void type_error(const ConfigView& v, std::string_view key,
                                      std::string_view expected, const toml::node& got) {
    v.fail(key, fmt::format("expected {}, got {}", expected, type_phrase(got)));
  }

  template <class T>
  static T convert(const ConfigView& v, std::string_view key, const toml::node& n, Range range) {
    if constexpr (std::is_same_v<T, double>) {
      double d = 0;
      if (const auto* i = n.as_integer()) {
        d = static_cast<double>(i->get());
      } else if (const auto* f = n.as_floating_point()) {
        d = f->get();
      } else {
        type_error(v, key, expected_phrase<T>(), n);
      }
      if (std::isnan(d)) v.fail(key, "must be a number, got nan");
      if (!range.contains(d)) v.fail(key, fmt::format("must be {}, got {}", range.describe(), d));
      return d;
    } else if constexpr (std::is_same_v<T, int64_t>) {
      if (const auto* i = n.as_integer()) {
        const int64_t x = i->get();
        if (!range.contains(static_cast<double>(x))) {
          v.fail(key, fmt::format("must be {}, got {}", range.describe(), x));
        }
        return x;
      }
      type_error(v, key, expected_phrase<T>(), n);
    } else if constexpr (std::is_same_v<T, bool>) {
      if (const auto* b = n.as_boolean()) return b->get();
      type_error(v, key, expected_phrase<T>(), n);
    } else {
      static_assert(std::is_same_v<T, std::string>);
      if (const auto* s = n.as_string()) return s->get();
      type_error(v, key, expected_phrase<T>(), n);
    }
  }

  template <class T>
  static std::vector<T> array(const ConfigView& v, std::string_view key, const toml::node& n,
                              Range range, std::size_t min_size) {
    const toml::array* a = n.as_array();
    if (a == nullptr) type_error(v, key, fmt::format("an array of {}", plural_phrase<T>()), n);
    if (a->size() < min_size) {
      v.fail(key, fmt::format("must have at least {} elements, got {}", min_size, a->size()));
    }
    std::vector<T> out;
    out.reserve(a->size());
    for (std::size_t i = 0; i < a->size(); ++i) {
      const std::string element_key = fmt::format("{}[{}]", key, i);
      v.doc_->used.insert(v.path(element_key));
      out.push_back(convert<T>(v, element_key, (*a)[i], range));
    }
    return out;
  }
};

}  // namespace config_detail

using config_detail::Access;
using config_detail::DocumentState;

// ---------------------------------------------------------------------------------------------
// ConfigView

ConfigView::ConfigView(DocumentState* doc, std::string prefix)
    : doc_(doc), prefix_(std::move(prefix)) {}

std::string ConfigView::path(std::string_view key) const {
  return config_detail::join(prefix_, key);
}

std::string ConfigView::where(std::string_view key) const {
  return Access::where_path(*doc_, path(key));
}

void ConfigView::fail(std::string_view key, std::string_view message) const {
  throw ConfigError(where(key), path(key), std::string(message));
}

bool ConfigView::has(std::string_view key) const {
  return Access::lookup(*this, key, false) != nullptr;
}

template <class T>
T ConfigView::require(std::string_view key, Range range) const {
  Access::record(*this, key, Access::type_name<T>(), {}, Access::allowed_phrase<T>(range), true);
  const toml::node* n = Access::lookup(*this, key, true);
  if (n == nullptr) fail(key, "missing required key");
  return Access::convert<T>(*this, key, *n, range);
}

template <class T>
T ConfigView::get_or(std::string_view key, T fallback, Range range) const {
  Access::record(*this, key, Access::type_name<T>(), Access::show(fallback),
                 Access::allowed_phrase<T>(range), false);
  const toml::node* n = Access::lookup(*this, key, true);
  if (n == nullptr) return fallback;
  return Access::convert<T>(*this, key, *n, range);
}

template <class T>
std::vector<T> ConfigView::get_array(std::string_view key, Range element_range,
                                     std::size_t min_size) const {
  Access::record(*this, key, "array of " + std::string(config_detail::plural_phrase<T>()), {},
                 Access::allowed_phrase<T>(element_range) +
                     (min_size > 0 ? fmt::format("{}at least {} elements",
                                                 Access::allowed_phrase<T>(element_range).empty()
                                                     ? ""
                                                     : "; ",
                                                 min_size)
                                   : std::string()),
                 true);
  const toml::node* n = Access::lookup(*this, key, true);
  if (n == nullptr) fail(key, "missing required key");
  return Access::array<T>(*this, key, *n, element_range, min_size);
}

template <class T>
std::vector<T> ConfigView::get_array_or(std::string_view key, std::vector<T> fallback,
                                        Range element_range) const {
  Access::record(*this, key, "array of " + std::string(config_detail::plural_phrase<T>()),
                 Access::show_array(fallback), Access::allowed_phrase<T>(element_range), false);
  const toml::node* n = Access::lookup(*this, key, true);
  if (n == nullptr) return fallback;
  return Access::array<T>(*this, key, *n, element_range, 0);
}

template double ConfigView::require<double>(std::string_view, Range) const;
template int64_t ConfigView::require<int64_t>(std::string_view, Range) const;
template bool ConfigView::require<bool>(std::string_view, Range) const;
template std::string ConfigView::require<std::string>(std::string_view, Range) const;
template double ConfigView::get_or<double>(std::string_view, double, Range) const;
template int64_t ConfigView::get_or<int64_t>(std::string_view, int64_t, Range) const;
template bool ConfigView::get_or<bool>(std::string_view, bool, Range) const;
template std::string ConfigView::get_or<std::string>(std::string_view, std::string, Range) const;
template std::vector<double> ConfigView::get_array<double>(std::string_view, Range,
                                                           std::size_t) const;
template std::vector<int64_t> ConfigView::get_array<int64_t>(std::string_view, Range,
                                                             std::size_t) const;
template std::vector<bool> ConfigView::get_array<bool>(std::string_view, Range,
                                                       std::size_t) const;
template std::vector<std::string> ConfigView::get_array<std::string>(std::string_view, Range,
                                                                     std::size_t) const;
template std::vector<double> ConfigView::get_array_or<double>(std::string_view,
                                                              std::vector<double>, Range) const;
template std::vector<int64_t> ConfigView::get_array_or<int64_t>(std::string_view,
                                                                std::vector<int64_t>,
                                                                Range) const;
template std::vector<std::string> ConfigView::get_array_or<std::string>(
    std::string_view, std::vector<std::string>, Range) const;

std::string ConfigView::require_enum(std::string_view key,
                                     std::initializer_list<std::string_view> allowed) const {
  const std::string value = require<std::string>(key);
  std::string list;
  for (auto a : allowed) list += fmt::format("{}'{}'", list.empty() ? "" : ", ", a);
  Access::record(*this, key, "string", {}, "one of " + list, true);
  if (std::find(allowed.begin(), allowed.end(), value) == allowed.end()) {
    fail(key, fmt::format("must be one of {}, got '{}'", list, value));
  }
  return value;
}

std::string ConfigView::get_enum(std::string_view key,
                                 std::initializer_list<std::string_view> allowed,
                                 std::string_view fallback) const {
  std::string list;
  for (auto a : allowed) list += fmt::format("{}'{}'", list.empty() ? "" : ", ", a);
  if (Access::lookup(*this, key, true) == nullptr) {
    Access::record(*this, key, "string", fmt::format("\"{}\"", fallback), "one of " + list, false);
    return std::string(fallback);
  }
  std::string value = require_enum(key, allowed);
  Access::record(*this, key, "string", fmt::format("\"{}\"", fallback), "one of " + list, false);
  return value;
}

ConfigView ConfigView::table(std::string_view key) const {
  const toml::node* n = Access::lookup(*this, key, true);
  if (n == nullptr) fail(key, "missing required table");
  if (!n->is_table()) Access::type_error(*this, key, "a table", *n);
  return ConfigView(doc_, path(key));
}

std::optional<ConfigView> ConfigView::optional_table(std::string_view key) const {
  const toml::node* n = Access::lookup(*this, key, true);
  if (n == nullptr) return std::nullopt;
  if (!n->is_table()) Access::type_error(*this, key, "a table", *n);
  return ConfigView(doc_, path(key));
}

std::vector<ConfigView> ConfigView::array_of_tables(std::string_view key) const {
  const toml::node* n = Access::lookup(*this, key, true);
  if (n == nullptr) return {};
  const toml::array* a = n->as_array();
  if (a == nullptr) Access::type_error(*this, key, "an array of tables", *n);
  std::vector<ConfigView> out;
  out.reserve(a->size());
  for (std::size_t i = 0; i < a->size(); ++i) {
    const std::string element_key = fmt::format("{}[{}]", key, i);
    const toml::node& element = (*a)[i];
    if (!element.is_table()) Access::type_error(*this, element_key, "a table", element);
    doc_->used.insert(path(element_key));
    out.push_back(ConfigView(doc_, path(element_key)));
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// ConfigDocument

ConfigDocument::ConfigDocument() : state_(std::make_unique<DocumentState>()) {}
ConfigDocument::ConfigDocument(ConfigDocument&&) noexcept = default;
ConfigDocument& ConfigDocument::operator=(ConfigDocument&&) noexcept = default;
ConfigDocument::~ConfigDocument() = default;

ConfigDocument ConfigDocument::parse(std::string_view text, const std::string& source_name) {
  ConfigDocument doc;
  doc.state_->source_name = source_name;
  doc.state_->text = std::string(text);
  try {
    doc.state_->root = toml::parse(doc.state_->text, std::string_view(source_name));
  } catch (const toml::parse_error& e) {
    throw ConfigError(config_detail::position(*doc.state_, e.source()), std::string(e.description()));
  }
  // Every key of the format is a bare key. A quoted one such as "controller.active" or "x[" would
  // collide with the dotted paths the document is read by (found by fuzz_rig_config).
  auto check_keys = [&](auto&& self, const toml::node& n, const std::string& prefix) -> void {
    if (const toml::table* t = n.as_table()) {
      for (auto&& [k, v] : *t) {
        const std::string p = config_detail::join(prefix, k.str());
        if (!config_detail::is_valid_key_segment(k.str())) {
          throw ConfigError(config_detail::position(*doc.state_, k.source()), p,
                            "invalid key: keys are bare words (letters, digits, '_', '-')");
        }
        self(self, v, p);
      }
    } else if (const toml::array* a = n.as_array()) {
      for (std::size_t i = 0; i < a->size(); ++i) self(self, (*a)[i], fmt::format("{}[{}]", prefix, i));
    }
  };
  check_keys(check_keys, doc.state_->root, "");
  return doc;
}

ConfigDocument ConfigDocument::load_file(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) {
    throw ConfigError(path, fmt::format("cannot open config file: {}", std::strerror(errno)));
  }
  std::string text;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) text.append(buf, n);
  const bool failed = std::ferror(f) != 0;
  const int err = errno;
  std::fclose(f);
  if (failed) throw ConfigError(path, fmt::format("cannot read config file: {}", std::strerror(err)));
  return parse(text, path);
}

void ConfigDocument::apply_override(std::string_view assignment) {
  using config_detail::is_bare_word;
  using config_detail::is_valid_key_segment;
  using config_detail::trim;
  const std::size_t eq = assignment.find('=');
  if (eq == std::string_view::npos) {
    throw ConfigError("--set", fmt::format("malformed override '{}': expected dotted.key=value",
                                           assignment));
  }
  const std::string key(trim(assignment.substr(0, eq)));
  const std::string_view value = trim(assignment.substr(eq + 1));
  if (key.empty()) {
    throw ConfigError("--set", fmt::format("malformed override '{}': empty key", assignment));
  }
  const std::string label = "--set " + key;
  std::vector<std::string> segments;
  for (std::size_t start = 0;;) {
    const std::size_t dot = key.find('.', start);
    segments.emplace_back(key.substr(start, dot == std::string::npos ? dot : dot - start));
    if (!is_valid_key_segment(segments.back())) {
      throw ConfigError(label, fmt::format("malformed override '{}': invalid key", assignment));
    }
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  if (value.empty()) {
    throw ConfigError(label, "malformed override: empty value (write \"\" for an empty string)");
  }

  toml::table parsed;
  try {
    parsed = toml::parse(fmt::format("v = {}", value), std::string_view(label));
  } catch (const toml::parse_error& e) {
    if (!is_bare_word(value)) {
      throw ConfigError(label, fmt::format("cannot parse value '{}': {}", value, e.description()));
    }
    parsed = toml::table{};
    parsed.insert("v", std::string(value));
  }
  if (parsed.size() != 1 || parsed.get("v") == nullptr) {
    throw ConfigError(label, fmt::format("cannot parse value '{}': not a single value", value));
  }

  toml::table* t = &state_->root;
  std::string path;
  for (std::size_t i = 0; i + 1 < segments.size(); ++i) {
    path = path.empty() ? segments[i] : path + "." + segments[i];
    toml::node* n = t->get(segments[i]);
    if (n == nullptr) {
      t = t->insert(segments[i], toml::table{}).first->second.as_table();
      state_->override_paths.emplace_back(path, label);
    } else if (n->is_table()) {
      t = n->as_table();
    } else {
      throw ConfigError(label, fmt::format("cannot set: '{}' is {}, not a table", path,
                                           config_detail::type_phrase(*n)));
    }
  }
  t->insert_or_assign(segments.back(), std::move(*parsed.get("v")));
  state_->override_paths.emplace_back(key, label);
  state_->overrides.emplace_back(assignment);
}

ConfigView ConfigDocument::root() const { return ConfigView(state_.get(), ""); }

ConfigView ConfigDocument::view(std::string_view dotted_prefix) const {
  return root().table(dotted_prefix);
}

void ConfigDocument::check_no_unknown_keys() const {
  struct Unknown {
    bool from_override;
    uint32_t line, column;
    std::string path;
    std::string location;
  };
  std::vector<Unknown> unknown;
  const DocumentState& doc = *state_;
  auto add = [&](const std::string& p, const toml::source_region& s) {
    const std::string loc = Access::where_path(doc, p);
    const bool ov = loc.rfind("--set", 0) == 0;
    unknown.push_back({ov, ov ? 0u : s.begin.line, ov ? 0u : s.begin.column, p,
                       ov || !config_detail::has_source(s) ? loc
                                                            : config_detail::position(doc, s)});
  };
  auto walk = [&](auto&& self, const toml::node& n, const std::string& prefix) -> void {
    if (const toml::table* t = n.as_table()) {
      for (auto&& [k, v] : *t) {
        const std::string p = config_detail::join(prefix, k.str());
        if (doc.used.count(p) == 0) {
          add(p, k.source());
        } else {
          self(self, v, p);
        }
      }
    } else if (const toml::array* a = n.as_array(); a != nullptr && a->is_array_of_tables()) {
      for (std::size_t i = 0; i < a->size(); ++i) {
        const std::string p = fmt::format("{}[{}]", prefix, i);
        if (doc.used.count(p) == 0) {
          add(p, (*a)[i].source());
        } else {
          self(self, (*a)[i], p);
        }
      }
    }
  };
  walk(walk, doc.root, "");
  if (unknown.empty()) return;
  std::sort(unknown.begin(), unknown.end(), [](const Unknown& a, const Unknown& b) {
    return std::tie(a.from_override, a.line, a.column, a.path) <
           std::tie(b.from_override, b.line, b.column, b.path);
  });
  const Unknown& first = unknown.front();

  // Suggest the closest key the code asked for in the same table.
  const auto [parent, leaf] = config_detail::parent_and_leaf(first.path);
  std::string suggestion;
  std::size_t best = std::max<std::size_t>(1, std::min<std::size_t>(3, leaf.size() / 2)) + 1;
  for (const std::string& u : doc.used) {
    const auto [up, ul] = config_detail::parent_and_leaf(u);
    if (up != parent || ul == leaf || ul.empty() || ul.front() == '[') continue;
    const std::size_t d = config_detail::edit_distance(leaf, ul);
    if (d < best) {
      best = d;
      suggestion = std::string(ul);
    }
  }
  std::string message = "unknown key";
  if (!suggestion.empty()) message += fmt::format(" (did you mean '{}'?)", suggestion);
  if (unknown.size() > 1) message += fmt::format(" (and {} more unknown keys)", unknown.size() - 1);
  throw ConfigError(first.location, first.path, message);
}

const std::vector<KeyUse>& ConfigDocument::key_uses() const noexcept { return state_->key_uses; }

const std::string& ConfigDocument::source_name() const noexcept { return state_->source_name; }

uint64_t ConfigDocument::content_hash() const noexcept {
  // FNV-1a 64: an identity, not a security hash; a dozen lines need no library.
  uint64_t h = 14695981039346656037ull;
  auto feed = [&h](std::string_view s) {
    for (const char c : s) {
      h ^= static_cast<unsigned char>(c);
      h *= 1099511628211ull;
    }
  };
  feed(state_->text);
  for (const auto& o : state_->overrides) {
    feed("\n--set ");
    feed(o);
  }
  return h;
}

std::string ConfigDocument::identity() const {
  return fmt::format("{}#{:016x}", state_->source_name, content_hash());
}

// ---------------------------------------------------------------------------------------------

void require_strictly_monotonic(const ConfigView& view, std::string_view array_key,
                                std::span<const double> values, Monotonic direction,
                                std::string_view what, std::string_view member) {
  const bool increasing = direction == Monotonic::Increasing;
  for (std::size_t i = 1; i < values.size(); ++i) {
    const bool ok = increasing ? values[i] > values[i - 1] : values[i] < values[i - 1];
    if (ok) continue;
    std::string key = fmt::format("{}[{}]", array_key, i);
    if (!member.empty()) key += fmt::format(".{}", member);
    view.fail(key, fmt::format("{} must be strictly {}: {} after {}", what,
                               increasing ? "increasing" : "decreasing", values[i],
                               values[i - 1]));
  }
}

}  // namespace spray::daemon
