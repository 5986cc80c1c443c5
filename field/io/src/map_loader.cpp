#include "spray/field/io/map_loader.hpp"

#include <gdal_priv.h>
#include <geos_c.h>
#include <ogr_geometry.h>
#include <ogr_spatialref.h>
#include <ogrsf_frmts.h>

#include <ogr_api.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <sstream>

namespace spray::field::io {

namespace {

struct DatasetCloser {
  void operator()(GDALDataset* d) const noexcept { GDALClose(d); }
};
using DatasetPtr = std::unique_ptr<GDALDataset, DatasetCloser>;

DatasetPtr open_vector(const std::string& path) {
  GDALAllRegister();
  CPLErrorReset();
  auto* ds = static_cast<GDALDataset*>(
      GDALOpenEx(path.c_str(), GDAL_OF_VECTOR | GDAL_OF_READONLY, nullptr, nullptr, nullptr));
  if (ds == nullptr) {
    const char* msg = CPLGetLastErrorMsg();
    throw MapError(path + ": cannot open as a vector map" +
                   (msg && *msg ? std::string(" (GDAL: ") + msg + ")" : std::string()));
  }
  if (ds->GetLayerCount() < 1) {
    GDALClose(ds);
    throw MapError(path + ": no layer");
  }
  return DatasetPtr(ds);
}

OGRLayer* first_layer(GDALDataset& ds, const std::string& path) {
  OGRLayer* layer = ds.GetLayer(0);
  if (layer->GetFeatureCount(TRUE) == 0)
    throw MapError(path + ": layer '" + layer->GetName() + "' is empty (no features)");
  if (layer->GetSpatialRef() == nullptr)
    throw MapError(path + ": layer '" + layer->GetName() +
                   "' has no CRS (a Shapefile needs its .prj; give the map a coordinate reference system)");
  return layer;
}

// "feature 3 (north-strip)": the FID and, where the map has one, the name or id attribute.
std::string feature_label(const std::string& path, OGRFeature& f) {
  std::string s = path + ": feature " + std::to_string(f.GetFID());
  for (const char* k : {"name", "id", "zone"}) {
    const int i = f.GetFieldIndex(k);
    if (i >= 0 && f.IsFieldSetAndNotNull(i)) {
      s += std::string(" (") + f.GetFieldAsString(i) + ")";
      break;
    }
  }
  return s;
}

std::string name_of(OGRFeature& f) {
  for (const char* k : {"name", "id", "zone"}) {
    const int i = f.GetFieldIndex(k);
    if (i >= 0 && f.IsFieldSetAndNotNull(i)) return f.GetFieldAsString(i);
  }
  return "feature " + std::to_string(f.GetFID());
}

// GEOS's reason a geometry is invalid ("Self-intersection[x y]"), empty when valid.
std::string invalid_reason(const OGRGeometry& g) {
  GEOSContextHandle_t ctx = GEOS_init_r();
  std::vector<unsigned char> wkb(static_cast<std::size_t>(g.WkbSize()));
  g.exportToWkb(wkbNDR, wkb.data());
  GEOSGeometry* gg = GEOSGeomFromWKB_buf_r(ctx, wkb.data(), wkb.size());
  std::string reason;
  if (gg == nullptr) {
    reason = "not readable by GEOS";
  } else {
    if (GEOSisValid_r(ctx, gg) != 1) {
      char* r = GEOSisValidReason_r(ctx, gg);
      reason = r ? r : "invalid";
      GEOSFree_r(ctx, r);
    }
    GEOSGeom_destroy_r(ctx, gg);
  }
  GEOS_finish_r(ctx);
  return reason;
}

void check_polygonal(const OGRGeometry* g, const std::string& label) {
  if (g == nullptr) throw MapError(label + ": no geometry");
  const auto t = wkbFlatten(g->getGeometryType());
  if (t != wkbPolygon && t != wkbMultiPolygon)
    throw MapError(label + ": geometry is " + OGRGeometryTypeToName(g->getGeometryType()) + ", a Polygon or MultiPolygon is needed");
  const std::string why = invalid_reason(*g);
  if (!why.empty())
    throw MapError(label + ": " +
                   (why.rfind("Self-intersection", 0) == 0 || why.rfind("Ring Self-intersection", 0) == 0
                        ? "self-intersecting polygon"
                        : "invalid polygon") +
                   " (GEOS: " + why + ")");
}

Ring to_ring(const OGRLinearRing& r) {
  Ring out;
  const int n = r.getNumPoints();
  for (int i = 0; i < n; ++i) out.push_back({r.getX(i), r.getY(i)});
  if (out.size() > 1 && out.front().x == out.back().x && out.front().y == out.back().y) out.pop_back();
  return out;
}

// Projected (local-frame) polygons of a polygonal geometry already in the frame's CRS.
void append_polygons(const OGRGeometry& g, const LocalFrame& frame, std::vector<Polygon>& out) {
  auto shift = [&](Ring r) {
    for (auto& p : r) p = {p.x - frame.origin_e, p.y - frame.origin_n};
    return r;
  };
  auto one = [&](const OGRPolygon& p) {
    Polygon poly;
    poly.outer = shift(to_ring(*p.getExteriorRing()));
    for (int i = 0; i < p.getNumInteriorRings(); ++i) poly.holes.push_back(shift(to_ring(*p.getInteriorRing(i))));
    out.push_back(std::move(poly));
  };
  if (wkbFlatten(g.getGeometryType()) == wkbPolygon) {
    one(*g.toPolygon());
  } else {
    for (const OGRPolygon* p : *g.toMultiPolygon()) one(*p);
  }
}

OGRSpatialReference srs_of(const LocalFrame& frame) {
  OGRSpatialReference s;
  if (s.SetFromUserInput(frame.crs.c_str()) != OGRERR_NONE)
    throw MapError("local frame: unknown CRS '" + frame.crs + "'");
  s.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  return s;
}

// Every feature's geometry, checked, transformed into the frame's CRS (caller owns them).
struct LoadedFeature {
  std::unique_ptr<OGRFeature> feature;
  std::unique_ptr<OGRGeometry> geometry;  // in the target CRS
  std::string label;
};

std::vector<LoadedFeature> load_polygons(const std::string& path, const OGRSpatialReference* target,
                                         OGRLayer*& layer_out, DatasetPtr& ds) {
  ds = open_vector(path);
  OGRLayer* layer = first_layer(*ds, path);
  layer_out = layer;
  OGRSpatialReference src(*layer->GetSpatialRef());
  src.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  std::unique_ptr<OGRCoordinateTransformation> ct;
  if (target != nullptr) {
    ct.reset(OGRCreateCoordinateTransformation(&src, target));
    if (!ct) throw MapError(path + ": no transformation from the map's CRS to " + std::string(target->GetName()));
  }
  std::vector<LoadedFeature> out;
  layer->ResetReading();
  for (OGRFeature* raw; (raw = layer->GetNextFeature()) != nullptr;) {
    LoadedFeature lf;
    lf.feature.reset(raw);
    lf.label = feature_label(path, *raw);
    const OGRGeometry* g = raw->GetGeometryRef();
    check_polygonal(g, lf.label);
    lf.geometry.reset(g->clone());
    if (ct && lf.geometry->transform(ct.get()) != OGRERR_NONE)
      throw MapError(lf.label + ": cannot be projected to " + std::string(target->GetName()));
    out.push_back(std::move(lf));
  }
  return out;
}

}  // namespace

LocalFrame utm_frame_for(double lon_deg, double lat_deg) {
  const int zone = std::clamp(static_cast<int>(std::floor((lon_deg + 180.0) / 6.0)) + 1, 1, 60);
  LocalFrame f;
  f.crs = "EPSG:" + std::to_string((lat_deg >= 0 ? 32600 : 32700) + zone);
  FrameTransform t(f);
  const Vec2 p = t.to_local(lon_deg, lat_deg);
  f.origin_e = std::round(p.x);
  f.origin_n = std::round(p.y);
  return f;
}

FrameTransform::FrameTransform(const LocalFrame& frame) : frame_(frame) {
  OGRSpatialReference wgs;
  wgs.SetWellKnownGeogCS("WGS84");
  wgs.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  OGRSpatialReference local = srs_of(frame);
  fwd_ = OGRCreateCoordinateTransformation(&wgs, &local);
  inv_ = OGRCreateCoordinateTransformation(&local, &wgs);
  if (fwd_ == nullptr || inv_ == nullptr) {
    OGRCoordinateTransformation::DestroyCT(static_cast<OGRCoordinateTransformation*>(fwd_));
    OGRCoordinateTransformation::DestroyCT(static_cast<OGRCoordinateTransformation*>(inv_));
    throw MapError("local frame: no WGS84 transformation for " + frame.crs);
  }
}

FrameTransform::~FrameTransform() {
  OGRCoordinateTransformation::DestroyCT(static_cast<OGRCoordinateTransformation*>(fwd_));
  OGRCoordinateTransformation::DestroyCT(static_cast<OGRCoordinateTransformation*>(inv_));
}

Vec2 FrameTransform::to_local(double lon_deg, double lat_deg) const {
  double x = lon_deg, y = lat_deg;
  if (!static_cast<OGRCoordinateTransformation*>(fwd_)->Transform(1, &x, &y))
    throw MapError("cannot project lon " + std::to_string(lon_deg) + " lat " + std::to_string(lat_deg));
  return {x - frame_.origin_e, y - frame_.origin_n};
}

void FrameTransform::to_wgs84(Vec2 p, double& lon_deg, double& lat_deg) const {
  double x = p.x + frame_.origin_e, y = p.y + frame_.origin_n;
  if (!static_cast<OGRCoordinateTransformation*>(inv_)->Transform(1, &x, &y))
    throw MapError("cannot unproject local point");
  lon_deg = x;
  lat_deg = y;
}

double FrameTransform::convergence_rad(double lon_deg, double lat_deg) const {
  // Direction of a small step due north, in grid coordinates.
  const Vec2 a = to_local(lon_deg, lat_deg), b = to_local(lon_deg, lat_deg + 1e-4);
  return -std::atan2(b.x - a.x, b.y - a.y);
}

std::vector<Polygon> load_boundary(const std::string& path, LocalFrame& frame_out) {
  DatasetPtr ds;
  OGRLayer* layer = nullptr;
  // First pass in WGS84 to find the centroid, then project into its UTM zone.
  OGRSpatialReference wgs;
  wgs.SetWellKnownGeogCS("WGS84");
  wgs.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  auto geo = load_polygons(path, &wgs, layer, ds);
  OGRMultiPolygon all;
  for (auto& f : geo) {
    if (wkbFlatten(f.geometry->getGeometryType()) == wkbPolygon)
      all.addGeometry(f.geometry.get());
    else
      for (const OGRPolygon* p : *f.geometry->toMultiPolygon()) all.addGeometry(p);
  }
  OGRPoint c;
  if (all.Centroid(&c) != OGRERR_NONE) throw MapError(path + ": cannot compute the boundary's centroid");
  const LocalFrame frame = utm_frame_for(c.getX(), c.getY());
  OGRSpatialReference target = srs_of(frame);
  auto projected = load_polygons(path, &target, layer, ds);
  std::vector<Polygon> out;
  for (auto& f : projected) append_polygons(*f.geometry, frame, out);
  frame_out = frame;
  return out;
}

std::vector<Zone> load_prescription(const std::string& path, const std::string& rate_attribute,
                                    const LocalFrame& frame) {
  DatasetPtr ds;
  OGRLayer* layer = nullptr;
  OGRSpatialReference target = srs_of(frame);
  auto features = load_polygons(path, &target, layer, ds);
  OGRFeatureDefn* defn = layer->GetLayerDefn();
  const int field = defn->GetFieldIndex(rate_attribute.c_str());
  if (field < 0) {
    std::string names;
    for (int i = 0; i < defn->GetFieldCount(); ++i)
      names += (i ? ", " : "") + std::string(defn->GetFieldDefn(i)->GetNameRef());
    throw MapError(path + ": layer '" + layer->GetName() + "' has no field '" + rate_attribute +
                   "' (rate_attribute in the job file; its fields: " + (names.empty() ? "none" : names) + ")");
  }
  const OGRFieldType type = defn->GetFieldDefn(field)->GetType();
  std::vector<Zone> zones;
  for (auto& f : features) {
    const std::string where = f.label + ": field '" + rate_attribute + "'";
    if (!f.feature->IsFieldSetAndNotNull(field)) throw MapError(where + " is missing (null)");
    double rate = 0.0;
    if (type == OFTReal || type == OFTInteger || type == OFTInteger64) {
      rate = f.feature->GetFieldAsDouble(field);
    } else {
      const std::string s = f.feature->GetFieldAsString(field);
      char* end = nullptr;
      rate = std::strtod(s.c_str(), &end);
      if (s.empty() || end == s.c_str() || *end != '\0') throw MapError(where + " = '" + s + "' is not a number (L/ha)");
    }
    if (!std::isfinite(rate) || rate < 0.0)
      throw MapError(where + " = " + std::to_string(rate) + ": a rate must be ≥ 0 L/ha (0 = do not spray)");
    std::vector<Polygon> polys;
    append_polygons(*f.geometry, frame, polys);
    for (auto& p : polys) zones.push_back({std::move(p), rate, name_of(*f.feature)});
  }
  // Zones must not overlap: a point would have two rates.
  for (std::size_t i = 0; i < features.size(); ++i) {
    OGREnvelope ei;
    features[i].geometry->getEnvelope(&ei);
    for (std::size_t j = i + 1; j < features.size(); ++j) {
      OGREnvelope ej;
      features[j].geometry->getEnvelope(&ej);
      if (!ei.Intersects(ej) || !features[i].geometry->Intersects(features[j].geometry.get())) continue;
      std::unique_ptr<OGRGeometry> x(features[i].geometry->Intersection(features[j].geometry.get()));
      const double area = x ? OGR_G_Area(OGRGeometry::ToHandle(x.get())) : 0.0;
      if (area > 0.01) {
        std::ostringstream m;
        m.precision(3);
        m << features[i].label << " and feature " << features[j].feature->GetFID() << " (" << name_of(*features[j].feature)
          << "): zones overlap by " << area << " m² (each point needs one rate)";
        throw MapError(m.str());
      }
    }
  }
  return zones;
}

std::vector<RouteLeg> load_route(const std::string& path, const LocalFrame& frame) {
  DatasetPtr ds = open_vector(path);
  OGRLayer* layer = first_layer(*ds, path);
  OGRSpatialReference src(*layer->GetSpatialRef());
  src.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  OGRSpatialReference target = srs_of(frame);
  std::unique_ptr<OGRCoordinateTransformation> ct(OGRCreateCoordinateTransformation(&src, &target));
  if (!ct) throw MapError(path + ": no transformation to " + frame.crs);
  const int field = layer->GetLayerDefn()->GetFieldIndex("speed_mps");
  if (field < 0) throw MapError(path + ": layer '" + std::string(layer->GetName()) + "' has no field 'speed_mps'");
  std::vector<RouteLeg> legs;
  layer->ResetReading();
  for (OGRFeature* raw; (raw = layer->GetNextFeature()) != nullptr;) {
    std::unique_ptr<OGRFeature> f(raw);
    const std::string label = feature_label(path, *f);
    if (!f->IsFieldSetAndNotNull(field)) throw MapError(label + ": field 'speed_mps' is missing");
    const double v = f->GetFieldAsDouble(field);
    if (!(v > 0.0 && v < 20.0)) throw MapError(label + ": field 'speed_mps' = " + std::string(f->GetFieldAsString(field)) + ": must be in (0, 20) m/s");
    const OGRGeometry* g = f->GetGeometryRef();
    if (g == nullptr || wkbFlatten(g->getGeometryType()) != wkbLineString)
      throw MapError(label + ": geometry must be a LineString");
    std::unique_ptr<OGRGeometry> p(g->clone());
    if (p->transform(ct.get()) != OGRERR_NONE) throw MapError(label + ": cannot be projected");
    const OGRLineString* ls = p->toLineString();
    RouteLeg leg;
    leg.speed_mps = v;
    for (int i = 0; i < ls->getNumPoints(); ++i) leg.points.push_back({ls->getX(i) - frame.origin_e, ls->getY(i) - frame.origin_n});
    if (leg.points.size() < 2) throw MapError(label + ": a route leg needs at least 2 points");
    legs.push_back(std::move(leg));
  }
  return legs;
}

}  // namespace spray::field::io
