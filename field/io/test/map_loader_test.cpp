#include "spray/field/io/map_loader.hpp"

#include <gdal_priv.h>
#include <gdal_utils.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>

using namespace spray::field;
using namespace spray::field::io;

namespace {
std::string fixture(const std::string& name) {
  const char* src = std::getenv("SPRAY_SOURCE_DIR");
  return std::string(src ? src : ".") + "/field/io/test/fixtures/" + name;
}
// The MapError text of f(), or "" when it does not throw.
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const MapError& e) {
    return e.what();
  }
  return "";
}
// ogr2ogr (GDAL's library form) into another format.
std::string translate(const std::string& src, const std::string& dst, const char* format) {
  GDALAllRegister();
  std::filesystem::remove_all(dst);
  GDALDatasetH in = GDALOpenEx(src.c_str(), GDAL_OF_VECTOR, nullptr, nullptr, nullptr);
  char* argv[] = {const_cast<char*>("-f"), const_cast<char*>(format), nullptr};
  GDALVectorTranslateOptions* opt = GDALVectorTranslateOptionsNew(argv, nullptr);
  GDALDatasetH out = GDALVectorTranslate(dst.c_str(), nullptr, 1, &in, opt, nullptr);
  GDALVectorTranslateOptionsFree(opt);
  if (out) GDALClose(out);
  GDALClose(in);
  return dst;
}
}  // namespace

TEST(MapLoader, BoundaryIsProjectedIntoTheUtmZoneOfItsCentroid) {
  LocalFrame f;
  const auto polys = load_boundary(fixture("boundary.geojson"), f);
  EXPECT_EQ(f.crs, "EPSG:32631");  // 5° E, 52° N
  ASSERT_EQ(polys.size(), 1u);
  ASSERT_EQ(polys[0].holes.size(), 1u);
  // 100 m × 100 m minus a 10 m × 10 m hole, within the fixture's degree rounding and UTM scale.
  EXPECT_NEAR(polygon_area_m2(polys[0]), 9900.0, 9900.0 * 0.01);
  FieldMap m(polys, {}, 200.0, f);
  // Sides of 100 m (the fixture's degrees are from a spherical approximation: within 0.5 %).
  EXPECT_NEAR(norm(polys[0].outer[1] - polys[0].outer[0]), 100.0, 0.5);
  // UTM grid north is not true north 2° off the central meridian: the square is turned by the
  // meridian convergence, about Δλ·sin φ = 1.58°.
  FrameTransform t(f);
  const Vec2 e = polys[0].outer[1] - polys[0].outer[0];
  EXPECT_NEAR(std::atan2(e.y, e.x) * 180 / M_PI, 1.58, 0.1);
  EXPECT_NEAR(t.convergence_rad(5.0, 52.0) * 180 / M_PI, 1.58, 0.02);
  EXPECT_FALSE(m.inside(0.5 * (polys[0].holes[0][0] + polys[0].holes[0][2])));  // the hole
  EXPECT_TRUE(m.inside(0.5 * (polys[0].outer[0] + polys[0].holes[0][0])));
  double lon = 0, lat = 0;
  t.to_wgs84(t.to_local(5.0005, 52.0004), lon, lat);
  EXPECT_NEAR(lon, 5.0005, 1e-9);
  EXPECT_NEAR(lat, 52.0004, 1e-9);
}

TEST(MapLoader, ShapefileAndGeoPackageGiveTheSameField) {
  const auto tmp = std::filesystem::temp_directory_path() / ("spray_field_maps_" + std::to_string(::getpid()));
  std::filesystem::create_directories(tmp);
  LocalFrame f0, f1, f2;
  const double a0 = polygon_area_m2(load_boundary(fixture("boundary.geojson"), f0).at(0));
  const double a1 = polygon_area_m2(load_boundary(translate(fixture("boundary.geojson"), (tmp / "b.shp").string(), "ESRI Shapefile"), f1).at(0));
  const double a2 = polygon_area_m2(load_boundary(translate(fixture("boundary.geojson"), (tmp / "b.gpkg").string(), "GPKG"), f2).at(0));
  EXPECT_NEAR(a1, a0, 1e-3);
  EXPECT_NEAR(a2, a0, 1e-3);
  EXPECT_EQ(f1.crs, f0.crs);
  const auto zones = load_prescription(translate(fixture("prescription.geojson"), (tmp / "p.gpkg").string(), "GPKG"), "rate_lpha", f0);
  EXPECT_EQ(zones.size(), 3u);
  std::filesystem::remove_all(tmp);
}

TEST(MapLoader, PrescriptionZonesAndRates) {
  LocalFrame f;
  load_boundary(fixture("boundary.geojson"), f);
  const auto zones = load_prescription(fixture("prescription.geojson"), "rate_lpha", f);
  ASSERT_EQ(zones.size(), 3u);
  EXPECT_EQ(zones[0].name, "south");
  EXPECT_DOUBLE_EQ(zones[0].rate_lpha, 150.0);
  EXPECT_DOUBLE_EQ(zones[2].rate_lpha, 0.0);
}

TEST(MapLoader, NoCrsNamesTheFile) {
  LocalFrame f;
  const std::string e = error_of([&] { load_boundary(fixture("no_crs.csv"), f); });
  EXPECT_NE(e.find("no_crs.csv"), std::string::npos) << e;
  EXPECT_NE(e.find("has no CRS"), std::string::npos) << e;
}

TEST(MapLoader, SelfIntersectingPolygonNamesTheFeature) {
  LocalFrame f;
  const std::string e = error_of([&] { load_boundary(fixture("boundary_selfintersect.geojson"), f); });
  EXPECT_NE(e.find("boundary_selfintersect.geojson: feature 0 (bowtie)"), std::string::npos) << e;
  EXPECT_NE(e.find("self-intersecting"), std::string::npos) << e;
}

TEST(MapLoader, EmptyLayer) {
  LocalFrame f;
  const std::string e = error_of([&] { load_boundary(fixture("empty.geojson"), f); });
  EXPECT_NE(e.find("empty.geojson"), std::string::npos) << e;
  EXPECT_NE(e.find("is empty"), std::string::npos) << e;
}

TEST(MapLoader, OverlappingZonesNameBoth) {
  LocalFrame f;
  load_boundary(fixture("boundary.geojson"), f);
  const std::string e = error_of([&] { load_prescription(fixture("prescription_overlap.geojson"), "rate_lpha", f); });
  EXPECT_NE(e.find("feature 0 (south)"), std::string::npos) << e;
  EXPECT_NE(e.find("feature 1 (north)"), std::string::npos) << e;
  EXPECT_NE(e.find("overlap"), std::string::npos) << e;
}

TEST(MapLoader, RateAttributeMissingFromTheLayer) {
  LocalFrame f;
  load_boundary(fixture("boundary.geojson"), f);
  const std::string e = error_of([&] { load_prescription(fixture("prescription_no_attribute.geojson"), "rate_lpha", f); });
  EXPECT_NE(e.find("prescription_no_attribute.geojson"), std::string::npos) << e;
  EXPECT_NE(e.find("no field 'rate_lpha'"), std::string::npos) << e;
  EXPECT_NE(e.find("rate"), std::string::npos) << e;  // lists the fields it has
}

TEST(MapLoader, RateNotANumberOrMissingOnAFeature) {
  LocalFrame f;
  load_boundary(fixture("boundary.geojson"), f);
  std::string e = error_of([&] { load_prescription(fixture("prescription_not_a_number.geojson"), "rate_lpha", f); });
  EXPECT_NE(e.find("feature 1 (north): field 'rate_lpha' = 'lots' is not a number"), std::string::npos) << e;
  e = error_of([&] { load_prescription(fixture("prescription_missing_value.geojson"), "rate_lpha", f); });
  EXPECT_NE(e.find("feature 1 (north): field 'rate_lpha' is missing"), std::string::npos) << e;
}

TEST(MapLoader, RouteLegsWithSpeeds) {
  LocalFrame f;
  load_boundary(fixture("boundary.geojson"), f);
  const auto legs = load_route(fixture("route.geojson"), f);
  ASSERT_EQ(legs.size(), 2u);
  EXPECT_DOUBLE_EQ(legs[1].speed_mps, 2.8);
  EXPECT_NEAR(norm(legs[0].points[1] - legs[0].points[0]), 120.0, 1.5);
}
