#pragma once
// The job record of Implementing Regulation (EU) 2023/564 (Annex: the record of a plant protection
// product use), completed from the as-applied records; and the covered area a restart resumes from.
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "spray/record/as_applied.hpp"
#include "spray/record/geopackage.hpp"
#include "spray/record/job_file.hpp"

namespace spray::record {

struct Polygon {
  std::vector<Point> outer;
  std::vector<std::vector<Point>> holes;
};

// The union of as-applied polygons (GEOS). The field coverage map paints from polygons() on a
// restart; contains() tells whether a point is already treated.
class Coverage {
 public:
  Coverage();
  ~Coverage();
  Coverage(Coverage&&) noexcept;
  Coverage& operator=(Coverage&&) noexcept;
  static Coverage from_records(const std::vector<AsAppliedRecord>& records);

  double area_m2() const;
  std::vector<Polygon> polygons() const;
  // Strictly inside the covered area (a point on its edge is not covered).
  bool contains(Point p) const;
  // Little-endian WKB of the MULTIPOLYGON.
  std::vector<std::uint8_t> wkb() const;
  bool empty() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Reading a job back after a crash: its covered area and where the records end.
struct ResumeState {
  Coverage covered;
  double t_end_s = 0.0;  // end of the last committed interval (0: nothing recorded yet)
  long records = 0;
};
ResumeState resume(const GpkgStore& store, const std::string& job_id, const std::string& rig_id = {});

struct JobSummary {
  JobInfo job;
  double start_s = 0.0, end_s = 0.0;
  double treated_area_ha = 0.0;  // area of the union (each square metre once)
  double swept_area_ha = 0.0;    // sum of record areas (overlap counted twice)
  double volume_l = 0.0;
  double product_quantity = 0.0;  // in job.product.dose_unit
  double rate_mean_lpha = 0.0;    // volume / swept area
  double rate_min_lpha = 0.0, rate_max_lpha = 0.0;  // over records
  long records = 0;
  std::vector<Fault> faults;
  int srs_epsg = 0;
};

// Completes the record: start/end, area (union), volume, product quantity (dose_per_ha scaled by the
// applied/target rate ratio, since the dose is given at the target rate), rate mean/range, faults.
JobSummary summarise(const JobInfo& job, const std::vector<AsAppliedRecord>& records,
                     const std::vector<Fault>& faults, const Coverage& treated, int srs_epsg);

// The JSON record: every field 2023/564 names, with the treated area as GeoJSON (projected CRS).
nlohmann::json job_record_json(const JobSummary& s, const Coverage& treated);

// Reads the job's records from the store, completes the record, writes it into job_record and
// returns the JSON.
nlohmann::json finish_job(GpkgStore& store, const JobInfo& job);

}  // namespace spray::record
