#include "spray/record/postgis_sync.hpp"

#include <fmt/format.h>
#include <libpq-fe.h>
#include <sqlite3.h>

#include <array>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace spray::record {
namespace {

struct PgConn {
  PGconn* c = nullptr;
  ~PgConn() { PQfinish(c); }
};

struct PgResult {
  PGresult* r = nullptr;
  ~PgResult() { PQclear(r); }
};

void pg_exec(PGconn* c, const char* sql) {
  PgResult r{PQexec(c, sql)};
  const auto st = PQresultStatus(r.r);
  if (st != PGRES_COMMAND_OK && st != PGRES_TUPLES_OK)
    throw SyncError(fmt::format("PostgreSQL: {} (in: {})", PQerrorMessage(c), sql));
}

// The WKB inside a GeoPackage geometry blob (header and envelope skipped).
std::string wkb_of(const void* blob, int n) {
  const auto* d = static_cast<const unsigned char*>(blob);
  if (n < 8 || d[0] != 'G' || d[1] != 'P') throw SyncError("GeoPackage row without a GeoPackage geometry");
  static constexpr int kEnvBytes[] = {0, 32, 48, 48, 64};
  const int env = (d[3] >> 1) & 0x7;
  if (env > 4) throw SyncError("bad GeoPackage envelope code");
  const int o = 8 + kEnvBytes[env];
  return std::string(reinterpret_cast<const char*>(d + o), static_cast<std::size_t>(n - o));
}

constexpr const char* kSchema = R"(
CREATE EXTENSION IF NOT EXISTS postgis;
CREATE TABLE IF NOT EXISTS as_applied (
  id bigserial PRIMARY KEY, job_id text NOT NULL, rig_id text NOT NULL, section integer NOT NULL,
  t_start_s double precision NOT NULL, t_end_s double precision NOT NULL, time timestamptz NOT NULL,
  target_rate_lpha double precision, applied_rate_lpha double precision, pressure_bar double precision,
  speed_mps double precision, fix_quality integer, volume_l double precision, area_m2 double precision,
  geom geometry(Polygon) NOT NULL,
  UNIQUE (job_id, rig_id, section, t_start_s));
CREATE INDEX IF NOT EXISTS as_applied_geom ON as_applied USING gist (geom);
CREATE TABLE IF NOT EXISTS job_record (
  job_id text PRIMARY KEY, treated_area_ha double precision, volume_l double precision,
  record jsonb NOT NULL, geom geometry(MultiPolygon));
CREATE TABLE IF NOT EXISTS sync_state (source text PRIMARY KEY, last_fid bigint NOT NULL);
)";

}  // namespace

SyncResult sync_to_postgis(const std::string& gpkg_path, const std::string& conninfo, const SyncOptions& opt) {
  const std::string source = opt.source.empty() ? std::filesystem::path(gpkg_path).filename().string() : opt.source;
  sqlite3* raw = nullptr;
  if (sqlite3_open_v2(gpkg_path.c_str(), &raw, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    sqlite3_close(raw);
    throw SyncError(fmt::format("{}: cannot open the GeoPackage", gpkg_path));
  }
  std::unique_ptr<sqlite3, int (*)(sqlite3*)> db(raw, sqlite3_close);
  sqlite3_busy_timeout(db.get(), 5000);

  PgConn pg{PQconnectdb(conninfo.c_str())};
  if (PQstatus(pg.c) != CONNECTION_OK) throw SyncError(fmt::format("PostgreSQL: {}", PQerrorMessage(pg.c)));
  PQsetNoticeProcessor(pg.c, [](void*, const char*) {}, nullptr);  // "already exists, skipping"
  pg_exec(pg.c, kSchema);

  SyncResult res;
  {
    const char* params[1] = {source.c_str()};
    PgResult r{PQexecParams(pg.c, "SELECT last_fid FROM sync_state WHERE source = $1", 1, nullptr, params, nullptr,
                            nullptr, 0)};
    if (PQresultStatus(r.r) != PGRES_TUPLES_OK) throw SyncError(fmt::format("PostgreSQL: {}", PQerrorMessage(pg.c)));
    if (PQntuples(r.r) == 1) res.last_fid = std::stol(PQgetvalue(r.r, 0, 0));
  }

  sqlite3_stmt* sel = nullptr;
  if (sqlite3_prepare_v2(db.get(),
                         "SELECT fid, geom, job_id, rig_id, section, t_start_s, t_end_s, target_rate_lpha, "
                         "applied_rate_lpha, pressure_bar, speed_mps, fix_quality, volume_l, area_m2, "
                         "(SELECT srs_id FROM gpkg_geometry_columns WHERE table_name = 'as_applied') "
                         "FROM as_applied WHERE fid > ? ORDER BY fid LIMIT ?",
                         -1, &sel, nullptr) != SQLITE_OK)
    throw SyncError(fmt::format("{}: {}", gpkg_path, sqlite3_errmsg(db.get())));
  std::unique_ptr<sqlite3_stmt, int (*)(sqlite3_stmt*)> sel_guard(sel, sqlite3_finalize);

  const char* insert_sql =
      "INSERT INTO as_applied (job_id, rig_id, section, t_start_s, t_end_s, time, target_rate_lpha, "
      "applied_rate_lpha, pressure_bar, speed_mps, fix_quality, volume_l, area_m2, geom) VALUES "
      "($1, $2, $3, $4, $5, to_timestamp($4::double precision), $6, $7, $8, $9, $10, $11, $12, "
      "ST_SetSRID(ST_GeomFromWKB($13), $14::integer)) ON CONFLICT DO NOTHING";
  {
    PgResult r{PQprepare(pg.c, "ins", insert_sql, 14, nullptr)};
    if (PQresultStatus(r.r) != PGRES_COMMAND_OK) throw SyncError(fmt::format("PostgreSQL: {}", PQerrorMessage(pg.c)));
  }
  for (;;) {
    sqlite3_reset(sel);
    sqlite3_bind_int64(sel, 1, res.last_fid);
    sqlite3_bind_int(sel, 2, opt.batch);
    long rows = 0, inserted = 0, last = res.last_fid;
    pg_exec(pg.c, "BEGIN");
    try {
      int rc;
      while ((rc = sqlite3_step(sel)) == SQLITE_ROW) {
        ++rows;
        last = static_cast<long>(sqlite3_column_int64(sel, 0));
        const std::string wkb = wkb_of(sqlite3_column_blob(sel, 1), sqlite3_column_bytes(sel, 1));
        std::array<std::string, 14> v;
        for (int i = 0; i < 12; ++i) {
          const unsigned char* t = sqlite3_column_text(sel, i + 2);
          v[static_cast<std::size_t>(i)] = t ? reinterpret_cast<const char*>(t) : "";
        }
        v[12] = wkb;
        const unsigned char* srs = sqlite3_column_text(sel, 14);
        v[13] = srs ? reinterpret_cast<const char*>(srs) : "0";
        std::array<const char*, 14> p{};
        std::array<int, 14> len{}, fmt_{};
        for (std::size_t i = 0; i < 14; ++i) {
          p[i] = v[i].empty() && i != 12 ? nullptr : v[i].data();
          len[i] = static_cast<int>(v[i].size());
          fmt_[i] = i == 12 ? 1 : 0;  // the WKB goes as binary
        }
        PgResult r{PQexecPrepared(pg.c, "ins", 14, p.data(), len.data(), fmt_.data(), 0)};
        if (PQresultStatus(r.r) != PGRES_COMMAND_OK) throw SyncError(fmt::format("PostgreSQL: {}", PQerrorMessage(pg.c)));
        inserted += std::atol(PQcmdTuples(r.r));
      }
      if (rc != SQLITE_DONE) throw SyncError(fmt::format("{}: {}", gpkg_path, sqlite3_errmsg(db.get())));
      if (rows > 0) {
        const std::string last_s = std::to_string(last);
        const char* params[2] = {source.c_str(), last_s.c_str()};
        PgResult r{PQexecParams(pg.c,
                                "INSERT INTO sync_state (source, last_fid) VALUES ($1, $2) "
                                "ON CONFLICT (source) DO UPDATE SET last_fid = excluded.last_fid",
                                2, nullptr, params, nullptr, nullptr, 0)};
        if (PQresultStatus(r.r) != PGRES_COMMAND_OK) throw SyncError(fmt::format("PostgreSQL: {}", PQerrorMessage(pg.c)));
      }
      pg_exec(pg.c, "COMMIT");
    } catch (...) {
      PQclear(PQexec(pg.c, "ROLLBACK"));
      throw;
    }
    if (rows == 0) break;
    res.read += rows;
    res.inserted += inserted;
    res.last_fid = last;
    if (opt.on_batch) opt.on_batch(last, inserted);
  }

  // Job records: few and small; each replaces the server's copy (a job record is completed later).
  sqlite3_stmt* jobs = nullptr;
  if (sqlite3_prepare_v2(db.get(),
                         "SELECT job_id, treated_area_ha, volume_l, record_json, geom, "
                         "(SELECT srs_id FROM gpkg_geometry_columns WHERE table_name = 'job_record') FROM job_record",
                         -1, &jobs, nullptr) == SQLITE_OK) {
    std::unique_ptr<sqlite3_stmt, int (*)(sqlite3_stmt*)> jobs_guard(jobs, sqlite3_finalize);
    while (sqlite3_step(jobs) == SQLITE_ROW) {
      std::array<std::string, 6> v;
      for (int i = 0; i < 4; ++i) {
        const unsigned char* t = sqlite3_column_text(jobs, i);
        v[static_cast<std::size_t>(i)] = t ? reinterpret_cast<const char*>(t) : "";
      }
      v[4] = wkb_of(sqlite3_column_blob(jobs, 4), sqlite3_column_bytes(jobs, 4));
      const unsigned char* srs = sqlite3_column_text(jobs, 5);
      v[5] = srs ? reinterpret_cast<const char*>(srs) : "0";
      std::array<const char*, 6> p{v[0].c_str(), v[1].c_str(), v[2].c_str(), v[3].c_str(), v[4].data(), v[5].c_str()};
      std::array<int, 6> len{0, 0, 0, 0, static_cast<int>(v[4].size()), 0}, fmt_{0, 0, 0, 0, 1, 0};
      PgResult r{PQexecParams(pg.c,
                              "INSERT INTO job_record (job_id, treated_area_ha, volume_l, record, geom) VALUES "
                              "($1, $2, $3, $4::jsonb, ST_SetSRID(ST_GeomFromWKB($5), $6::integer)) "
                              "ON CONFLICT (job_id) DO UPDATE SET treated_area_ha = excluded.treated_area_ha, "
                              "volume_l = excluded.volume_l, record = excluded.record, geom = excluded.geom",
                              6, nullptr, p.data(), len.data(), fmt_.data(), 0)};
      if (PQresultStatus(r.r) != PGRES_COMMAND_OK) throw SyncError(fmt::format("PostgreSQL: {}", PQerrorMessage(pg.c)));
      ++res.jobs;
    }
  }
  return res;
}

}  // namespace spray::record
