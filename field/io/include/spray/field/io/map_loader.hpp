#pragma once
// Field maps through GDAL/OGR (any vector driver GDAL has: GeoJSON, ESRI Shapefile, GeoPackage,
// and for free KML, GML, FlatGeobuf, CSV with WKT, …) projected with PROJ (through OGR's
// coordinate transformation) into the local metric frame: the UTM zone of the boundary's centroid,
// origin at the centroid rounded to 1 m. Every error is a MapError naming file, feature and field;
// nothing is returned half-loaded.
#include <stdexcept>
#include <string>
#include <vector>

#include "spray/field/field_map.hpp"
#include "spray/field/route.hpp"

namespace spray::field::io {

class MapError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// WGS84 ↔ the local frame (PROJ). Not for the RT thread: the task and the simulator use it.
class FrameTransform {
 public:
  explicit FrameTransform(const LocalFrame& frame);
  ~FrameTransform();
  FrameTransform(const FrameTransform&) = delete;
  FrameTransform& operator=(const FrameTransform&) = delete;
  Vec2 to_local(double lon_deg, double lat_deg) const;
  void to_wgs84(Vec2 p, double& lon_deg, double& lat_deg) const;
  // Meridian convergence at (lon, lat): the angle from true north to grid north, radians
  // clockwise. A GNSS track (true north) becomes a local-frame heading as track − convergence.
  double convergence_rad(double lon_deg, double lat_deg) const;
  const LocalFrame& frame() const noexcept { return frame_; }

 private:
  LocalFrame frame_;
  void* fwd_ = nullptr;  // OGRCoordinateTransformation*
  void* inv_ = nullptr;
};

// The UTM zone of (lon, lat) and an origin at that point: the frame field/io uses.
LocalFrame utm_frame_for(double lon_deg, double lat_deg);

struct PrescriptionWarning {
  std::string message;  // "file: feature N (name): rate R L/ha is held only at A–B m/s, …"
};

// Boundary polygons (with holes) in the local frame; the frame is chosen from their centroid.
// Throws MapError: no CRS, empty layer, not a polygon, self-intersecting polygon.
std::vector<Polygon> load_boundary(const std::string& path, LocalFrame& frame_out);
// Zones in `frame`; rate from `rate_attribute`. Throws MapError: no CRS, empty layer, not a
// polygon, self-intersecting, two zones overlapping (names both), attribute missing or not a
// number, negative rate.
std::vector<Zone> load_prescription(const std::string& path, const std::string& rate_attribute,
                                    const LocalFrame& frame);
// A route: LineStrings with `speed_mps`, in `frame`.
std::vector<RouteLeg> load_route(const std::string& path, const LocalFrame& frame);

}  // namespace spray::field::io
