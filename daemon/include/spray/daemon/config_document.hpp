#pragma once
// One rig's TOML configuration (toml++), with `--set` overrides, typed and range-checked reads,
// and errors that always say "file:line:column: dotted.key: what is wrong". Configuration time
// only: everything here may allocate and throw.
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace spray::daemon {

// A bad configuration value. An invalid_argument, as the house rules ask of config-time errors.
class ConfigError : public std::invalid_argument {
 public:
  ConfigError(std::string location, std::string key, const std::string& message);
  // Only a location, no key (missing file, TOML syntax error, malformed --set).
  ConfigError(std::string location, const std::string& message);

  const std::string& location() const noexcept { return location_; }  // "file:line:col" or "--set k"
  const std::string& key() const noexcept { return key_; }            // dotted, empty if none

 private:
  std::string location_;
  std::string key_;
};

// Allowed interval of a number. Closed by default; Range{} accepts any non-NaN value.
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;

  static constexpr Range closed(double lo_v, double hi_v) { return {lo_v, hi_v, false, false}; }
  static constexpr Range positive() {
    return {0.0, std::numeric_limits<double>::infinity(), true, false};
  }
  static constexpr Range non_negative() {
    return {0.0, std::numeric_limits<double>::infinity(), false, false};
  }
  static constexpr Range at_least(double lo_v) {
    return {lo_v, std::numeric_limits<double>::infinity(), false, false};
  }
  bool contains(double v) const;
  std::string describe() const;  // "[0, 100]", "> 0", ">= 1"
};

enum class Monotonic : uint8_t { Increasing, Decreasing };

// One key as the code reads it, recorded by every typed read of a ConfigView: what the
// generated configuration reference (docs/configuration.md, config_reference.hpp) is made of.
struct KeyUse {
  std::string path;           // dotted, array-of-tables indices as [] ("sections[].width_m")
  std::string type;           // "number", "integer", "boolean", "string", "array of numbers", ...
  std::string default_value;  // what applies when the key is absent; empty when required
  std::string allowed;        // "in [0, 100]", "> 0", "one of 'a', 'b'"; empty: any value
  bool required = false;
};

class ConfigDocument;
namespace config_detail {
struct DocumentState;
struct Access;
}  // namespace config_detail

// A read-only window on one table of the document, at a dotted path ("controller.smc2").
// Keys may be dotted ("smc2.E") and may index arrays ("schedule[2].p_bar").
// Every key asked for is marked used (even when absent and a default is taken), so
// ConfigDocument::check_no_unknown_keys() can reject the keys nobody read.
class ConfigView {
 public:
  // Required scalar. T is double, int64_t, bool or std::string. An integer is accepted where a
  // double is asked for, never the reverse. The range applies to numbers only.
  template <class T>
  T require(std::string_view key, Range range = {}) const;
  template <class T>
  T get_or(std::string_view key, T fallback, Range range = {}) const;

  // A string that must be one of `allowed`; the error lists them.
  std::string get_enum(std::string_view key, std::initializer_list<std::string_view> allowed,
                       std::string_view fallback) const;
  std::string require_enum(std::string_view key,
                           std::initializer_list<std::string_view> allowed) const;

  // Array of scalars; a wrong element is reported at its own position ("key[3]").
  template <class T>
  std::vector<T> get_array(std::string_view key, Range element_range = {},
                           std::size_t min_size = 0) const;
  template <class T>
  std::vector<T> get_array_or(std::string_view key, std::vector<T> fallback,
                              Range element_range = {}) const;

  ConfigView table(std::string_view key) const;                    // required
  std::optional<ConfigView> optional_table(std::string_view key) const;
  // [[key]] entries as views "key[0]", "key[1]", ...; absent -> empty.
  std::vector<ConfigView> array_of_tables(std::string_view key) const;

  bool has(std::string_view key) const;  // does not mark the key used
  // "file:line:col" of the key's value; for an absent key, of its nearest existing parent;
  // "--set dotted.key" for a value that came from an override.
  std::string where(std::string_view key) const;
  [[noreturn]] void fail(std::string_view key, std::string_view message) const;

  std::string path(std::string_view key) const;  // dotted path from the document root
  const std::string& prefix() const noexcept { return prefix_; }

 private:
  friend class ConfigDocument;
  friend struct config_detail::Access;
  ConfigView(config_detail::DocumentState* doc, std::string prefix);

  config_detail::DocumentState* doc_;
  std::string prefix_;
};

class ConfigDocument {
 public:
  // Throws ConfigError "path: cannot open config file: <strerror>" or "path:line:col: <toml error>".
  static ConfigDocument load_file(const std::string& path);
  // For the embedded default and for tests; `source_name` appears in errors in place of a path.
  static ConfigDocument parse(std::string_view text, const std::string& source_name);

  ConfigDocument(ConfigDocument&&) noexcept;
  ConfigDocument& operator=(ConfigDocument&&) noexcept;
  ~ConfigDocument();

  // `--set dotted.key=value`. The value is a TOML value (1.5, true, "s", [1, 2]); a bare word
  // is a string. Creates intermediate tables. Errors name "--set dotted.key".
  void apply_override(std::string_view assignment);

  ConfigView root() const;
  ConfigView view(std::string_view dotted_prefix) const;  // like root().table(prefix)

  // Throws for the first (in file order) key never read, with a "did you mean" suggestion.
  void check_no_unknown_keys() const;

  const std::string& source_name() const noexcept;
  // Every key read so far, in first-read order (one entry per path, indices folded to []).
  const std::vector<KeyUse>& key_uses() const noexcept;
  // Hash of the file text and the overrides (FNV-1a 64), and "name#<16 hex>" for the Status topic.
  uint64_t content_hash() const noexcept;
  std::string identity() const;

 private:
  ConfigDocument();
  std::unique_ptr<config_detail::DocumentState> state_;
};

// Fails at the first element that breaks strict monotonicity, e.g.
// "f:12:18: gain_schedule.p_bar[3]: gain schedule operating points must be strictly decreasing:
// 7 after 6". `values[i]` is located at `array_key[i]` (or `array_key[i].member` for an array
// of tables when `member` is not empty).
void require_strictly_monotonic(const ConfigView& view, std::string_view array_key,
                                std::span<const double> values, Monotonic direction,
                                std::string_view what, std::string_view member = {});

}  // namespace spray::daemon
