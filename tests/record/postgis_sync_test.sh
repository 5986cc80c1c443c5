#!/usr/bin/env bash
# spray-sync against a real PostgreSQL + PostGIS cluster in a temporary directory: the sync is
# SIGKILLed mid-transfer, restarted, run again, and run once more with its resume point erased; the
# server must end with exactly the GeoPackage's records (count, keys, area and volume totals).
# Exits 77 (ctest SKIP) only when the PostgreSQL server binaries are absent.
# Usage: postgis_sync_test.sh SPRAY_RECORD SPRAY_SYNC JOB_FILE
set -euo pipefail
record=$1 sync=$2 job=$3
pgbin=""
for d in /usr/lib/postgresql/*/bin; do [ -x "$d/initdb" ] && pgbin=$d; done
if [ -z "$pgbin" ]; then
  echo "SKIP: PostgreSQL server binaries not installed (postgresql, postgresql-15-postgis-3)"
  exit 77
fi
tmp=$(mktemp -d /tmp/spray_sync_test.XXXXXX)
chmod 755 "$tmp"
# PostgreSQL refuses to run as root: the cluster belongs to an unprivileged user.
as_pg=()
if [ "$(id -u)" -eq 0 ]; then
  pguser=nobody
  as_pg=(runuser -u "$pguser" --)
  mkdir "$tmp/pg" && chown "$pguser" "$tmp/pg"
else
  pguser=$(id -un)
  mkdir "$tmp/pg"
fi
cleanup() {
  "${as_pg[@]}" "$pgbin/pg_ctl" -D "$tmp/pg/data" -m immediate stop >/dev/null 2>&1 || true
  rm -rf "$tmp"
}
trap cleanup EXIT
"${as_pg[@]}" "$pgbin/initdb" -D "$tmp/pg/data" -U "$pguser" --auth=trust -E UTF8 >"$tmp/initdb.log" 2>&1 \
  || { cat "$tmp/initdb.log"; exit 1; }
# Unix socket only, in the temp dir: no TCP port is opened.
"${as_pg[@]}" "$pgbin/pg_ctl" -D "$tmp/pg/data" -l "$tmp/pg/server.log" -w -t 60 \
  -o "-c listen_addresses='' -k $tmp/pg -c fsync=off" start >/dev/null
"${as_pg[@]}" "$pgbin/createdb" -h "$tmp/pg" -U "$pguser" farm
db="host=$tmp/pg user=$pguser dbname=farm"
psql() { "$pgbin/psql" -h "$tmp/pg" -U "$pguser" -d farm -Atq -c "$1"; }

"$record" run --job "$job" --gpkg "$tmp/rig.gpkg" --sections 24 --duration 600 --speedup 0 >/dev/null
gp_count=$(ogrinfo -ro -q "$tmp/rig.gpkg" -sql "SELECT COUNT(*) AS n FROM as_applied" | sed -n 's/.*n (Integer\(64\)\?) = //p')
gp_area=$(ogrinfo -ro -q "$tmp/rig.gpkg" -sql "SELECT printf('%.6f', SUM(area_m2)) AS a FROM as_applied" | sed -n 's/.*a (String) = //p')
gp_vol=$(ogrinfo -ro -q "$tmp/rig.gpkg" -sql "SELECT printf('%.6f', SUM(volume_l)) AS v FROM as_applied" | sed -n 's/.*v (String) = //p')
echo "GeoPackage: $gp_count records, $gp_area m², $gp_vol L"

# 1. Killed mid-transfer: batches of 100, paused so that the kill lands inside the transfer.
"$sync" --gpkg "$tmp/rig.gpkg" --db "$db" --source rig-a-01 --batch 100 --pause-ms 20 --progress >"$tmp/sync1.out" 2>&1 &
pid=$!
for _ in $(seq 1 600); do
  [ "$(grep -c '^batch' "$tmp/sync1.out" || true)" -ge 10 ] && break
  kill -0 $pid 2>/dev/null || break
  sleep 0.05
done
sleep "0.0$((RANDOM % 10))"  # anywhere in the next batch: inside its transaction or in the pause
kill -KILL $pid 2>/dev/null || { echo "FAIL: the sync finished before it could be killed"; exit 1; }
wait $pid 2>/dev/null || true
mid=$(psql "SELECT COUNT(*) FROM as_applied")
confirmed=$(psql "SELECT last_fid FROM sync_state WHERE source = 'rig-a-01'")
echo "killed after $(grep -c '^batch' "$tmp/sync1.out") confirmed batches: server holds $mid of $gp_count, last confirmed fid $confirmed"
[ "$mid" -gt 0 ] && [ "$mid" -lt "$gp_count" ] || { echo "FAIL: the kill did not land mid-transfer ($mid)"; exit 1; }
# fids are 1..n: the server holds exactly the confirmed batches (a batch cut by the kill rolled back).
[ "$mid" = "$confirmed" ] || { echo "FAIL: $mid rows on the server but $confirmed confirmed"; exit 1; }

# 2. Restart: resumes after the last confirmed batch.
"$sync" --gpkg "$tmp/rig.gpkg" --db "$db" --source rig-a-01 --batch 100 | tee "$tmp/sync2.out"
# 3. Again: nothing new. 4. Resume point erased: unique keys still refuse every duplicate.
"$sync" --gpkg "$tmp/rig.gpkg" --db "$db" --source rig-a-01 | tee "$tmp/sync3.out"
psql "UPDATE sync_state SET last_fid = 0"
"$sync" --gpkg "$tmp/rig.gpkg" --db "$db" --source rig-a-01 | tee "$tmp/sync4.out"

pg_count=$(psql "SELECT COUNT(*) FROM as_applied")
pg_keys=$(psql "SELECT COUNT(*) FROM (SELECT DISTINCT job_id, rig_id, section, t_start_s FROM as_applied) k")
pg_area=$(psql "SELECT to_char(SUM(area_m2), 'FM999999999990.000000') FROM as_applied")
pg_vol=$(psql "SELECT to_char(SUM(volume_l), 'FM999999999990.000000') FROM as_applied")
pg_geom_area=$(psql "SELECT round(SUM(ST_Area(geom))::numeric, 3) FROM as_applied")
pg_jobs=$(psql "SELECT COUNT(*) FROM job_record")
pg_job_area=$(psql "SELECT round((ST_Area(geom) / 1e4)::numeric, 4) FROM job_record")
echo "server: $pg_count records ($pg_keys distinct keys), $pg_area m² (ST_Area $pg_geom_area m²), $pg_vol L, $pg_jobs job record(s), treated $pg_job_area ha"
fail=0
[ "$pg_count" = "$gp_count" ] || { echo "FAIL: count $pg_count != $gp_count"; fail=1; }
[ "$pg_keys" = "$pg_count" ] || { echo "FAIL: duplicates: $pg_count rows, $pg_keys keys"; fail=1; }
python3 - "$gp_area" "$pg_area" "$gp_vol" "$pg_vol" "$pg_geom_area" <<'PY' || fail=1
import sys
ga, pa, gv, pv, geo = map(float, sys.argv[1:])
ok = abs(ga - pa) <= 1e-6 * ga and abs(gv - pv) <= 1e-6 * gv and abs(geo - ga) <= 1e-6 * ga
print("totals equal" if ok else f"FAIL: totals differ: area {ga} vs {pa} (geom {geo}), volume {gv} vs {pv}")
sys.exit(0 if ok else 1)
PY
grep -q "inserted 0," "$tmp/sync3.out" || { echo "FAIL: a second sync inserted rows"; fail=1; }
grep -q "inserted 0," "$tmp/sync4.out" || { echo "FAIL: a sync from fid 0 inserted duplicates"; fail=1; }
[ "$pg_jobs" = "1" ] || { echo "FAIL: $pg_jobs job records on the server"; fail=1; }
if [ $fail -eq 0 ]; then echo "1 passed, 0 failed"; else echo "0 passed, 1 failed"; fi
exit $fail
