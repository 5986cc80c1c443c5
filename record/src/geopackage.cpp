#include "spray/record/geopackage.hpp"

#include <fmt/format.h>
#include <proj.h>
#include <sqlite3.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <ctime>

namespace spray::record {
namespace {

constexpr int kGpkgApplicationId = 0x47504B47;  // "GPKG"
constexpr int kGpkgUserVersion = 10300;         // 1.3.0

void put_u32(std::vector<std::uint8_t>& b, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void put_f64(std::vector<std::uint8_t>& b, double v) {
  std::uint64_t u = 0;
  std::memcpy(&u, &v, 8);
  for (int i = 0; i < 8; ++i) b.push_back(static_cast<std::uint8_t>(u >> (8 * i)));
}
std::uint32_t get_u32(const std::uint8_t* p) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(p[i]) << (8 * i);
  return v;
}
double get_f64(const std::uint8_t* p) {
  std::uint64_t u = 0;
  for (int i = 0; i < 8; ++i) u |= static_cast<std::uint64_t>(p[i]) << (8 * i);
  double v = 0.0;
  std::memcpy(&v, &u, 8);
  return v;
}

std::string crs_wkt(int epsg) {
  PJ_CONTEXT* ctx = proj_context_create();
  PJ* crs = proj_create(ctx, fmt::format("EPSG:{}", epsg).c_str());
  std::string wkt;
  if (crs != nullptr) {
    const char* w = proj_as_wkt(ctx, crs, PJ_WKT1_GDAL, nullptr);
    if (w != nullptr) wkt = w;
    proj_destroy(crs);
  }
  proj_context_destroy(ctx);
  if (wkt.empty()) throw GpkgError(fmt::format("EPSG:{} is not a CRS PROJ knows", epsg));
  return wkt;
}

std::string iso_utc(double t_s) {
  const auto secs = static_cast<std::time_t>(std::floor(t_s));
  std::tm tm{};
  gmtime_r(&secs, &tm);
  const int ms = static_cast<int>(std::lround((t_s - std::floor(t_s)) * 1000.0)) % 1000;
  return fmt::format("{:04}-{:02}-{:02}T{:02}:{:02}:{:02}.{:03}Z", tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday,
                     tm.tm_hour, tm.tm_min, tm.tm_sec, ms);
}

class Stmt {
 public:
  Stmt(sqlite3* db, const char* sql) : db_(db) {
    if (sqlite3_prepare_v2(db, sql, -1, &s_, nullptr) != SQLITE_OK)
      throw GpkgError(fmt::format("GeoPackage: {} (in: {})", sqlite3_errmsg(db), sql));
  }
  ~Stmt() { sqlite3_finalize(s_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;
  Stmt& bind(int i, const std::string& v) {
    sqlite3_bind_text(s_, i, v.c_str(), static_cast<int>(v.size()), nullptr);
    return *this;
  }
  Stmt& bind(int i, double v) {
    sqlite3_bind_double(s_, i, v);
    return *this;
  }
  Stmt& bind(int i, int v) {
    sqlite3_bind_int(s_, i, v);
    return *this;
  }
  Stmt& bind(int i, const std::vector<std::uint8_t>& v) {
    sqlite3_bind_blob(s_, i, v.data(), static_cast<int>(v.size()), nullptr);
    return *this;
  }
  bool step() {
    const int rc = sqlite3_step(s_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    throw GpkgError(fmt::format("GeoPackage: {}", sqlite3_errmsg(db_)));
  }
  void reset() {
    sqlite3_reset(s_);
    sqlite3_clear_bindings(s_);
  }
  sqlite3_stmt* get() const { return s_; }
  double d(int c) const { return sqlite3_column_double(s_, c); }
  int i(int c) const { return sqlite3_column_int(s_, c); }
  long l(int c) const { return static_cast<long>(sqlite3_column_int64(s_, c)); }
  std::string t(int c) const {
    const auto* p = sqlite3_column_text(s_, c);
    return p ? std::string(reinterpret_cast<const char*>(p)) : std::string();
  }

 private:
  sqlite3* db_;
  sqlite3_stmt* s_ = nullptr;
};

}  // namespace

std::vector<std::uint8_t> gpkg_blob_from_wkb(const std::vector<std::uint8_t>& wkb, int srs_id, double minx,
                                             double maxx, double miny, double maxy) {
  std::vector<std::uint8_t> b{'G', 'P', 0, 0x03};  // version 1; flags: little-endian, xy envelope
  put_u32(b, static_cast<std::uint32_t>(srs_id));
  put_f64(b, minx);
  put_f64(b, maxx);
  put_f64(b, miny);
  put_f64(b, maxy);
  b.insert(b.end(), wkb.begin(), wkb.end());
  return b;
}

std::vector<std::uint8_t> gpkg_polygon_blob(const std::vector<Point>& ring, int srs_id) {
  double minx = HUGE_VAL, maxx = -HUGE_VAL, miny = HUGE_VAL, maxy = -HUGE_VAL;
  std::vector<std::uint8_t> wkb{1};  // little-endian
  put_u32(wkb, 3);                   // Polygon
  put_u32(wkb, 1);
  put_u32(wkb, static_cast<std::uint32_t>(ring.size()));
  for (const Point& p : ring) {
    put_f64(wkb, p.x);
    put_f64(wkb, p.y);
    minx = std::min(minx, p.x);
    maxx = std::max(maxx, p.x);
    miny = std::min(miny, p.y);
    maxy = std::max(maxy, p.y);
  }
  return gpkg_blob_from_wkb(wkb, srs_id, minx, maxx, miny, maxy);
}

std::vector<Point> polygon_from_gpkg_blob(const std::uint8_t* d, std::size_t n) {
  if (n < 8 || d[0] != 'G' || d[1] != 'P') throw GpkgError("not a GeoPackage geometry blob");
  const int env = (d[3] >> 1) & 0x7;
  static constexpr std::size_t kEnvBytes[] = {0, 32, 48, 48, 64};
  if (env > 4) throw GpkgError("bad GeoPackage envelope code");
  std::size_t o = 8 + kEnvBytes[env];
  if (n < o + 13 || d[o] != 1 || get_u32(d + o + 1) != 3) throw GpkgError("geometry is not a little-endian POLYGON");
  const std::uint32_t rings = get_u32(d + o + 5);
  if (rings < 1) return {};
  const std::uint32_t pts = get_u32(d + o + 9);
  o += 13;
  if (n < o + std::size_t{pts} * 16) throw GpkgError("truncated POLYGON");
  std::vector<Point> ring(pts);
  for (std::uint32_t i = 0; i < pts; ++i) ring[i] = {get_f64(d + o + 16 * i), get_f64(d + o + 16 * i + 8)};
  return ring;
}

GpkgStore::GpkgStore(const std::string& path, Crs crs) : crs_(crs) {
  if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr) != SQLITE_OK) {
    const std::string msg = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw GpkgError(fmt::format("{}: cannot open GeoPackage: {}", path, msg));
  }
  try {
    sqlite3_busy_timeout(db_, 5000);
    exec("PRAGMA journal_mode=WAL");
    exec("PRAGMA synchronous=FULL");  // a commit is on disk before it returns (power cut too)
    exec(fmt::format("PRAGMA application_id={}", kGpkgApplicationId).c_str());
    exec(fmt::format("PRAGMA user_version={}", kGpkgUserVersion).c_str());
    const std::string wkt = crs_wkt(crs.epsg);
    exec("BEGIN");
    exec(R"(CREATE TABLE IF NOT EXISTS gpkg_spatial_ref_sys (
      srs_name TEXT NOT NULL, srs_id INTEGER PRIMARY KEY, organization TEXT NOT NULL,
      organization_coordsys_id INTEGER NOT NULL, definition TEXT NOT NULL, description TEXT))");
    exec(R"(CREATE TABLE IF NOT EXISTS gpkg_contents (
      table_name TEXT NOT NULL PRIMARY KEY, data_type TEXT NOT NULL, identifier TEXT UNIQUE,
      description TEXT DEFAULT '', last_change DATETIME NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ','now')),
      min_x DOUBLE, min_y DOUBLE, max_x DOUBLE, max_y DOUBLE, srs_id INTEGER,
      CONSTRAINT fk_gc_r_srs_id FOREIGN KEY (srs_id) REFERENCES gpkg_spatial_ref_sys(srs_id)))");
    exec(R"(CREATE TABLE IF NOT EXISTS gpkg_geometry_columns (
      table_name TEXT NOT NULL, column_name TEXT NOT NULL, geometry_type_name TEXT NOT NULL,
      srs_id INTEGER NOT NULL, z TINYINT NOT NULL, m TINYINT NOT NULL,
      CONSTRAINT pk_geom_cols PRIMARY KEY (table_name, column_name),
      CONSTRAINT fk_gc_tn FOREIGN KEY (table_name) REFERENCES gpkg_contents(table_name),
      CONSTRAINT fk_gc_srs FOREIGN KEY (srs_id) REFERENCES gpkg_spatial_ref_sys (srs_id)))");
    exec(R"(INSERT OR IGNORE INTO gpkg_spatial_ref_sys VALUES
      ('Undefined cartesian SRS', -1, 'NONE', -1, 'undefined', 'undefined cartesian coordinate reference system'),
      ('Undefined geographic SRS', 0, 'NONE', 0, 'undefined', 'undefined geographic coordinate reference system'))");
    {
      Stmt s(db_, "INSERT OR IGNORE INTO gpkg_spatial_ref_sys VALUES (?, ?, 'EPSG', ?, ?, '')");
      s.bind(1, fmt::format("EPSG:{}", crs.epsg)).bind(2, crs.epsg).bind(3, crs.epsg).bind(4, wkt).step();
    }
    exec(R"(CREATE TABLE IF NOT EXISTS as_applied (
      fid INTEGER PRIMARY KEY AUTOINCREMENT, geom POLYGON, job_id TEXT NOT NULL, rig_id TEXT NOT NULL,
      section INTEGER NOT NULL, time TEXT NOT NULL, t_start_s REAL NOT NULL, t_end_s REAL NOT NULL,
      target_rate_lpha REAL, applied_rate_lpha REAL, pressure_bar REAL, speed_mps REAL,
      fix_quality INTEGER, volume_l REAL, area_m2 REAL,
      UNIQUE (job_id, rig_id, section, t_start_s)))");
    exec(R"(CREATE TABLE IF NOT EXISTS job_record (
      fid INTEGER PRIMARY KEY AUTOINCREMENT, geom MULTIPOLYGON, job_id TEXT NOT NULL UNIQUE,
      treated_area_ha REAL, volume_l REAL, record_json TEXT NOT NULL))");
    exec(R"(CREATE TABLE IF NOT EXISTS job_faults (
      id INTEGER PRIMARY KEY AUTOINCREMENT, job_id TEXT NOT NULL, t_s REAL NOT NULL, time TEXT NOT NULL,
      code TEXT NOT NULL, text TEXT, UNIQUE (job_id, t_s, code)))");
    for (const char* t : {"as_applied", "job_record"}) {
      Stmt c(db_, "INSERT OR IGNORE INTO gpkg_contents (table_name, data_type, identifier, srs_id) "
                  "VALUES (?, 'features', ?, ?)");
      c.bind(1, std::string(t)).bind(2, std::string(t)).bind(3, crs.epsg).step();
      Stmt g(db_, "INSERT OR IGNORE INTO gpkg_geometry_columns VALUES (?, 'geom', ?, ?, 0, 0)");
      g.bind(1, std::string(t))
          .bind(2, std::string(std::strcmp(t, "as_applied") == 0 ? "POLYGON" : "MULTIPOLYGON"))
          .bind(3, crs.epsg)
          .step();
    }
    exec("INSERT OR IGNORE INTO gpkg_contents (table_name, data_type, identifier) "
         "VALUES ('job_faults', 'attributes', 'job_faults')");
    exec("COMMIT");
  } catch (...) {
    sqlite3_close(db_);
    db_ = nullptr;
    throw;
  }
}

GpkgStore::~GpkgStore() { sqlite3_close(db_); }

void GpkgStore::exec(const char* sql) const {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &err) != SQLITE_OK) {
    std::string msg = err ? err : "unknown error";
    sqlite3_free(err);
    throw GpkgError(fmt::format("GeoPackage: {}", msg));
  }
}

int GpkgStore::write(const std::vector<AsAppliedRecord>& records) {
  if (records.empty()) return 0;
  int inserted = 0;
  exec("BEGIN IMMEDIATE");
  try {
    Stmt s(db_, R"(INSERT INTO as_applied (geom, job_id, rig_id, section, time, t_start_s, t_end_s,
        target_rate_lpha, applied_rate_lpha, pressure_bar, speed_mps, fix_quality, volume_l, area_m2)
        VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?) ON CONFLICT DO NOTHING)");
    for (const AsAppliedRecord& r : records) {
      const std::vector<std::uint8_t> blob = gpkg_polygon_blob(r.ring, crs_.epsg);
      const std::string time = iso_utc(r.t_start_s);
      s.bind(1, blob).bind(2, r.job_id).bind(3, r.rig_id).bind(4, r.section).bind(5, time);
      s.bind(6, r.t_start_s).bind(7, r.t_end_s).bind(8, r.target_rate_lpha).bind(9, r.applied_rate_lpha);
      s.bind(10, r.pressure_bar).bind(11, r.speed_mps).bind(12, r.fix_quality).bind(13, r.volume_l);
      s.bind(14, r.area_m2);
      s.step();
      inserted += sqlite3_changes(db_);
      s.reset();
    }
    exec("COMMIT");
  } catch (...) {
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    throw;
  }
  return inserted;
}

void GpkgStore::write_fault(const std::string& job_id, const Fault& f) {
  Stmt s(db_, "INSERT INTO job_faults (job_id, t_s, time, code, text) VALUES (?,?,?,?,?) ON CONFLICT DO NOTHING");
  s.bind(1, job_id).bind(2, f.t_s).bind(3, iso_utc(f.t_s)).bind(4, f.code).bind(5, f.text).step();
}

std::vector<AsAppliedRecord> GpkgStore::read(const std::string& job_id, const std::string& rig_id) const {
  Stmt s(db_, R"(SELECT geom, job_id, rig_id, section, t_start_s, t_end_s, target_rate_lpha, applied_rate_lpha,
      pressure_bar, speed_mps, fix_quality, volume_l, area_m2 FROM as_applied
      WHERE job_id = ?1 AND (?2 = '' OR rig_id = ?2) ORDER BY t_start_s, section)");
  s.bind(1, job_id).bind(2, rig_id);
  std::vector<AsAppliedRecord> out;
  while (s.step()) {
    AsAppliedRecord r;
    const auto* blob = static_cast<const std::uint8_t*>(sqlite3_column_blob(s.get(), 0));
    r.ring = polygon_from_gpkg_blob(blob, static_cast<std::size_t>(sqlite3_column_bytes(s.get(), 0)));
    r.job_id = s.t(1);
    r.rig_id = s.t(2);
    r.section = s.i(3);
    r.t_start_s = s.d(4);
    r.t_end_s = s.d(5);
    r.target_rate_lpha = s.d(6);
    r.applied_rate_lpha = s.d(7);
    r.pressure_bar = s.d(8);
    r.speed_mps = s.d(9);
    r.fix_quality = s.i(10);
    r.volume_l = s.d(11);
    r.area_m2 = s.d(12);
    out.push_back(std::move(r));
  }
  return out;
}

std::vector<Fault> GpkgStore::faults(const std::string& job_id) const {
  Stmt s(db_, "SELECT t_s, code, text FROM job_faults WHERE job_id = ? ORDER BY t_s");
  s.bind(1, job_id);
  std::vector<Fault> out;
  while (s.step()) out.push_back({s.d(0), s.t(1), s.t(2)});
  return out;
}

double GpkgStore::last_t_end(const std::string& job_id, const std::string& rig_id) const {
  Stmt s(db_, "SELECT COALESCE(MAX(t_end_s), 0) FROM as_applied WHERE job_id = ?1 AND (?2 = '' OR rig_id = ?2)");
  s.bind(1, job_id).bind(2, rig_id);
  s.step();
  return s.d(0);
}

long GpkgStore::count(const std::string& job_id) const {
  Stmt s(db_, "SELECT COUNT(*) FROM as_applied WHERE job_id = ?");
  s.bind(1, job_id);
  s.step();
  return s.l(0);
}

void GpkgStore::write_job_record(const std::string& job_id, const std::string& json,
                                 const std::vector<std::uint8_t>& blob, double area_ha, double volume_l) {
  Stmt s(db_, R"(INSERT INTO job_record (geom, job_id, treated_area_ha, volume_l, record_json) VALUES (?,?,?,?,?)
      ON CONFLICT (job_id) DO UPDATE SET geom = excluded.geom, treated_area_ha = excluded.treated_area_ha,
      volume_l = excluded.volume_l, record_json = excluded.record_json)");
  s.bind(1, blob).bind(2, job_id).bind(3, area_ha).bind(4, volume_l).bind(5, json).step();
}

std::string GpkgStore::job_record_json(const std::string& job_id) const {
  Stmt s(db_, "SELECT record_json FROM job_record WHERE job_id = ?");
  s.bind(1, job_id);
  return s.step() ? s.t(0) : std::string();
}

}  // namespace spray::record
