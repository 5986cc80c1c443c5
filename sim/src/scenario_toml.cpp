#include "spray/sim/scenario_toml.hpp"

#include <cmath>
#include <fstream>
#include <initializer_list>
#include <sstream>
#include <stdexcept>
#include <string>

namespace spray::sim {
namespace {

class Reader {
 public:
  explicit Reader(std::string_view path) : path_(path) {}

  [[noreturn]] void fail(const toml::source_region& at, std::string_view key, std::string_view msg) const {
    std::ostringstream os;
    os << path_ << ':' << at.begin.line << ':' << at.begin.column << ": " << key << ": " << msg;
    throw std::invalid_argument(os.str());
  }

  void reject_unknown(const toml::table& t, const std::string& prefix,
                      std::initializer_list<std::string_view> allowed) const {
    for (auto&& [k, v] : t) {
      bool known = false;
      for (auto a : allowed) known = known || k.str() == a;
      if (!known) {
        std::string list;
        for (auto a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
        fail(k.source(), join(prefix, k.str()), "unknown key (expected one of: " + list + ")");
      }
    }
  }

  static std::string join(const std::string& prefix, std::string_view key) {
    return prefix.empty() ? std::string(key) : prefix + "." + std::string(key);
  }

  const toml::node& require(const toml::table& t, const std::string& prefix, std::string_view key) const {
    const toml::node* n = t.get(key);
    if (!n) fail(t.source(), join(prefix, key), "missing required key");
    return *n;
  }

  const toml::table& table(const toml::node& n, const std::string& key) const {
    const toml::table* t = n.as_table();
    if (!t) fail(n.source(), key, "must be a table");
    return *t;
  }

  const toml::array& array(const toml::node& n, const std::string& key) const {
    const toml::array* a = n.as_array();
    if (!a) fail(n.source(), key, "must be an array");
    return *a;
  }

  double number(const toml::node& n, const std::string& key) const {
    if (const auto* f = n.as_floating_point()) return f->get();
    if (const auto* i = n.as_integer()) return static_cast<double>(i->get());
    fail(n.source(), key, "must be a number");
  }

  std::string string(const toml::node& n, const std::string& key) const {
    const auto* s = n.as_string();
    if (!s) fail(n.source(), key, "must be a string");
    return s->get();
  }

  bool boolean(const toml::node& n, const std::string& key) const {
    const auto* b = n.as_boolean();
    if (!b) fail(n.source(), key, "must be true or false");
    return b->get();
  }

  // A number within [lo, hi] (inclusive); open_lo excludes lo.
  double ranged(const toml::node& n, const std::string& key, double lo, double hi, bool open_lo = false) const {
    const double v = number(n, key);
    if (!std::isfinite(v) || v > hi || v < lo || (open_lo && v == lo)) {
      std::ostringstream os;
      os << "must lie within " << (open_lo ? "(" : "[") << lo << ", " << hi << "], got " << v;
      fail(n.source(), key, os.str());
    }
    return v;
  }

  // Event list: array of inline tables with t_s strictly increasing, first at 0, within duration.
  template <class Fn>
  void events(const toml::node& n, const std::string& key, std::initializer_list<std::string_view> fields,
              double duration_s, Fn&& each) const {
    const toml::array& a = array(n, key);
    if (a.empty()) fail(n.source(), key, "must not be empty");
    double t_prev = -1.0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      const std::string ik = key + "[" + std::to_string(i) + "]";
      const toml::table& e = table(a[i], ik);
      reject_unknown(e, ik, fields);
      const toml::node& tn = require(e, ik, "t_s");
      const double t = ranged(tn, ik + ".t_s", 0.0, duration_s);
      if (i == 0 && t != 0.0) fail(tn.source(), ik + ".t_s", "the first point must be at t_s = 0");
      if (i > 0 && !(t > t_prev)) fail(tn.source(), ik + ".t_s", "times must increase strictly");
      t_prev = t;
      each(e, ik, t);
    }
  }

 private:
  std::string path_;
};

std::uint64_t seed_of(const Reader& r, const toml::node& n, const std::string& key) {
  const auto* i = n.as_integer();
  if (!i || i->get() < 0) r.fail(n.source(), key, "must be an integer >= 0");
  return static_cast<std::uint64_t>(i->get());
}

// Wheel slip and calibration in [vehicle] (vehicle.hpp).
void load_slip(const Reader& r, const toml::table& ve, Scenario& s) {
  VehicleParams& v = s.vehicle;
  if (const auto* n = ve.get("slip_mean")) v.slip_mean = r.ranged(*n, "vehicle.slip_mean", -0.5, 1.0);
  if (const auto* n = ve.get("slip_spread")) v.slip_spread = r.ranged(*n, "vehicle.slip_spread", 0.0, 0.5);
  if (const auto* n = ve.get("slip_correlation_m"))
    v.slip_correlation_m = r.ranged(*n, "vehicle.slip_correlation_m", 0.0, 1e5, true);
  if (const auto* n = ve.get("slip_seed")) v.slip_seed = seed_of(r, *n, "vehicle.slip_seed");
  if (const auto* n = ve.get("wheel_calibration"))
    v.wheel_calibration = r.ranged(*n, "vehicle.wheel_calibration", 0.5, 2.0);
  if (const auto* n = ve.get("wet_patch")) {
    const toml::array& a = r.array(*n, "vehicle.wet_patch");
    for (std::size_t i = 0; i < a.size(); ++i) {
      const std::string k = "vehicle.wet_patch[" + std::to_string(i) + "]";
      const toml::table& e = r.table(a[i], k);
      r.reject_unknown(e, k, {"from_m", "to_m", "slip"});
      SlipPatch p;
      p.from_m = r.ranged(r.require(e, k, "from_m"), k + ".from_m", 0.0, 1e6);
      const toml::node& to = r.require(e, k, "to_m");
      p.to_m = r.ranged(to, k + ".to_m", 0.0, 1e6);
      if (!(p.to_m > p.from_m)) r.fail(to.source(), k + ".to_m", "must be greater than from_m");
      p.slip = r.ranged(r.require(e, k, "slip"), k + ".slip", -0.5, 1.0);
      v.wet_patches.push_back(p);
    }
  }
  if (const auto* n = ve.get("spin")) {
    const toml::array& a = r.array(*n, "vehicle.spin");
    for (std::size_t i = 0; i < a.size(); ++i) {
      const std::string k = "vehicle.spin[" + std::to_string(i) + "]";
      const toml::table& e = r.table(a[i], k);
      r.reject_unknown(e, k, {"t_s", "duration_s", "slip"});
      SlipSpin p;
      p.t_s = r.ranged(r.require(e, k, "t_s"), k + ".t_s", 0.0, s.duration_s);
      p.duration_s = r.ranged(r.require(e, k, "duration_s"), k + ".duration_s", 0.0, 1e6);
      p.slip = r.ranged(r.require(e, k, "slip"), k + ".slip", -0.5, 1.0);
      v.spins.push_back(p);
    }
  }
}

// [radar] / [gnss]: a ground-based speed sensor (ground_speed_sensor.hpp).
void load_ground_sensor(const Reader& r, const toml::table& root, const std::string& name,
                        GroundSensorBus default_bus, double duration_s, GroundSensorParams& g) {
  const toml::node* node = root.get(name);
  g.bus = default_bus;
  if (node == nullptr) return;
  const toml::table& t = r.table(*node, name);
  r.reject_unknown(t, name, {"enabled", "pgn", "noise_frac", "noise_mps", "bias_frac", "latency_s",
                             "period_ms", "dropout", "dropouts", "seed", "selected_source"});
  g.enabled = true;
  if (const auto* n = t.get("enabled")) g.enabled = r.boolean(*n, name + ".enabled");
  if (const auto* n = t.get("pgn")) {
    const std::string v = r.string(*n, name + ".pgn");
    if (v == "ground") g.bus = GroundSensorBus::GroundBased;
    else if (v == "machine") g.bus = GroundSensorBus::MachineSelected;
    else r.fail(n->source(), name + ".pgn", "must be \"ground\" (65097) or \"machine\" (61474), got \"" + v + "\"");
  }
  if (const auto* n = t.get("noise_frac")) g.noise_frac = r.ranged(*n, name + ".noise_frac", 0.0, 0.5);
  if (const auto* n = t.get("noise_mps")) g.noise_mps = r.ranged(*n, name + ".noise_mps", 0.0, 5.0);
  if (const auto* n = t.get("bias_frac")) g.bias_frac = r.ranged(*n, name + ".bias_frac", -0.5, 0.5);
  if (const auto* n = t.get("latency_s")) g.latency_s = r.ranged(*n, name + ".latency_s", 0.0, 5.0);
  if (const auto* n = t.get("period_ms"))
    g.period_ms = static_cast<int>(r.ranged(*n, name + ".period_ms", 1.0, 10000.0));
  if (const auto* n = t.get("dropout")) {
    const std::string v = r.string(*n, name + ".dropout");
    if (v == "not_available") g.dropout = DropoutKind::NotAvailable;
    else if (v == "silent") g.dropout = DropoutKind::Silent;
    else r.fail(n->source(), name + ".dropout", "must be \"not_available\" or \"silent\", got \"" + v + "\"");
  }
  if (const auto* n = t.get("dropouts")) {
    const toml::array& a = r.array(*n, name + ".dropouts");
    for (std::size_t i = 0; i < a.size(); ++i) {
      const std::string k = name + ".dropouts[" + std::to_string(i) + "]";
      const toml::table& e = r.table(a[i], k);
      r.reject_unknown(e, k, {"t_s", "duration_s"});
      g.dropouts.push_back({r.ranged(r.require(e, k, "t_s"), k + ".t_s", 0.0, duration_s),
                            r.ranged(r.require(e, k, "duration_s"), k + ".duration_s", 0.0, 1e6)});
    }
  }
  if (const auto* n = t.get("seed")) g.seed = seed_of(r, *n, name + ".seed");
  if (const auto* n = t.get("selected_source"))
    g.selected_source = static_cast<int>(r.ranged(*n, name + ".selected_source", 0.0, 7.0));
}

}  // namespace

Scenario load_scenario_toml(const toml::table& root, std::string_view path) {
  const Reader r(path);
  Scenario s;
  r.reject_unknown(root, "", {"scenario", "vehicle", "events", "radar", "gnss"});

  const toml::table& sc = r.table(r.require(root, "", "scenario"), "scenario");
  r.reject_unknown(sc, "scenario", {"name", "description", "rig", "duration_s", "set_point"});
  s.name = r.string(r.require(sc, "scenario", "name"), "scenario.name");
  if (s.name.empty()) r.fail(sc.get("name")->source(), "scenario.name", "must not be empty");
  if (const auto* d = sc.get("description")) s.description = r.string(*d, "scenario.description");
  const toml::node& rig = r.require(sc, "scenario", "rig");
  s.rig = r.string(rig, "scenario.rig");
  if (s.rig != "rig-a" && s.rig != "rig-b") {
    r.fail(rig.source(), "scenario.rig", "must be \"rig-a\" or \"rig-b\", got \"" + s.rig + "\"");
  }
  s.duration_s = r.ranged(r.require(sc, "scenario", "duration_s"), "scenario.duration_s", 0.0, 86400.0, true);
  const toml::node& sp = r.require(sc, "scenario", "set_point");
  const std::string source = r.string(sp, "scenario.set_point");
  if (source == "pressure") {
    s.set_point = SetPointSource::Pressure;
  } else if (source == "rate") {
    s.set_point = SetPointSource::Rate;
  } else {
    r.fail(sp.source(), "scenario.set_point", "must be \"pressure\" or \"rate\", got \"" + source + "\"");
  }

  const toml::table& ve = r.table(r.require(root, "", "vehicle"), "vehicle");
  r.reject_unknown(ve, "vehicle", {"speed", "soil_noise_mps", "soil_noise_period_s", "seed",
                                   "slip_mean", "slip_spread", "slip_correlation_m", "slip_seed",
                                   "wheel_calibration", "wet_patch", "spin"});
  r.events(r.require(ve, "vehicle", "speed"), "vehicle.speed", {"t_s", "mps"}, s.duration_s,
           [&](const toml::table& e, const std::string& k, double t) {
             const double v = r.ranged(r.require(e, k, "mps"), k + ".mps", -20.0, 20.0);
             s.speed.push_back({t, v});
           });
  if (const auto* n = ve.get("soil_noise_mps")) {
    s.vehicle.soil_noise_mps = r.ranged(*n, "vehicle.soil_noise_mps", 0.0, 5.0);
  }
  if (const auto* n = ve.get("soil_noise_period_s")) {
    s.vehicle.soil_noise_period_s = r.ranged(*n, "vehicle.soil_noise_period_s", 0.0, 60.0, true);
  }
  if (const auto* n = ve.get("seed")) {
    const auto* i = n->as_integer();
    if (!i || i->get() < 0) r.fail(n->source(), "vehicle.seed", "must be an integer >= 0");
    s.vehicle.seed = static_cast<std::uint64_t>(i->get());
  }

  load_slip(r, ve, s);
  load_ground_sensor(r, root, "radar", GroundSensorBus::GroundBased, s.duration_s, s.radar);
  load_ground_sensor(r, root, "gnss", GroundSensorBus::MachineSelected, s.duration_s, s.gnss);

  const toml::table& ev = r.table(r.require(root, "", "events"), "events");
  r.reject_unknown(ev, "events", {"pressure_set", "target_rate", "sections", "spray"});
  const char* wanted = s.set_point == SetPointSource::Pressure ? "pressure_set" : "target_rate";
  const char* unwanted = s.set_point == SetPointSource::Pressure ? "target_rate" : "pressure_set";
  if (const auto* n = ev.get(unwanted)) {
    r.fail(n->source(), std::string("events.") + unwanted,
           "not allowed with scenario.set_point = \"" + source + "\"");
  }
  const toml::node& sp_list = r.require(ev, "events", wanted);
  if (s.set_point == SetPointSource::Pressure) {
    r.events(sp_list, "events.pressure_set", {"t_s", "bar"}, s.duration_s,
             [&](const toml::table& e, const std::string& k, double t) {
               s.pressure_set.push_back({t, r.ranged(r.require(e, k, "bar"), k + ".bar", 0.0, 50.0)});
             });
  } else {
    r.events(sp_list, "events.target_rate", {"t_s", "l_per_ha"}, s.duration_s,
             [&](const toml::table& e, const std::string& k, double t) {
               s.target_rate.push_back(
                   {t, r.ranged(r.require(e, k, "l_per_ha"), k + ".l_per_ha", 0.0, 5000.0)});
             });
  }
  if (const auto* n = ev.get("sections")) {
    r.events(*n, "events.sections", {"t_s", "open"}, s.duration_s,
             [&](const toml::table& e, const std::string& k, double t) {
               const toml::node& on = r.require(e, k, "open");
               const toml::array& bits = r.array(on, k + ".open");
               if (bits.empty() || bits.size() > static_cast<std::size_t>(kMaxSections)) {
                 r.fail(on.source(), k + ".open", "needs 1 to 32 entries (one per section)");
               }
               SectionMask m = 0;
               for (std::size_t i = 0; i < bits.size(); ++i) {
                 if (r.boolean(bits[i], k + ".open[" + std::to_string(i) + "]")) m |= SectionMask{1} << i;
               }
               s.sections.push_back({t, m});
             });
  }
  if (const auto* n = ev.get("spray")) {
    r.events(*n, "events.spray", {"t_s", "on"}, s.duration_s,
             [&](const toml::table& e, const std::string& k, double t) {
               s.spray.push_back({t, r.boolean(r.require(e, k, "on"), k + ".on")});
             });
  }
  validate(s);  // the same rules as for scenarios built in code (nothing left should fire)
  return s;
}

Scenario parse_scenario_toml(std::string_view text, std::string_view path) {
  toml::table root;
  try {
    root = toml::parse(text, path);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << path << ':' << e.source().begin.line << ':' << e.source().begin.column << ": "
       << e.description();
    throw std::invalid_argument(os.str());
  }
  return load_scenario_toml(root, path);
}

Scenario load_scenario_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument(path + ": cannot read file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_scenario_toml(text.str(), path);
}

}  // namespace spray::sim
