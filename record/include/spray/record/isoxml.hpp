#pragma once
// ISOXML (ISO 11783-10, version 4.3) for farm software: export of a job as TASKDATA.XML with a
// TimeLog (TLG header XML + binary records), and import of treatment zones (a prescription).
#include <string>
#include <vector>

#include "spray/record/geopackage.hpp"
#include "spray/record/job_file.hpp"

namespace spray::record {

// DDIs used (ISO 11783-11 data dictionary).
inline constexpr int kDdiSetpointVolumePerArea = 0x0001;  // 0.01 mm³/m² (1 L/ha = 10⁴)
inline constexpr int kDdiActualVolumePerArea = 0x0002;    // 0.01 mm³/m²
inline constexpr int kDdiActualWorkingWidth = 0x0043;     // mm
inline constexpr int kDdiTotalVolume = 0x0050;            // L
inline constexpr int kDdiTotalArea = 0x0074;              // m²
inline constexpr int kDdiEffectiveTotalDistance = 0x0075; // mm
inline constexpr int kDdiActualWorkState = 0x008D;        // 0 off, 1 on

struct IsoxmlExport {
  std::string taskdata_path;
  long records = 0;  // binary TimeLog records (one per as-applied record)
  double area_ha = 0.0;
  double volume_l = 0.0;
};

// Writes <dir>/TASKDATA/TASKDATA.XML, TLG00001.XML and TLG00001.BIN for the job's records. Each
// TimeLog record is one as-applied record: its centroid (WGS84), the section's actual rate, working
// width, cumulative effective distance and work state; the task's TIM carries the totals.
IsoxmlExport export_isoxml(const GpkgStore& store, const JobInfo& job, const std::string& dir);

struct LonLat {
  double lon = 0.0, lat = 0.0;
};
struct ZoneRing {
  bool exterior = true;
  std::vector<LonLat> points;
};
struct TreatmentZone {
  int code = 0;
  std::string designator;
  double rate_lpha = 0.0;  // from the zone's PDV with DDI 1 (0 when the zone has none: do not spray)
  std::vector<std::vector<ZoneRing>> polygons;  // each polygon: exterior ring then holes
};
struct Prescription {
  std::string task_designator;
  int default_zone_code = -1;  // TSK H: where no polygon applies (-1: not given)
  std::vector<TreatmentZone> zones;
};

class IsoxmlError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Reads the treatment zones of the first task in a TASKDATA.XML (or of the task with the given
// designator). Throws IsoxmlError naming the file and element on malformed input.
Prescription import_treatment_zones(const std::string& taskdata_xml, const std::string& task_designator = {});

}  // namespace spray::record
