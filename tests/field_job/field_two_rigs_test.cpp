// Two sprayers, one field: two spray-rigd-field --sim --job processes on one DDS domain, the
// second on the demo route driven backwards (from the other end), share their coverage
// (spray_rig/Coverage) in lockstep of simulated time. From their TRUE tracks and TRUE valve
// states (--truth-out), the area both sprayed is at most the geometric floor (the same tracks,
// instant valves, exact positions, the same rule, coverage shared at once) + 0.3 % of the field.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "spray/field/io/job_file.hpp"
#include "spray/field/shared_coverage.hpp"

namespace fs = std::filesystem;
using namespace spray;

namespace {
const std::string kSrc = SPRAY_TEST_SOURCE_DIR;

// The demo job under a job id of its own, so no other process on the machine's loopback DDS
// (another test on the same domain) can pass for the peer.
std::string private_job(const fs::path& dir, const std::string& id) {
  const std::string demo = kSrc + "/config/fields/demo";
  std::ifstream in(demo + "/job.toml");
  std::stringstream out;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("id = ", 0) == 0) line = "id = \"" + id + "\"";
    for (const char* m : {"boundary.geojson", "prescription.geojson", "route.geojson"})
      if (auto p = line.find(std::string("\"") + m); p != std::string::npos) line.replace(p + 1, std::string(m).size(), demo + "/" + m);
    out << line << "\n";
  }
  const fs::path p = dir / "job.toml";
  std::ofstream(p) << out.str();
  return p.string();
}

struct Truth {
  std::vector<field::TrackSample> track;
  std::map<int, std::vector<std::pair<int, int>>> rows;  // row -> [col0, col1)
  double cell_m = 0.1;
};
Truth load_truth(const fs::path& p) {
  const nlohmann::json j = nlohmann::json::parse(std::ifstream(p));
  Truth t;
  t.cell_m = j["cell_m"].get<double>();
  for (const auto& s : j["track"]) t.track.push_back({s[0].get<double>(), {s[1].get<double>(), s[2].get<double>()}, s[3].get<double>()});
  for (const auto& r : j["coverage_runs"]) t.rows[r[0].get<int>()].push_back({r[1].get<int>(), r[2].get<int>()});
  return t;
}
}  // namespace

TEST(FieldTwoRigs, SharedCoverageKeepsTheAreaBothSprayWithinTheFloorPlusPointThreePercent) {
  const fs::path dir = fs::temp_directory_path() / ("field-two-rigs-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string job_id = "two-rigs-" + std::to_string(::getpid());
  const std::string job = private_job(dir, job_id);
  // tools/field-job.sh's boom: 48 ISO 04 nozzles, pump grown with them.
  std::string sets;
  for (const char* s : {"nozzles.per_section=[6,6,6,6,6,6,6,6]", "nozzles.iso_size=\"04\"", "sim.rig_a.pump_flow_lpm=160",
                        "sim.rig_a.nominal_nozzles=48", "controller.smc2.pump_flow_lpm=160",
                        "controller.smc2.nominal_nozzles=48", "dds.enabled=true", "dds.domain=231", "dds.interface=\"lo\""})
    sets += std::string(" --set '") + s + "'";
  auto rig = [&](const char* id, const char* extra) {
    const std::string d = (dir / id).string();
    return std::string(SPRAY_RIGD_FIELD) + " --config " + kSrc + "/config/rig-a.toml --sim --job " + job + sets +
           " --set 'dds.rig_id=\"" + id + "\"' -q --lockstep-peers 1 --report " + d + ".json --truth-out " + d +
           "-truth.json " + extra + " > " + d + ".log 2>&1";
  };
  const std::string cmd = "(" + rig("rig-a", "") + ") & (" + rig("rig-b", "--reverse-route") + ") & wait";
  ASSERT_EQ(std::system(("bash -c '" + [&] {
                           std::string c;  // quote for bash -c
                           for (char ch : cmd) c += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
                           return c;
                         }() + "'").c_str()),
            0);
  nlohmann::json rep[2];
  Truth truth[2];
  int k = 0;
  for (const char* id : {"rig-a", "rig-b"}) {
    ASSERT_TRUE(fs::exists(dir / (std::string(id) + ".json"))) << id << " did not finish; see " << (dir / id).string() << ".log";
    rep[k] = nlohmann::json::parse(std::ifstream(dir / (std::string(id) + ".json")));
    truth[k] = load_truth(dir / (std::string(id) + "-truth.json"));
    const auto& sh = rep[k]["field"]["share"];
    // Each saw the other (and only the other), in lockstep all the way.
    EXPECT_EQ(sh["peers"].get<int>(), 1) << id;
    EXPECT_EQ(sh["lockstep_timeouts"].get<int>(), 0) << id;
    EXPECT_GT(sh["peer_quads_painted"].get<int>(), 100) << id;
    EXPECT_EQ(rep[k]["loop"]["heap_allocations"].get<uint64_t>(), 0u) << id;
    ++k;
  }

  const field::io::Job j = field::io::load_job(job, control::SetpointParams{});
  const field::BoomFootprint boom(j.boom);
  const double cell = truth[0].cell_m, cell2 = cell * cell;
  // Sprayed by both, and by either, on sprayable ground (true valve states, true poses).
  double both = 0, either = 0, a_only = 0;
  std::map<int, std::vector<std::pair<int, int>>> all = truth[0].rows;
  for (const auto& r : truth[1].rows) all.try_emplace(r.first);
  for (const auto& entry : all) {
    const int row = entry.first;
    auto mark = [&](const Truth& t, std::map<int, int>& m, int bit) {
      if (auto it = t.rows.find(row); it != t.rows.end())
        for (auto [c0, c1] : it->second)
          for (int c = c0; c < c1; ++c) m[c] |= bit;
    };
    std::map<int, int> m;
    mark(truth[0], m, 1);
    mark(truth[1], m, 2);
    for (auto [c, bits] : m) {
      if (!j.map.sprayable({(c + 0.5) * cell, (row + 0.5) * cell})) continue;
      either += cell2;
      if (bits == 3) both += cell2;
      if (bits == 1) a_only += cell2;
    }
  }
  const field::TwoRigFloor fl = field::two_rig_floor(j.map, boom, j.section_control, truth[0].track, truth[1].track, cell);
  const double field_m2 = j.map.area_m2();
  const double skip = field_m2 - either, floor_skip = field_m2 - (fl.a_m2 + fl.b_m2 - fl.both_m2);
  std::printf("two rigs on the demo field (%.2f ha): rig-a sprayed %.4f ha, rig-b %.4f ha\n"
              "| figure | two rigs sharing coverage | floor (same tracks, ideal switching, shared at once) |\n"
              "|---|---|---|\n"
              "| sprayed by both | %.1f m2 (%.3f %% of the field) | %.1f m2 (%.3f %%) |\n"
              "| left unsprayed | %.1f m2 (%.3f %%) | %.1f m2 (%.3f %%) |\n"
              "lockstep: %.2f / %.2f s of wall time waiting for the other rig\n",
              field_m2 / 1e4, (a_only + both) / 1e4, (either - a_only) / 1e4, both, 100 * both / field_m2, fl.both_m2,
              100 * fl.both_m2 / field_m2, skip, 100 * skip / field_m2, floor_skip, 100 * floor_skip / field_m2,
              rep[0]["field"]["share"]["lockstep_wait_s"].get<double>(),
              rep[1]["field"]["share"]["lockstep_wait_s"].get<double>());
  EXPECT_LE(both, fl.both_m2 + 0.003 * field_m2);
  // Each did a real share of the work, and sharing did not leave ground unsprayed to get there.
  EXPECT_GT(a_only, 0.2 * field_m2);
  EXPECT_GT(either - a_only, 0.2 * field_m2);
  EXPECT_LE(skip, floor_skip + 0.003 * field_m2);
  if (!HasFailure()) fs::remove_all(dir);  // kept for a look otherwise
}
