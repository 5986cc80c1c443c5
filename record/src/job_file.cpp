#include "spray/record/job_file.hpp"

#include <fmt/format.h>

#include <toml++/toml.h>

#include <array>
#include <cctype>
#include <cmath>
#include <fstream>
#include <sstream>

namespace spray::record {

JobFileError::JobFileError(std::string location, std::string key, const std::string& message)
    : std::invalid_argument(key.empty() ? fmt::format("{}: {}", location, message)
                                        : fmt::format("{}: {}: {}", location, key, message)),
      location_(std::move(location)),
      key_(std::move(key)) {}

namespace {

std::string where(const toml::source_region& s, std::string_view source_name) {
  const std::string file = s.path ? std::string(*s.path) : std::string(source_name);
  return fmt::format("{}:{}:{}", file, s.begin.line, s.begin.column);
}

struct Key {
  std::string_view name;
  bool required;
};

class TableReader {
 public:
  TableReader(const toml::table& root, std::string_view table, std::string_view src,
              std::initializer_list<Key> keys)
      : root_(root), name_(table), src_(src) {
    const toml::node* n = root.get(table);
    if (n == nullptr) {
      throw JobFileError(where(root.source(), src), std::string(table),
                         fmt::format("missing table [{}] (required by the job record)", table));
    }
    t_ = n->as_table();
    if (t_ == nullptr) throw JobFileError(where(n->source(), src), std::string(table), "must be a table");
    for (auto&& [k, v] : *t_) {
      bool known = false;
      for (const Key& key : keys) known = known || key.name == k.str();
      if (!known) {
        std::string names;
        for (const Key& key : keys) names += (names.empty() ? "" : ", ") + std::string(key.name);
        throw JobFileError(where(k.source(), src), path(k.str()),
                           fmt::format("unknown key (known in [{}]: {})", table, names));
      }
    }
  }

  std::string path(std::string_view key) const { return fmt::format("{}.{}", name_, key); }

  const toml::node* find(std::string_view key, bool required) const {
    const toml::node* n = t_->get(key);
    if (n == nullptr && required)
      throw JobFileError(where(t_->source(), src_), path(key), "required key is missing");
    return n;
  }

  std::string text(std::string_view key, bool required = true) const {
    const toml::node* n = find(key, required);
    if (n == nullptr) return {};
    const auto* s = n->as_string();
    if (s == nullptr) throw JobFileError(where(n->source(), src_), path(key), "must be a string");
    std::string v = s->get();
    bool blank = true;
    for (char c : v) blank = blank && std::isspace(static_cast<unsigned char>(c));
    if (blank) throw JobFileError(where(n->source(), src_), path(key), "must not be empty");
    return v;
  }

  double number(std::string_view key, double lo, double hi, std::string_view unit) const {
    const toml::node* n = find(key, true);
    double v = 0.0;
    if (const auto* f = n->as_floating_point()) {
      v = f->get();
    } else if (const auto* i = n->as_integer()) {
      v = static_cast<double>(i->get());
    } else {
      throw JobFileError(where(n->source(), src_), path(key), fmt::format("must be a number [{}]", unit));
    }
    if (!std::isfinite(v) || v <= lo || v > hi)
      throw JobFileError(where(n->source(), src_), path(key),
                         fmt::format("{} is out of range: must be in ({}, {}] {}", v, lo, hi, unit));
    return v;
  }

  std::optional<int> integer(std::string_view key, int lo, int hi) const {
    const toml::node* n = find(key, false);
    if (n == nullptr) return std::nullopt;
    const auto* i = n->as_integer();
    if (i == nullptr) throw JobFileError(where(n->source(), src_), path(key), "must be an integer");
    if (i->get() < lo || i->get() > hi)
      throw JobFileError(where(n->source(), src_), path(key),
                         fmt::format("{} is out of range: must be in [{}, {}]", i->get(), lo, hi));
    return static_cast<int>(i->get());
  }

  const toml::node* node(std::string_view key) const { return t_->get(key); }
  std::string_view src() const { return src_; }

 private:
  const toml::table& root_;
  std::string_view name_;
  std::string_view src_;
  const toml::table* t_ = nullptr;
};

// EPPO codes: 5 or 6 upper-case letters/digits (EPPO Global Database), e.g. TRZAW, 1CERK.
bool plausible_eppo(std::string_view c) {
  if (c.size() < 5 || c.size() > 6) return false;
  for (char ch : c)
    if (!(std::isupper(static_cast<unsigned char>(ch)) || std::isdigit(static_cast<unsigned char>(ch))))
      return false;
  return true;
}

}  // namespace

JobInfo parse_job_tables(const toml::table& root, std::string_view source_name) {
  JobInfo j;
  {
    TableReader t(root, "job", source_name,
                  {{"id", true}, {"rig_id", false}, {"field_name", true}, {"parcel_id", false}, {"operator", true},
                   {"target_rate_lpha", true}});
    j.id = t.text("id");
    if (t.node("rig_id") != nullptr) j.rig_id = t.text("rig_id");
    j.field_name = t.text("field_name");
    if (t.node("parcel_id") != nullptr) j.parcel_id = t.text("parcel_id");
    j.operator_name = t.text("operator");
    j.target_rate_lpha = t.number("target_rate_lpha", 0.0, 2000.0, "L/ha");
  }
  {
    TableReader t(root, "product", source_name,
                  {{"name", true}, {"authorisation_number", true}, {"dose_per_ha", true}, {"dose_unit", false}});
    j.product.name = t.text("name");
    j.product.authorisation_number = t.text("authorisation_number");
    j.product.dose_per_ha = t.number("dose_per_ha", 0.0, 1000.0, "l/ha or kg/ha");
    if (t.node("dose_unit") != nullptr) {
      j.product.dose_unit = t.text("dose_unit");
      if (j.product.dose_unit != "l" && j.product.dose_unit != "kg")
        throw JobFileError(where(t.node("dose_unit")->source(), source_name), "product.dose_unit",
                           fmt::format("'{}' is not a unit: must be \"l\" or \"kg\"", j.product.dose_unit));
    }
  }
  {
    TableReader t(root, "crop", source_name, {{"eppo_code", true}, {"bbch", false}});
    j.crop.eppo_code = t.text("eppo_code");
    if (!plausible_eppo(j.crop.eppo_code))
      throw JobFileError(where(t.node("eppo_code")->source(), source_name), "crop.eppo_code",
                         fmt::format("'{}' is not an EPPO code (5-6 upper-case letters or digits, e.g. TRZAW)",
                                     j.crop.eppo_code));
    j.crop.bbch = t.integer("bbch", 0, 99);
  }
  return j;
}

JobInfo parse_job_text(std::string_view text, std::string_view source_name) {
  toml::table root;
  try {
    root = toml::parse(text, source_name);
  } catch (const toml::parse_error& e) {
    throw JobFileError(where(e.source(), source_name), "", std::string(e.description()));
  }
  return parse_job_tables(root, source_name);
}

JobInfo load_job_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw JobFileError(path, "", "cannot open the job file");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_job_text(ss.str(), path);
}

}  // namespace spray::record
