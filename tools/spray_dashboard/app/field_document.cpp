#include "field_document.hpp"

#include <nlohmann/json.hpp>

#include "spray/field/io/job_file.hpp"
#include "spray/field/io/map_loader.hpp"

namespace spray::dashboard {
namespace {

nlohmann::ordered_json ring_json(const spray::field::Ring& ring, const spray::field::io::FrameTransform& t) {
  nlohmann::ordered_json r = nlohmann::ordered_json::array();
  for (const auto& p : ring) {
    double lon = 0, lat = 0;
    t.to_wgs84(p, lon, lat);
    r.push_back({lon, lat});
  }
  if (!ring.empty()) r.push_back(r.front());  // GeoJSON rings are closed
  return r;
}

nlohmann::ordered_json polygon_json(const spray::field::Polygon& poly, const spray::field::io::FrameTransform& t) {
  nlohmann::ordered_json rings = nlohmann::ordered_json::array();
  rings.push_back(ring_json(poly.outer, t));
  for (const auto& h : poly.holes) rings.push_back(ring_json(h, t));
  return {{"type", "Polygon"}, {"coordinates", rings}};
}

}  // namespace

std::string field_geojson(const std::string& job_path) {
  const auto job = spray::field::io::load_job(job_path, spray::control::SetpointParams{});
  spray::field::io::FrameTransform t(job.map.frame());
  nlohmann::ordered_json features = nlohmann::ordered_json::array();
  for (const auto& b : job.map.boundary())
    features.push_back({{"type", "Feature"}, {"properties", {{"kind", "boundary"}}}, {"geometry", polygon_json(b, t)}});
  for (const auto& z : job.map.zones())
    features.push_back({{"type", "Feature"},
                        {"properties", {{"kind", "zone"}, {"name", z.name}, {"rate_lpha", z.rate_lpha}}},
                        {"geometry", polygon_json(z.shape, t)}});
  nlohmann::ordered_json fc = {{"type", "FeatureCollection"},
                               {"job_id", job.id},
                               {"field_name", job.field_name},
                               {"default_rate_lpha", job.map.default_rate_lpha()},
                               {"features", features}};
  return fc.dump();
}

}  // namespace spray::dashboard
