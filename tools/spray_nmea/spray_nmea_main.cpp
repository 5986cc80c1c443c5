// spray-nmea: drives a job's route (legs at their speed_mps, in order) and writes what the
// vehicle's GNSS receiver would send, through the simulator's NmeaWriter: noise, fix rate and a
// fix-quality script (--lose, --degrade). With --scenario, also a spray-rigd scenario whose
// ground speed is the same profile, so that the daemon in real time and gpsfake's replay move
// together. Exit codes: 0 written, 1 bad job or file, 2 bad command line.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <CLI/CLI.hpp>
#pragma GCC diagnostic pop
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include "spray/field/io/job_file.hpp"
#include "spray/field/io/map_loader.hpp"
#include "spray/sim/nmea_writer.hpp"

namespace {

struct Segment {
  spray::field::Vec2 a, b;
  double speed = 0.0, t0 = 0.0, len = 0.0;
};

// "T:DUR" or "T:DUR:QUALITY[:SIGMA]".
std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const auto c = s.find(':', start);
    out.push_back(s.substr(start, c - start));
    if (c == std::string::npos) break;
    start = c + 1;
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"spray-nmea: GNSS NMEA (for gpsfake) along a job's route, and the matching scenario"};
  std::string job_path, out_path, scenario_path, quality = "rtk_fixed", truth_path;
  std::vector<std::string> lose, degrade;
  double sigma = -1.0, rate = 10.0, lead_in = 5.0, target = -1.0;
  uint64_t seed = 1;
  app.add_option("--job", job_path, "job file with [maps] route")->required();
  app.add_option("--out", out_path, "NMEA file to write")->required();
  app.add_option("--quality", quality, "fix quality: rtk_fixed | rtk_float | dgps | gps")->capture_default_str();
  app.add_option("--sigma", sigma, "1-sigma horizontal noise, m (default: by quality, RTK 2 cm)");
  app.add_option("--rate", rate, "fix rate, Hz")->check(CLI::Range(0.5, 20.0))->capture_default_str();
  app.add_option("--lose", lose, "T:DUR: no fix from T s for DUR s (repeatable)");
  app.add_option("--degrade", degrade, "T:DUR:QUALITY[:SIGMA]: another quality for DUR s (repeatable)");
  app.add_option("--lead-in", lead_in, "s standing at the route's start before driving")
      ->check(CLI::Range(0.5, 600.0))->capture_default_str();
  app.add_option("--seed", seed, "noise seed")->capture_default_str();
  app.add_option("--scenario", scenario_path, "also write a spray-rigd scenario with this speed profile");
  app.add_option("--target-rate", target, "the scenario's target rate, L/ha (default: the job's)");
  app.add_option("--truth", truth_path, "also write the true antenna path as CSV (t_s,x_m,y_m,speed_mps)");
  CLI11_PARSE(app, argc, argv);

  spray::sim::NmeaConfig nc;
  std::vector<Segment> path;
  try {
    nc.quality = spray::sim::parse_nmea_quality(quality);
    nc.sigma_m = sigma;
    nc.rate_hz = rate;
    nc.seed = seed;
    struct Step { double t, dur; spray::sim::NmeaQuality q; double sigma; };
    std::vector<Step> steps;
    for (const auto& l : lose) {
      const auto f = split(l);
      if (f.size() != 2) throw std::invalid_argument("--lose " + l + ": T:DUR expected");
      steps.push_back({std::stod(f[0]), std::stod(f[1]), spray::sim::NmeaQuality::kNone, -1.0});
    }
    for (const auto& d : degrade) {
      const auto f = split(d);
      if (f.size() < 3 || f.size() > 4) throw std::invalid_argument("--degrade " + d + ": T:DUR:QUALITY[:SIGMA] expected");
      steps.push_back({std::stod(f[0]), std::stod(f[1]), spray::sim::parse_nmea_quality(f[2]),
                       f.size() == 4 ? std::stod(f[3]) : -1.0});
    }
    std::sort(steps.begin(), steps.end(), [](const Step& a, const Step& b) { return a.t < b.t; });
    for (const auto& s : steps) {
      nc.script.push_back({s.t, s.q, s.sigma});
      nc.script.push_back({s.t + s.dur, nc.quality, sigma});
    }
  } catch (const std::exception& e) {
    fmt::print(stderr, "spray-nmea: {}\n", e.what());
    return 2;
  }

  std::unique_ptr<spray::field::io::Job> job;
  try {
    job = std::make_unique<spray::field::io::Job>(spray::field::io::load_job(job_path, spray::control::SetpointParams{}));
  } catch (const std::exception& e) {
    fmt::print(stderr, "spray-nmea: {}\n", e.what());
    return 1;
  }
  if (job->route.empty()) {
    fmt::print(stderr, "spray-nmea: {}: the job has no [maps] route\n", job_path);
    return 1;
  }
  // The route as one path: each leg's points at its speed; a gap between legs is driven straight
  // at the next leg's speed.
  double t = lead_in;
  // (t, speed); each change is a 0.5 s ramp centred on the path's step, so distances agree.
  std::vector<std::pair<double, double>> profile{{0.0, 0.0}};
  bool first = true;
  spray::field::Vec2 last{};
  for (const auto& leg : job->route) {
    for (const auto& p : leg.points) {
      if (!first && (p.x != last.x || p.y != last.y)) {
        const double len = std::hypot(p.x - last.x, p.y - last.y);
        path.push_back({last, p, leg.speed_mps, t, len});
        if (profile.back().second != leg.speed_mps) {
          profile.push_back({std::max(t - 0.25, profile.back().first + 1e-3), profile.back().second});
          profile.push_back({t + 0.25, leg.speed_mps});
        }
        t += len / leg.speed_mps;
      }
      last = p;
      first = false;
    }
  }
  const double end_t = t;
  profile.push_back({std::max(end_t - 0.25, profile.back().first + 1e-3), profile.back().second});
  profile.push_back({end_t + 0.25, 0.0});

  spray::field::io::FrameTransform frame(job->map.frame());
  spray::sim::NmeaWriter writer{nc};
  std::ofstream out(out_path, std::ios::binary), truth;
  if (!truth_path.empty()) truth.open(truth_path);
  if (!out) {
    fmt::print(stderr, "spray-nmea: {}: cannot write\n", out_path);
    return 1;
  }
  if (truth.is_open()) truth << "t_s,x_m,y_m,speed_mps\n";
  std::size_t seg = 0;
  const double dt = 1.0 / rate;
  for (int i = 0; i * dt <= end_t + 1.0 + 1e-9; ++i) {
    const double ti = i * dt;
    while (seg + 1 < path.size() && ti >= path[seg + 1].t0) ++seg;
    const Segment& s = path[seg];
    double along = std::clamp((ti - s.t0) * s.speed, 0.0, s.len);
    const bool moving = ti >= s.t0 && ti < end_t;
    const spray::field::Vec2 p{s.a.x + (s.b.x - s.a.x) * along / s.len, s.a.y + (s.b.y - s.a.y) * along / s.len};
    double lon = 0, lat = 0;
    frame.to_wgs84(p, lon, lat);
    // Grid heading to a true-north track: track = heading + convergence.
    const double heading = std::atan2(s.b.x - s.a.x, s.b.y - s.a.y);
    const double track = (heading + frame.convergence_rad(lon, lat)) * 180.0 / std::numbers::pi;
    const double v = moving ? s.speed : 0.0;
    out << writer.update({ti, lat, lon, v, track});
    if (truth.is_open()) truth << fmt::format("{:.2f},{:.3f},{:.3f},{:.3f}\n", ti, p.x, p.y, v);
  }
  if (!scenario_path.empty()) {
    std::ofstream sc(scenario_path);
    sc << "# Written by spray-nmea from " << job_path << ": the route's speed profile (" << out_path << ").\n";
    sc << "[scenario]\nname = \"route-" << job->id << "\"\ndescription = \"the job's route at its speeds\"\n";
    sc << "rig = \"rig-a\"\n" << fmt::format("duration_s = {:.1f}\n", end_t + 2.0) << "set_point = \"rate\"\n\n";
    sc << "[vehicle]\nspeed = [\n";
    for (const auto& [pt, pv] : profile) sc << fmt::format("  {{ t_s = {:.3f}, mps = {:.3f} }},\n", pt, pv);
    sc << "]\n\n[events]\n"
       << fmt::format("target_rate = [ {{ t_s = 0.0, l_per_ha = {:.1f} }} ]\n", target > 0 ? target : job->target_rate_lpha)
       << "spray = [ { t_s = 0.0, on = true } ]\n";
    // Sections start closed: from then on spray-task (or the operator) switches them.
    std::string closed;
    for (std::size_t i = 0; i < job->boom.section_widths_m.size(); ++i) closed += i ? ", false" : "false";
    sc << "sections = [ { t_s = 0.0, open = [" << closed << "] } ]\n";
  }
  fmt::print("spray-nmea: {} epochs, {:.1f} s ({:.1f} s lead-in), {} legs -> {}\n", writer.epochs(), end_t + 1.0,
             lead_in, job->route.size(), out_path);
  return 0;
}
