#include "spray/record/isoxml.hpp"

#include <fmt/format.h>
#include <proj.h>

#include <pugixml.hpp>

#include <cmath>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>

#include "spray/record/job_record.hpp"

namespace spray::record {
namespace {

// Projected CRS → WGS84 lon/lat.
class ToWgs84 {
 public:
  explicit ToWgs84(int epsg) {
    ctx_ = proj_context_create();
    PJ* p = proj_create_crs_to_crs(ctx_, fmt::format("EPSG:{}", epsg).c_str(), "EPSG:4326", nullptr);
    if (p == nullptr) throw IsoxmlError(fmt::format("PROJ: no transformation from EPSG:{} to WGS84", epsg));
    pj_ = proj_normalize_for_visualization(ctx_, p);  // lon, lat order
    proj_destroy(p);
  }
  ~ToWgs84() {
    proj_destroy(pj_);
    proj_context_destroy(ctx_);
  }
  ToWgs84(const ToWgs84&) = delete;
  ToWgs84& operator=(const ToWgs84&) = delete;
  LonLat operator()(Point p) const {
    const PJ_COORD c = proj_trans(pj_, PJ_FWD, proj_coord(p.x, p.y, 0, 0));
    return {c.xy.x, c.xy.y};
  }

 private:
  PJ_CONTEXT* ctx_ = nullptr;
  PJ* pj_ = nullptr;
};

void put_u8(std::string& b, std::uint8_t v) { b.push_back(static_cast<char>(v)); }
void put_u16(std::string& b, std::uint16_t v) {
  for (int i = 0; i < 2; ++i) b.push_back(static_cast<char>(v >> (8 * i)));
}
void put_u32(std::string& b, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<char>(v >> (8 * i)));
}
void put_i32(std::string& b, std::int32_t v) { put_u32(b, static_cast<std::uint32_t>(v)); }

std::string iso_local(double t_s) {  // xs:dateTime, UTC
  const auto secs = static_cast<std::time_t>(std::floor(t_s));
  std::tm tm{};
  gmtime_r(&secs, &tm);
  return fmt::format("{:04}-{:02}-{:02}T{:02}:{:02}:{:02}", tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday, tm.tm_hour,
                     tm.tm_min, tm.tm_sec);
}

Point centroid(const std::vector<Point>& ring) {
  double a = 0.0, cx = 0.0, cy = 0.0;
  for (std::size_t i = 0; i + 1 < ring.size(); ++i) {
    const double c = ring[i].x * ring[i + 1].y - ring[i + 1].x * ring[i].y;
    a += c;
    cx += (ring[i].x + ring[i + 1].x) * c;
    cy += (ring[i].y + ring[i + 1].y) * c;
  }
  if (std::abs(a) < 1e-12) return ring.empty() ? Point{} : ring.front();
  return {cx / (3.0 * a), cy / (3.0 * a)};
}

std::string hex4(int ddi) { return fmt::format("{:04X}", ddi); }

}  // namespace

IsoxmlExport export_isoxml(const GpkgStore& store, const JobInfo& job, const std::string& dir) {
  const std::vector<AsAppliedRecord> recs = store.read(job.id, job.rig_id);
  const std::filesystem::path out = std::filesystem::path(dir) / "TASKDATA";
  std::filesystem::create_directories(out);
  const ToWgs84 to_wgs(store.srs_id());

  int max_section = 0;
  for (const auto& r : recs) max_section = std::max(max_section, r.section);
  const int n_sections = recs.empty() ? 0 : max_section + 1;
  if (n_sections * 4 > 256) throw IsoxmlError("ISOXML export: more than 64 sections");

  // TimeLog header: position (north, east, status) and four values per section element.
  pugi::xml_document tlg;
  pugi::xml_node tim = tlg.append_child("TIM");
  tim.append_attribute("A") = "";
  tim.append_attribute("D") = "4";
  pugi::xml_node ptn = tim.append_child("PTN");
  ptn.append_attribute("A") = "";
  ptn.append_attribute("B") = "";
  ptn.append_attribute("D") = "";
  auto det_id = [](int section) { return fmt::format("DET-{}", section + 2); };
  for (int s = 0; s < n_sections; ++s) {
    for (int ddi : {kDdiActualVolumePerArea, kDdiActualWorkingWidth, kDdiEffectiveTotalDistance, kDdiActualWorkState}) {
      pugi::xml_node dlv = tim.append_child("DLV");
      dlv.append_attribute("A") = hex4(ddi).c_str();
      dlv.append_attribute("B") = "";
      dlv.append_attribute("C") = det_id(s).c_str();
    }
  }
  if (!tlg.save_file((out / "TLG00001.XML").c_str(), "  ", pugi::format_default, pugi::encoding_utf8))
    throw IsoxmlError("cannot write TLG00001.XML");

  std::string bin;
  std::vector<double> distance_mm(static_cast<std::size_t>(n_sections), 0.0);
  IsoxmlExport res;
  double area_m2 = 0.0;
  for (const auto& r : recs) {
    // Width: the ring starts on the right edge and its last open point is the left edge at the
    // same instant (IntervalAggregator); distance = area / width.
    const std::size_t n = r.ring.size() - 1;
    const double w = std::hypot(r.ring.front().x - r.ring[n - 1].x, r.ring.front().y - r.ring[n - 1].y);
    const double d_m = w > 0 ? r.area_m2 / w : 0.0;
    auto& dist = distance_mm[static_cast<std::size_t>(r.section)];
    dist += d_m * 1000.0;
    const auto secs = static_cast<std::time_t>(std::floor(r.t_end_s));
    const double ms_of_day = std::fmod(r.t_end_s, 86400.0) * 1000.0;
    const auto days = static_cast<std::uint16_t>(secs / 86400 - 3652);  // 1970→1980: 3652 days
    put_u32(bin, static_cast<std::uint32_t>(std::llround(ms_of_day)));
    put_u16(bin, days);
    const LonLat ll = to_wgs(centroid(r.ring));
    put_i32(bin, static_cast<std::int32_t>(std::llround(ll.lat * 1e7)));
    put_i32(bin, static_cast<std::int32_t>(std::llround(ll.lon * 1e7)));
    put_u8(bin, static_cast<std::uint8_t>(r.fix_quality));
    put_u8(bin, 4);
    const int base = r.section * 4;
    put_u8(bin, static_cast<std::uint8_t>(base));
    put_i32(bin, static_cast<std::int32_t>(std::llround(r.applied_rate_lpha * 1e4)));
    put_u8(bin, static_cast<std::uint8_t>(base + 1));
    put_i32(bin, static_cast<std::int32_t>(std::llround(w * 1000.0)));
    put_u8(bin, static_cast<std::uint8_t>(base + 2));
    put_i32(bin, static_cast<std::int32_t>(std::llround(dist)));
    put_u8(bin, static_cast<std::uint8_t>(base + 3));
    put_i32(bin, 1);
    ++res.records;
    area_m2 += r.area_m2;
    res.volume_l += r.volume_l;
  }
  {
    std::ofstream f(out / "TLG00001.BIN", std::ios::binary);
    f.write(bin.data(), static_cast<std::streamsize>(bin.size()));
    if (!f) throw IsoxmlError("cannot write TLG00001.BIN");
  }
  res.area_ha = area_m2 * 1e-4;

  const Coverage cov = Coverage::from_records(recs);
  const JobSummary sum = summarise(job, recs, store.faults(job.id), cov, store.srs_id());

  pugi::xml_document doc;
  auto decl = doc.append_child(pugi::node_declaration);
  decl.append_attribute("version") = "1.0";
  decl.append_attribute("encoding") = "UTF-8";
  pugi::xml_node root = doc.append_child("ISO11783_TaskData");
  root.append_attribute("VersionMajor") = "4";
  root.append_attribute("VersionMinor") = "3";
  root.append_attribute("ManagementSoftwareManufacturer") = "spray-rig";
  root.append_attribute("ManagementSoftwareVersion") = "0.1";
  root.append_attribute("TaskControllerManufacturer") = "spray-rig";
  root.append_attribute("TaskControllerVersion") = "0.1";
  root.append_attribute("DataTransferOrigin") = "2";  // from the machine
  auto child = [](pugi::xml_node p, const char* tag, std::initializer_list<std::pair<const char*, std::string>> a) {
    pugi::xml_node n = p.append_child(tag);
    for (const auto& [k, v] : a) n.append_attribute(k) = v.c_str();
    return n;
  };
  child(root, "CTP", {{"A", "CTP1"}, {"B", job.crop.eppo_code}});
  child(root, "PDT", {{"A", "PDT1"}, {"B", fmt::format("{} ({})", job.product.name, job.product.authorisation_number)}});
  child(root, "WKR", {{"A", "WKR1"}, {"B", job.operator_name}});
  child(root, "PFD", {{"A", "PFD1"}, {"C", job.field_name}, {"D", fmt::format("{:.0f}", cov.area_m2())}, {"G", "CTP1"}});
  pugi::xml_node dvc = child(root, "DVC", {{"A", "DVC1"}, {"B", job.rig_id}, {"D", "A00086000CA00000"},
                                           {"F", "FF000000000000"}, {"G", "FF000000006E65"}});
  child(dvc, "DET", {{"A", "DET-1"}, {"B", "1"}, {"C", "1"}, {"D", "sprayer"}, {"E", "0"}, {"F", "0"}});
  for (int s = 0; s < n_sections; ++s)
    child(dvc, "DET", {{"A", det_id(s)}, {"B", std::to_string(s + 2)}, {"C", "4"},
                       {"D", fmt::format("section {}", s + 1)}, {"E", std::to_string(s + 1)}, {"F", "1"}});
  pugi::xml_node tsk = child(root, "TSK", {{"A", "TSK1"}, {"B", job.id}, {"E", "PFD1"}, {"F", "WKR1"}, {"G", "4"}});
  pugi::xml_node ttim = child(tsk, "TIM", {{"A", iso_local(sum.start_s)}, {"B", iso_local(sum.end_s)}, {"D", "4"}});
  child(ttim, "DLV", {{"A", hex4(kDdiTotalArea)}, {"B", fmt::format("{:.0f}", area_m2)}, {"C", "DET-1"}});
  child(ttim, "DLV", {{"A", hex4(kDdiTotalVolume)}, {"B", fmt::format("{:.0f}", res.volume_l)}, {"C", "DET-1"}});
  child(tsk, "TLG", {{"A", "TLG00001"}, {"C", "1"}});  // C: binary time log
  child(tsk, "DAN", {{"A", "DAN1"}, {"C", "DVC1"}});
  child(tsk, "PAN", {{"A", "PDT1"}, {"E", "DVC1"}});
  res.taskdata_path = (out / "TASKDATA.XML").string();
  if (!doc.save_file(res.taskdata_path.c_str(), "  ", pugi::format_default, pugi::encoding_utf8))
    throw IsoxmlError("cannot write " + res.taskdata_path);
  return res;
}

Prescription import_treatment_zones(const std::string& path, const std::string& task_designator) {
  pugi::xml_document doc;
  const pugi::xml_parse_result pr = doc.load_file(path.c_str());
  if (!pr) throw IsoxmlError(fmt::format("{}: offset {}: {}", path, pr.offset, pr.description()));
  pugi::xml_node root = doc.child("ISO11783_TaskData");
  if (!root) throw IsoxmlError(fmt::format("{}: no ISO11783_TaskData root element", path));
  pugi::xml_node tsk;
  for (pugi::xml_node t : root.children("TSK")) {
    if (task_designator.empty() || task_designator == t.attribute("B").value()) {
      tsk = t;
      break;
    }
  }
  if (!tsk)
    throw IsoxmlError(task_designator.empty() ? fmt::format("{}: no TSK element", path)
                                              : fmt::format("{}: no TSK with B=\"{}\"", path, task_designator));
  Prescription p;
  p.task_designator = tsk.attribute("B").value();
  if (tsk.attribute("H")) p.default_zone_code = tsk.attribute("H").as_int(-1);
  const auto number = [&](pugi::xml_node n, const char* attr, const std::string& where) {
    const pugi::xml_attribute a = n.attribute(attr);
    char* end = nullptr;
    const double v = a ? std::strtod(a.value(), &end) : NAN;
    if (!a || end == a.value() || *end != '\0' || !std::isfinite(v))
      throw IsoxmlError(fmt::format("{}: {}: attribute {} is missing or not a number", path, where, attr));
    return v;
  };
  for (pugi::xml_node z : tsk.children("TZN")) {
    TreatmentZone zone;
    const std::string zwhere = fmt::format("TSK {} TZN A={}", p.task_designator, z.attribute("A").value());
    zone.code = static_cast<int>(number(z, "A", zwhere));
    zone.designator = z.attribute("B").value();
    for (pugi::xml_node pdv : z.children("PDV")) {
      const int ddi = static_cast<int>(std::strtol(pdv.attribute("A").value(), nullptr, 16));
      if (ddi == kDdiSetpointVolumePerArea) zone.rate_lpha = number(pdv, "B", zwhere + " PDV") * 1e-4;
    }
    for (pugi::xml_node pln : z.children("PLN")) {
      std::vector<ZoneRing> poly;
      for (pugi::xml_node lsn : pln.children("LSN")) {
        ZoneRing ring;
        ring.exterior = lsn.attribute("A").as_int(1) == 1;
        for (pugi::xml_node pnt : lsn.children("PNT"))
          ring.points.push_back({number(pnt, "D", zwhere + " PNT"), number(pnt, "C", zwhere + " PNT")});
        if (ring.points.size() < 3)
          throw IsoxmlError(fmt::format("{}: {}: a polygon ring has {} points (at least 3)", path, zwhere,
                                        ring.points.size()));
        poly.push_back(std::move(ring));
      }
      if (!poly.empty()) zone.polygons.push_back(std::move(poly));
    }
    p.zones.push_back(std::move(zone));
  }
  return p;
}

}  // namespace spray::record
