#include "spray/field/io/job_file.hpp"

#include <toml++/toml.h>

#include <cmath>
#include <algorithm>
#include <filesystem>
#include <sstream>

namespace spray::field::io {

namespace {

struct Ctx {
  std::string file;
  std::string at(const toml::source_region& s) const {
    return file + ":" + std::to_string(s.begin.line) + ":" + std::to_string(s.begin.column);
  }
  [[noreturn]] void fail(const toml::node& n, const std::string& key, const std::string& what) const {
    throw JobError(at(n.source()) + ": " + key + ": " + what);
  }
};

// Unknown keys in a table this loader owns are errors (a typo must not silently use a default).
void only_keys(const Ctx& c, const toml::table& t, const std::string& table,
               std::initializer_list<const char*> keys) {
  for (const auto& [k, v] : t) {
    bool known = false;
    for (const char* kk : keys) known = known || k.str() == kk;
    if (!known) throw JobError(c.at(k.source()) + ": " + table + "." + std::string(k.str()) + ": unknown key");
  }
}

double number(const Ctx& c, const toml::table& t, const std::string& table, const char* key,
              double def, double lo, double hi, bool required = false) {
  const toml::node* n = t.get(key);
  const std::string name = table + "." + key;
  if (n == nullptr) {
    if (required) throw JobError(c.at(t.source()) + ": " + name + ": required");
    return def;
  }
  std::optional<double> v = n->value<double>();
  if (!v) c.fail(*n, name, "must be a number");
  if (!(*v >= lo && *v <= hi)) {
    std::ostringstream m;
    m << "must be in [" << lo << ", " << hi << "], got " << *v;
    c.fail(*n, name, m.str());
  }
  return *v;
}

std::string string(const Ctx& c, const toml::table& t, const std::string& table, const char* key,
                   const std::string& def, bool required = false) {
  const toml::node* n = t.get(key);
  const std::string name = table + "." + key;
  if (n == nullptr) {
    if (required) throw JobError(c.at(t.source()) + ": " + name + ": required");
    return def;
  }
  if (!n->is_string()) c.fail(*n, name, "must be a string");
  return *n->value<std::string>();
}

std::vector<double> numbers(const Ctx& c, const toml::table& t, const std::string& table, const char* key,
                            double lo, double hi) {
  std::vector<double> out;
  const toml::node* n = t.get(key);
  if (n == nullptr) return out;
  const std::string name = table + "." + key;
  if (!n->is_array()) c.fail(*n, name, "must be an array of numbers");
  for (const auto& e : *n->as_array()) {
    std::optional<double> v = e.value<double>();
    if (!v) c.fail(e, name, "must be an array of numbers");
    if (!(*v >= lo && *v <= hi)) {
      std::ostringstream m;
      m << "each value must be in [" << lo << ", " << hi << "], got " << *v;
      c.fail(e, name, m.str());
    }
    out.push_back(*v);
  }
  return out;
}

const toml::table& table(const Ctx& c, const toml::table& root, const char* name, bool required) {
  static const toml::table empty;
  const toml::node* n = root.get(name);
  if (n == nullptr) {
    if (required) throw JobError(c.file + ":1:1: [" + name + "]: required table");
    return empty;
  }
  if (!n->is_table()) c.fail(*n, name, "must be a table");
  return *n->as_table();
}

}  // namespace

Job load_job(const std::string& path, const control::SetpointParams& nozzles) {
  Ctx c{path};
  toml::table root;
  try {
    root = toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    throw JobError(c.at(e.source()) + ": " + std::string(e.description()));
  }
  for (const auto& [k, v] : root) {
    const std::string_view s = k.str();
    if (s != "job" && s != "product" && s != "crop" && s != "maps" && s != "boom" && s != "gnss" &&
        s != "section_control")
      throw JobError(c.at(k.source()) + ": [" + std::string(s) +
                     "]: unknown table (job, product, crop, maps, boom, gnss, section_control)");
  }
  Job job;
  job.path = path;
  const auto dir = std::filesystem::path(path).parent_path();
  auto rel = [&](const std::string& p) { return p.empty() ? p : (dir / p).lexically_normal().string(); };

  const toml::table& j = table(c, root, "job", true);
  job.id = string(c, j, "job", "id", "", true);
  job.rig_id = string(c, j, "job", "rig_id", "");
  job.field_name = string(c, j, "job", "field_name", "", true);
  job.target_rate_lpha = number(c, j, "job", "target_rate_lpha", 0.0, 0.0, 2000.0, true);

  const toml::table& m = table(c, root, "maps", true);
  only_keys(c, m, "maps", {"boundary", "prescription", "rate_attribute", "route"});
  job.boundary_path = rel(string(c, m, "maps", "boundary", "", true));
  job.prescription_path = rel(string(c, m, "maps", "prescription", ""));
  job.rate_attribute = string(c, m, "maps", "rate_attribute", "rate_lpha");
  job.route_path = rel(string(c, m, "maps", "route", ""));

  const toml::table& b = table(c, root, "boom", true);
  only_keys(c, b, "boom", {"section_widths_m", "nozzles_per_section", "antenna_to_boom_m", "antenna_lateral_m"});
  job.boom.section_widths_m = numbers(c, b, "boom", "section_widths_m", 0.05, 50.0);
  if (job.boom.section_widths_m.empty() || job.boom.section_widths_m.size() > 64)
    throw JobError(c.at(b.get("section_widths_m") ? b.get("section_widths_m")->source() : b.source()) +
                   ": boom.section_widths_m: required, 1 to 64 sections");
  for (double v : numbers(c, b, "boom", "nozzles_per_section", 1, 64)) {
    if (v != std::floor(v)) c.fail(*b.get("nozzles_per_section"), "boom.nozzles_per_section", "must be integers");
    job.nozzles_per_section.push_back(static_cast<int>(v));
  }
  if (!job.nozzles_per_section.empty() && job.nozzles_per_section.size() != job.boom.section_widths_m.size())
    c.fail(*b.get("nozzles_per_section"), "boom.nozzles_per_section", "one entry per section_widths_m entry");
  job.boom.antenna_to_boom_m = number(c, b, "boom", "antenna_to_boom_m", 0.0, -20.0, 20.0);
  job.boom.antenna_lateral_m = number(c, b, "boom", "antenna_lateral_m", 0.0, -10.0, 10.0);

  const toml::table& g = table(c, root, "gnss", false);
  only_keys(c, g, "gnss", {"required_fix", "hold_distance_m", "sim_mode", "sim_noise_m", "sim_rate_hz", "sim_latency_s"});
  const std::string fix = string(c, g, "gnss", "required_fix", "rtk");
  if (fix == "rtk") job.gnss.required = FixQuality::RtkFixed;
  else if (fix == "float") job.gnss.required = FixQuality::RtkFloat;
  else if (fix == "dgps") job.gnss.required = FixQuality::Dgps;
  else if (fix == "gps") job.gnss.required = FixQuality::Gps;
  else c.fail(*g.get("required_fix"), "gnss.required_fix", "must be rtk, float, dgps or gps, got '" + fix + "'");
  job.gnss.hold_distance_m = number(c, g, "gnss", "hold_distance_m", 2.0, 0.0, 100.0);
  const std::string mode = string(c, g, "gnss", "sim_mode", "rtk");
  if (mode == "dgps") {
    job.gnss.sim_noise_m = 0.4;
    job.gnss.sim_rate_hz = 5.0;
  } else if (mode != "rtk") {
    c.fail(*g.get("sim_mode"), "gnss.sim_mode", "must be rtk or dgps, got '" + mode + "'");
  }
  job.gnss.sim_noise_m = number(c, g, "gnss", "sim_noise_m", job.gnss.sim_noise_m, 0.0, 10.0);
  job.gnss.sim_rate_hz = number(c, g, "gnss", "sim_rate_hz", job.gnss.sim_rate_hz, 1.0, 100.0);
  job.gnss.sim_latency_s = number(c, g, "gnss", "sim_latency_s", 0.0, 0.0, 1.0);

  const toml::table& s = table(c, root, "section_control", false);
  only_keys(c, s, "section_control", {"coverage_threshold", "partly_out", "lookahead_on_margin_s",
                                       "lookahead_off_margin_s", "planned_speeds_mps", "reopen_min_m"});
  auto& sc = job.section_control;
  sc.coverage_threshold = number(c, s, "section_control", "coverage_threshold", sc.coverage_threshold, 0.01, 1.0);
  const std::string po = string(c, s, "section_control", "partly_out", "either");
  if (po == "either") sc.partly_out = PartlyOutRule::EitherEdgeOut;
  else if (po == "both") sc.partly_out = PartlyOutRule::BothEdgesOut;
  else c.fail(*s.get("partly_out"), "section_control.partly_out", "must be either or both, got '" + po + "'");
  sc.lookahead_on_margin_s = number(c, s, "section_control", "lookahead_on_margin_s", 0.0, 0.0, 5.0);
  sc.lookahead_off_margin_s = number(c, s, "section_control", "lookahead_off_margin_s", 0.0, 0.0, 5.0);
  job.planned_speeds_mps = numbers(c, s, "section_control", "planned_speeds_mps", 0.1, 20.0);
  sc.reopen_min_m = number(c, s, "section_control", "reopen_min_m", sc.reopen_min_m, 0.0, 10.0);

  // Maps: each loader throws MapError naming file, feature and field; the job is built only
  // once all of them have loaded.
  LocalFrame frame;
  std::vector<Polygon> boundary = load_boundary(job.boundary_path, frame);
  std::vector<Zone> zones;
  if (!job.prescription_path.empty()) zones = load_prescription(job.prescription_path, job.rate_attribute, frame);
  if (!job.route_path.empty()) job.route = load_route(job.route_path, frame);
  if (job.planned_speeds_mps.empty())
    for (const auto& leg : job.route)
      if (std::find(job.planned_speeds_mps.begin(), job.planned_speeds_mps.end(), leg.speed_mps) ==
          job.planned_speeds_mps.end())
        job.planned_speeds_mps.push_back(leg.speed_mps);

  // A rate the nozzles cannot give at a planned speed: a warning naming the speeds that hold it.
  const control::SetpointCalculator sp(nozzles);
  auto check_rate = [&](double rate, const std::string& where) {
    if (rate <= 0.0) return;
    for (double v : job.planned_speeds_mps) {
      if (sp.compute(rate, v).rate_held()) continue;
      const auto w = sp.speed_window_mps(rate);
      std::ostringstream msg;
      msg.precision(3);
      msg << where << ": " << rate << " L/ha cannot be held at " << v << " m/s with ISO " << nozzles.nozzle_size
          << " nozzles at " << nozzles.spacing_m << " m in " << nozzles.p_min_bar << "–" << nozzles.p_max_bar
          << " bar; it holds between " << w.min_mps << " and " << w.max_mps << " m/s";
      job.warnings.push_back({msg.str()});
    }
  };
  check_rate(job.target_rate_lpha, path + ": job.target_rate_lpha");
  for (std::size_t i = 0; i < zones.size(); ++i)
    check_rate(zones[i].rate_lpha, job.prescription_path + ": zone " + zones[i].name + ": field '" + job.rate_attribute + "'");

  try {
    validate(job.boom);
    validate(job.section_control);
  } catch (const std::invalid_argument& e) {
    throw JobError(path + ": " + e.what());
  }
  job.map = FieldMap(std::move(boundary), std::move(zones), job.target_rate_lpha, frame);
  return job;
}

}  // namespace spray::field::io
