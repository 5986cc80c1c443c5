#include "spray/record/job_record.hpp"

#include <fmt/format.h>
#include <geos_c.h>

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <ctime>
#include <stdexcept>

namespace spray::record {
namespace {

void geos_message(const char* fmtstr, ...) {
  (void)fmtstr;  // GEOS notices are not errors; failures come back as null results
}

GEOSContextHandle_t geos() {
  thread_local struct Ctx {
    GEOSContextHandle_t h = GEOS_init_r();
    Ctx() {
      GEOSContext_setNoticeHandler_r(h, geos_message);
      GEOSContext_setErrorHandler_r(h, geos_message);
    }
    ~Ctx() { GEOS_finish_r(h); }
  } ctx;
  return ctx.h;
}

GEOSGeometry* ring_geom(const std::vector<Point>& ring, bool shell) {
  GEOSContextHandle_t h = geos();
  GEOSCoordSequence* cs = GEOSCoordSeq_create_r(h, static_cast<unsigned>(ring.size()), 2);
  for (std::size_t i = 0; i < ring.size(); ++i) GEOSCoordSeq_setXY_r(h, cs, static_cast<unsigned>(i), ring[i].x, ring[i].y);
  (void)shell;
  return GEOSGeom_createLinearRing_r(h, cs);
}

std::vector<Point> ring_points(const GEOSGeometry* ring) {
  GEOSContextHandle_t h = geos();
  const GEOSCoordSequence* cs = GEOSGeom_getCoordSeq_r(h, ring);
  unsigned n = 0;
  GEOSCoordSeq_getSize_r(h, cs, &n);
  std::vector<Point> out(n);
  for (unsigned i = 0; i < n; ++i) GEOSCoordSeq_getXY_r(h, cs, i, &out[i].x, &out[i].y);
  return out;
}

std::string iso_utc(double t_s) {
  const auto secs = static_cast<std::time_t>(std::floor(t_s));
  std::tm tm{};
  gmtime_r(&secs, &tm);
  return fmt::format("{:04}-{:02}-{:02}T{:02}:{:02}:{:02}Z", tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday, tm.tm_hour,
                     tm.tm_min, tm.tm_sec);
}

nlohmann::json ring_json(const std::vector<Point>& r) {
  nlohmann::json a = nlohmann::json::array();
  for (const Point& p : r) a.push_back({std::round(p.x * 1000.0) / 1000.0, std::round(p.y * 1000.0) / 1000.0});
  return a;
}

}  // namespace

struct Coverage::Impl {
  GEOSGeometry* g = nullptr;
  const GEOSPreparedGeometry* prep = nullptr;
  ~Impl() {
    if (prep) GEOSPreparedGeom_destroy_r(geos(), prep);
    if (g) GEOSGeom_destroy_r(geos(), g);
  }
};

Coverage::Coverage() : impl_(std::make_unique<Impl>()) {}
Coverage::~Coverage() = default;
Coverage::Coverage(Coverage&&) noexcept = default;
Coverage& Coverage::operator=(Coverage&&) noexcept = default;

Coverage Coverage::from_records(const std::vector<AsAppliedRecord>& records) {
  GEOSContextHandle_t h = geos();
  std::vector<GEOSGeometry*> polys;
  polys.reserve(records.size());
  for (const AsAppliedRecord& r : records) {
    if (r.ring.size() < 4) continue;
    GEOSGeometry* p = GEOSGeom_createPolygon_r(h, ring_geom(r.ring, true), nullptr, 0);
    if (p == nullptr) continue;
    if (!GEOSisValid_r(h, p)) {  // a strip that folds on a tight turn: repair instead of dropping it
      GEOSGeometry* fixed = GEOSMakeValid_r(h, p);
      GEOSGeom_destroy_r(h, p);
      p = fixed;
      if (p == nullptr) continue;
    }
    polys.push_back(p);
  }
  Coverage c;
  GEOSGeometry* coll =
      GEOSGeom_createCollection_r(h, GEOS_GEOMETRYCOLLECTION, polys.data(), static_cast<unsigned>(polys.size()));
  c.impl_->g = GEOSUnaryUnion_r(h, coll);
  GEOSGeom_destroy_r(h, coll);
  if (c.impl_->g == nullptr) throw std::runtime_error("GEOS: union of the as-applied polygons failed");
  c.impl_->prep = GEOSPrepare_r(h, c.impl_->g);
  return c;
}

bool Coverage::empty() const { return impl_->g == nullptr || GEOSisEmpty_r(geos(), impl_->g) == 1; }

double Coverage::area_m2() const {
  if (empty()) return 0.0;
  double a = 0.0;
  GEOSArea_r(geos(), impl_->g, &a);
  return a;
}

std::vector<Polygon> Coverage::polygons() const {
  std::vector<Polygon> out;
  if (empty()) return out;
  GEOSContextHandle_t h = geos();
  const int n = GEOSGetNumGeometries_r(h, impl_->g);
  for (int i = 0; i < n; ++i) {
    const GEOSGeometry* p = GEOSGetGeometryN_r(h, impl_->g, i);
    if (GEOSGeomTypeId_r(h, p) != GEOS_POLYGON) continue;
    Polygon poly;
    poly.outer = ring_points(GEOSGetExteriorRing_r(h, p));
    const int nh = GEOSGetNumInteriorRings_r(h, p);
    for (int k = 0; k < nh; ++k) poly.holes.push_back(ring_points(GEOSGetInteriorRingN_r(h, p, k)));
    out.push_back(std::move(poly));
  }
  return out;
}

bool Coverage::contains(Point p) const {
  if (empty()) return false;
  GEOSContextHandle_t h = geos();
  GEOSGeometry* pt = GEOSGeom_createPointFromXY_r(h, p.x, p.y);
  const bool in = GEOSPreparedContainsProperly_r(h, impl_->prep, pt) == 1;
  GEOSGeom_destroy_r(h, pt);
  return in;
}

std::vector<std::uint8_t> Coverage::wkb() const {
  GEOSContextHandle_t h = geos();
  GEOSGeometry* multi = nullptr;
  if (empty()) {
    multi = GEOSGeom_createEmptyCollection_r(h, GEOS_MULTIPOLYGON);
  } else if (GEOSGeomTypeId_r(h, impl_->g) == GEOS_MULTIPOLYGON) {
    multi = GEOSGeom_clone_r(h, impl_->g);
  } else {
    std::vector<GEOSGeometry*> parts;
    const int n = GEOSGetNumGeometries_r(h, impl_->g);
    for (int i = 0; i < n; ++i) {
      const GEOSGeometry* p = GEOSGetGeometryN_r(h, impl_->g, i);
      if (GEOSGeomTypeId_r(h, p) == GEOS_POLYGON) parts.push_back(GEOSGeom_clone_r(h, p));
    }
    multi = GEOSGeom_createCollection_r(h, GEOS_MULTIPOLYGON, parts.data(), static_cast<unsigned>(parts.size()));
  }
  GEOSWKBWriter* w = GEOSWKBWriter_create_r(h);
  GEOSWKBWriter_setByteOrder_r(h, w, GEOS_WKB_NDR);
  std::size_t size = 0;
  unsigned char* buf = GEOSWKBWriter_write_r(h, w, multi, &size);
  std::vector<std::uint8_t> out(buf, buf + size);
  GEOSFree_r(h, buf);
  GEOSWKBWriter_destroy_r(h, w);
  GEOSGeom_destroy_r(h, multi);
  return out;
}

ResumeState resume(const GpkgStore& store, const std::string& job_id, const std::string& rig_id) {
  ResumeState r;
  const std::vector<AsAppliedRecord> recs = store.read(job_id, rig_id);
  r.covered = Coverage::from_records(recs);
  r.t_end_s = store.last_t_end(job_id, rig_id);
  r.records = static_cast<long>(recs.size());
  return r;
}

JobSummary summarise(const JobInfo& job, const std::vector<AsAppliedRecord>& records, const std::vector<Fault>& faults,
                     const Coverage& treated, int srs_epsg) {
  JobSummary s;
  s.job = job;
  s.faults = faults;
  s.srs_epsg = srs_epsg;
  s.records = static_cast<long>(records.size());
  s.treated_area_ha = treated.area_m2() * 1e-4;
  double swept = 0.0;
  s.rate_min_lpha = records.empty() ? 0.0 : HUGE_VAL;
  s.rate_max_lpha = records.empty() ? 0.0 : -HUGE_VAL;
  s.start_s = records.empty() ? 0.0 : HUGE_VAL;
  for (const AsAppliedRecord& r : records) {
    s.volume_l += r.volume_l;
    swept += r.area_m2;
    s.rate_min_lpha = std::min(s.rate_min_lpha, r.applied_rate_lpha);
    s.rate_max_lpha = std::max(s.rate_max_lpha, r.applied_rate_lpha);
    s.start_s = std::min(s.start_s, r.t_start_s);
    s.end_s = std::max(s.end_s, r.t_end_s);
  }
  s.swept_area_ha = swept * 1e-4;
  s.rate_mean_lpha = swept > 0.0 ? s.volume_l / s.swept_area_ha : 0.0;
  // The dose is per ha at the target rate; the tank mix concentration is dose / target rate.
  s.product_quantity = job.target_rate_lpha > 0.0 ? s.volume_l * job.product.dose_per_ha / job.target_rate_lpha : 0.0;
  return s;
}

nlohmann::json job_record_json(const JobSummary& s, const Coverage& treated) {
  using nlohmann::json;
  json geom{{"type", "MultiPolygon"}, {"coordinates", json::array()}};
  for (const Polygon& p : treated.polygons()) {
    json rings = json::array({ring_json(p.outer)});
    for (const auto& hole : p.holes) rings.push_back(ring_json(hole));
    geom["coordinates"].push_back(rings);
  }
  json faults = json::array();
  for (const Fault& f : s.faults) faults.push_back({{"time", iso_utc(f.t_s)}, {"code", f.code}, {"text", f.text}});
  const auto r3 = [](double v) { return std::round(v * 1000.0) / 1000.0; };
  return json{
      {"schema", "spray-rig job record (Implementing Regulation (EU) 2023/564)"},
      {"job_id", s.job.id},
      {"rig_id", s.job.rig_id},
      {"operator", s.job.operator_name},
      {"field_name", s.job.field_name},
      {"parcel_id", s.job.parcel_id.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.job.parcel_id)},
      {"product", {{"name", s.job.product.name}, {"authorisation_number", s.job.product.authorisation_number}}},
      {"crop", {{"eppo_code", s.job.crop.eppo_code},
                {"bbch", s.job.crop.bbch ? json(*s.job.crop.bbch) : json(nullptr)}}},
      {"dose", {{"target_rate_lpha", s.job.target_rate_lpha}, {"dose_per_ha", s.job.product.dose_per_ha},
                {"unit", s.job.product.dose_unit + "/ha"}}},
      {"start", iso_utc(s.start_s)},
      {"end", iso_utc(s.end_s)},
      {"start_s", s.start_s},
      {"end_s", s.end_s},
      {"treated_area_ha", r3(s.treated_area_ha * 1000.0) / 1000.0},
      {"swept_area_ha", r3(s.swept_area_ha * 1000.0) / 1000.0},
      {"volume_l", r3(s.volume_l)},
      {"product_quantity", {{"amount", r3(s.product_quantity)}, {"unit", s.job.product.dose_unit}}},
      {"applied_rate_lpha", {{"mean", r3(s.rate_mean_lpha)}, {"min", r3(s.rate_min_lpha)}, {"max", r3(s.rate_max_lpha)}}},
      {"records", s.records},
      {"faults", faults},
      {"treated_area", {{"crs", fmt::format("EPSG:{}", s.srs_epsg)}, {"geometry", geom}}},
  };
}

nlohmann::json finish_job(GpkgStore& store, const JobInfo& job) {
  const std::vector<AsAppliedRecord> recs = store.read(job.id, job.rig_id);
  const Coverage cov = Coverage::from_records(recs);
  const JobSummary s = summarise(job, recs, store.faults(job.id), cov, store.srs_id());
  nlohmann::json j = job_record_json(s, cov);
  double minx = HUGE_VAL, maxx = -HUGE_VAL, miny = HUGE_VAL, maxy = -HUGE_VAL;
  for (const AsAppliedRecord& r : recs)
    for (const Point& p : r.ring) {
      minx = std::min(minx, p.x);
      maxx = std::max(maxx, p.x);
      miny = std::min(miny, p.y);
      maxy = std::max(maxy, p.y);
    }
  if (recs.empty()) minx = maxx = miny = maxy = 0.0;
  store.write_job_record(job.id, j.dump(), gpkg_blob_from_wkb(cov.wkb(), store.srs_id(), minx, maxx, miny, maxy),
                         s.treated_area_ha, s.volume_l);
  return j;
}

}  // namespace spray::record
