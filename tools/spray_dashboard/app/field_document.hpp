#pragma once
// The job's boundary and prescription zones as one GeoJSON FeatureCollection in WGS84 for the
// page's map, through the field job's own loader (so the dashboard shows what spray-task plans on).
#include <string>

namespace spray::dashboard {

// Throws what the job loader throws (file:line:column: key, or the map's error).
std::string field_geojson(const std::string& job_path);

}  // namespace spray::dashboard
