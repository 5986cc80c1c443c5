#pragma once
// Forwards a vehicle's GeoPackage (as-applied records and job records) to the farm's PostgreSQL +
// PostGIS database. Idempotent: every row has a unique key and is inserted ON CONFLICT DO NOTHING;
// batches are transactions that also advance the source's last confirmed GeoPackage fid, so an
// interrupted sync resumes after the last committed batch and never duplicates or loses a record.
#include <functional>
#include <stdexcept>
#include <string>

namespace spray::record {

class SyncError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SyncOptions {
  std::string source;  // key of this GeoPackage in sync_state (e.g. the rig id); default: file name
  int batch = 500;     // records per transaction
  // Called after each committed batch with the last confirmed fid (the test kills the sync here).
  std::function<void(long last_fid, long inserted)> on_batch;
};

struct SyncResult {
  long read = 0;          // GeoPackage rows read past the last confirmed fid
  long inserted = 0;      // rows new to the server
  long jobs = 0;          // job records forwarded
  long last_fid = 0;      // confirmed after this run
};

// Creates the server tables when absent (as_applied, job_record, sync_state; PostGIS extension).
SyncResult sync_to_postgis(const std::string& gpkg_path, const std::string& conninfo, const SyncOptions& opt = {});

}  // namespace spray::record
