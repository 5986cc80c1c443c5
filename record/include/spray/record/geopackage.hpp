#pragma once
// The as-applied GeoPackage (OGC 12-128r18, version 1.3), written with SQLite directly:
//   as_applied   features, POLYGON, one row per section per interval (unique per job/rig/section/t)
//   job_record   features, MULTIPOLYGON, the treated area and the job's EU 2023/564 fields
//   job_faults   attributes, the faults that occurred during a job
// Durability: WAL journal with synchronous=FULL, so every committed transaction survives a
// SIGKILL and a power cut; what is not yet committed is what can be lost.
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "spray/record/as_applied.hpp"

struct sqlite3;

namespace spray::record {

class GpkgError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Fault {
  double t_s = 0.0;
  std::string code;
  std::string text;
};

// Projected CRS of the records, e.g. EPSG 32631 (UTM 31N). The WKT comes from PROJ's database.
struct Crs {
  int epsg = 32631;
};

class GpkgStore {
 public:
  // Opens or creates the file; creates the GeoPackage tables when absent.
  GpkgStore(const std::string& path, Crs crs);
  ~GpkgStore();
  GpkgStore(const GpkgStore&) = delete;
  GpkgStore& operator=(const GpkgStore&) = delete;

  // One transaction; a record already present (same job, rig, section, t_start) is kept as is.
  // Returns the number of rows inserted.
  int write(const std::vector<AsAppliedRecord>& records);
  void write_fault(const std::string& job_id, const Fault& f);

  // Every record of a job, by t_start, section.
  std::vector<AsAppliedRecord> read(const std::string& job_id, const std::string& rig_id = {}) const;
  std::vector<Fault> faults(const std::string& job_id) const;
  // End time of the last committed interval of a job (0 when none): where a restart resumes.
  double last_t_end(const std::string& job_id, const std::string& rig_id = {}) const;
  long count(const std::string& job_id) const;

  // Stores the job record row (replaces a previous one for the same job).
  void write_job_record(const std::string& job_id, const std::string& json, const std::vector<std::uint8_t>& wkb,
                        double area_ha, double volume_l);
  std::string job_record_json(const std::string& job_id) const;

  int srs_id() const noexcept { return crs_.epsg; }
  sqlite3* handle() const noexcept { return db_; }

 private:
  void exec(const char* sql) const;
  sqlite3* db_ = nullptr;
  Crs crs_;
};

// GeoPackage binary geometry (header + little-endian WKB) for a polygon, and back.
std::vector<std::uint8_t> gpkg_polygon_blob(const std::vector<Point>& ring, int srs_id);
std::vector<std::uint8_t> gpkg_blob_from_wkb(const std::vector<std::uint8_t>& wkb, int srs_id,
                                             double minx, double maxx, double miny, double maxy);
// The outer ring of a POLYGON blob (throws GpkgError when the blob is not one).
std::vector<Point> polygon_from_gpkg_blob(const std::uint8_t* data, std::size_t size);

}  // namespace spray::record
