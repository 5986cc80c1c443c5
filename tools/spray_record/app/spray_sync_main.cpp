// spray-sync: forwards a vehicle's GeoPackage to the farm's PostgreSQL + PostGIS database whenever
// the network is there. Safe to kill at any moment and to run again (see postgis_sync.hpp).
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <thread>

#include "spray/record/postgis_sync.hpp"

int main(int argc, char** argv) {
  CLI::App app{"spray-sync: GeoPackage records and jobs to PostgreSQL + PostGIS"};
  std::string gpkg, conninfo;
  spray::record::SyncOptions opt;
  int pause_ms = 0;
  bool progress = false;
  app.add_option("--gpkg", gpkg, "the vehicle's GeoPackage")->required();
  app.add_option("--db", conninfo, "libpq connection string, e.g. \"host=farm-server dbname=farm\"")->required();
  app.add_option("--source", opt.source, "this GeoPackage's key on the server (default: its file name)");
  app.add_option("--batch", opt.batch, "records per transaction")->check(CLI::Range(1, 100000));
  app.add_option("--pause-ms", pause_ms, "pause after each batch (rate limit on a thin link)");
  app.add_flag("--progress", progress, "print each confirmed batch");
  CLI11_PARSE(app, argc, argv);
  if (progress) setvbuf(stdout, nullptr, _IOLBF, 0);
  opt.on_batch = [&](long last_fid, long inserted) {
    if (progress) std::printf("batch %ld %ld\n", last_fid, inserted);
    if (pause_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(pause_ms));
  };
  try {
    const auto r = spray::record::sync_to_postgis(gpkg, conninfo, opt);
    std::printf("synced: read %ld, inserted %ld, jobs %ld, last confirmed fid %ld\n", r.read, r.inserted, r.jobs,
                r.last_fid);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "spray-sync: %s\n", e.what());
    return 1;
  }
  return 0;
}
